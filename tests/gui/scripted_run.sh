#!/usr/bin/env bash
# The application as a script runs it (issue 7: "scriptable for tests and demos"): --help, bad
# arguments, a bad file with --quit (exit 2, one line), a flight with a screenshot, and the
# refusal to replace an existing screenshot without --overwrite, and --endo-only.
set -u
exe=${VCNAV_GUI_EXE:?}
cli=${VCNAV_CLI:?}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export XDG_CONFIG_HOME=$tmp/config XDG_CACHE_HOME=$tmp/cache XDG_DATA_HOME=$tmp/data XDG_RUNTIME_DIR=$tmp
fail() { echo "FAIL: $*"; exit 1; }

"$exe" --help >"$tmp/help" || fail "--help gave exit $?"
grep -q "usage: vcnav" "$tmp/help" || fail "--help"
grep -q -- "--endo-only" "$tmp/help" || fail "--help does not list --endo-only"
"$exe" --frames zero 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] || fail "bad --frames gave exit $rc"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "bad --frames: not one line: $(cat "$tmp/err")"

"$exe" --series 1.2.3 --quit 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] || fail "--series without a volume gave exit $rc"
[ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q "built-in phantom" "$tmp/err" || fail "--series without a volume: $(cat "$tmp/err")"

if [ -z "${DISPLAY:-}" ]; then
  echo "SKIP: no display (run under xvfb-run, as scripts/test.sh does)"
  exit 77
fi

# Runs the application; "$1" is the timeout in seconds. Once, CI's shared Xvfb refused one
# client ("could not connect to display", Qt aborts with 134) while the GUI test beside it kept
# its connection; that is the display, not vcnav, so such a start is retried once, saying so.
# Any other outcome, a second refusal included, is reported as it is.
# A run that does not end within the limit gets SIGTERM, and SIGKILL 20 s later (vcnav removes
# its temporaries first, which waits for a temporary being created or renamed). $TIMEOUT_SIG
# (default TERM) is the first signal, and with it the status is the application's own.
run_app() {
  local limit=$1; shift
  local opts=(-k 20 -s "${TIMEOUT_SIG:-TERM}")
  [ -n "${TIMEOUT_SIG:-}" ] && opts+=(--preserve-status)
  timeout "${opts[@]}" "$limit" "$exe" "$@" >"$tmp/out" 2>"$tmp/err"; rc=$?
  if [ $rc -eq 134 ] && grep -q "could not connect to display" "$tmp/err"; then
    echo "note: the X display refused the connection; retrying once in 2 s"
    sleep 2
    timeout "${opts[@]}" "$limit" "$exe" "$@" >"$tmp/out" 2>"$tmp/err"; rc=$?
  fi
}

echo "not a volume" >"$tmp/bad.mha"
run_app 30 "$tmp/bad.mha" --quit
[ $rc -eq 2 ] || fail "bad file gave exit $rc: $(cat "$tmp/err")"
grep -q "^vcnav: " "$tmp/err" || fail "bad file: no message: $(cat "$tmp/err")"

# A volume with no air (soft tissue only, 20^3 voxels): the segmentation finds no lumen, and
# the one line says so (it said "navigation field must have at least 2 voxels on every axis").
python3 -c 'import struct,sys; sys.stdout.buffer.write(b"ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nElementSpacing = 1 1 1\nDimSize = 20 20 20\nElementType = MET_SHORT\nElementDataFile = LOCAL\n" + struct.pack("<8000h", *([40] * 8000)))' >"$tmp/tissue.mha"
run_app 60 "$tmp/tissue.mha" --quit
[ $rc -eq 2 ] || fail "a volume without air gave exit $rc: $(cat "$tmp/err")"
grep -q "^vcnav: .*no lumen found" "$tmp/err" || fail "a volume without air: $(cat "$tmp/err")"

# The colon phantom at a coarse scale (small and quick), through the real pipeline.
"$cli" phantom colon --scale 0.3 -o "$tmp/tube.mha" >/dev/null || fail "writing the test volume"
run_app 50 "$tmp/tube.mha" --autopilot antegrade --frames 10 --size 160x120 \
  --screenshot "$tmp/shot.png" --quit
[ $rc -eq 0 ] || fail "flight gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
grep -q "10 frames" "$tmp/out" || fail "no frame report: $(cat "$tmp/out")"
grep -q "with slices and overview" "$tmp/out" || fail "frame report does not name the layout: $(cat "$tmp/out")"
[ "$(head -c 8 "$tmp/shot.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || fail "no PNG written"
# PNG IHDR: width and height (big endian) at bytes 16..23.
[ "$(od -An -tu1 -j16 -N8 "$tmp/shot.png" | tr -s ' ' | sed 's/^ //')" = "0 0 0 160 0 0 0 120" ] || fail "PNG is not 160x120"

# --endo-only: the docks hidden, said so in the report; the window screenshot still written.
run_app 50 "$tmp/tube.mha" --autopilot antegrade --frames 3 --size 160x120 --endo-only \
  --window-screenshot "$tmp/window.png" --quit
[ $rc -eq 0 ] || fail "--endo-only flight gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
grep -q "3 frames.*endoluminal view only" "$tmp/out" || fail "--endo-only not reported: $(cat "$tmp/out")"
[ "$(head -c 8 "$tmp/window.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || fail "no window PNG written"

before=$(md5sum <"$tmp/shot.png")
run_app 50 "$tmp/tube.mha" --frames 2 --size 160x120 --screenshot "$tmp/shot.png" --quit
[ $rc -eq 2 ] || fail "replacing a screenshot without --overwrite gave exit $rc"
grep -q "exists" "$tmp/err" || fail "no 'exists' message: $(cat "$tmp/err")"
[ "$(md5sum <"$tmp/shot.png")" = "$before" ] || fail "the existing screenshot was changed"

# The settings file: read from $XDG_CONFIG_HOME/vcnav/vcnav.conf (the render mode named there is
# the run's), left as it was by a scripted run; one that is not a regular file (a FIFO blocked
# QSettings for good) is one line and exit 2.
mkdir -p "$tmp/config/vcnav"
printf '[view]\nrenderMode=dfb\n' >"$tmp/config/vcnav/vcnav.conf"
conf_before=$(md5sum <"$tmp/config/vcnav/vcnav.conf")
run_app 50 "$tmp/tube.mha" --frames 2 --size 64x48 --quit
[ $rc -eq 0 ] || fail "a run with a settings file gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
grep -q "mode dfb" "$tmp/out" || fail "the settings file's render mode was not used: $(cat "$tmp/out")"
[ "$(md5sum <"$tmp/config/vcnav/vcnav.conf")" = "$conf_before" ] || fail "a scripted run changed the settings file"
rm "$tmp/config/vcnav/vcnav.conf"
mkfifo "$tmp/config/vcnav/vcnav.conf"
run_app 20 "$tmp/tube.mha" --frames 2 --size 64x48 --quit
[ $rc -eq 2 ] || fail "a FIFO as the settings file gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
[ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q "not a regular file" "$tmp/err" || fail "FIFO settings: $(cat "$tmp/err")"
rm "$tmp/config/vcnav/vcnav.conf"

# A full disk under the cache folder: Mesa's shader cache crashed the driver there (SIGBUS,
# exit 135); the application turns that cache off and says so. The full disk is a 1 MiB tmpfs
# in a private mount namespace (unshare: gone with the process); without one, not run.
if unshare -m true 2>/dev/null || unshare -rm true 2>/dev/null; then
  u="unshare -m"; unshare -m true 2>/dev/null || u="unshare -rm"
  mkdir -p "$tmp/fullcache"
  $u bash -c 'mount -t tmpfs -o size=1M tmpfs "$1" && { head -c 2M /dev/zero >"$1/fill" 2>/dev/null; true; } &&
    env -u MESA_SHADER_CACHE_DISABLE -u MESA_GLSL_CACHE_DISABLE -u MESA_SHADER_CACHE_DIR XDG_CACHE_HOME="$1" \
    timeout 50 "$2" "$3" --frames 2 --size 64x48 --quit' _ "$tmp/fullcache" "$exe" "$tmp/tube.mha" >"$tmp/out" 2>"$tmp/err"; rc=$?
  [ $rc -eq 0 ] || fail "a full cache disk gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
  grep -q "shader cache is off" "$tmp/err" || fail "no note about the shader cache: $(cat "$tmp/err")"
else
  echo "note: no private mount namespace here (unshare); the full cache disk case was not run"
fi

# Both screenshots are one set: written together or not at all. A view screenshot that cannot be
# written (its folder is missing; a full disk) leaves no window screenshot either, where the
# window's was once written first and kept.
. "$(dirname "$0")/../cli/lib/full_disk.sh"
mkdir "$tmp/shots"
run_app 50 "$tmp/tube.mha" --frames 2 --size 160x120 --window-screenshot "$tmp/shots/win.png" \
  --screenshot "$tmp/missing/view.png" --quit
[ $rc -eq 2 ] || fail "a screenshot into a missing folder gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "missing folder: not one line: $(cat "$tmp/err")"
[ ! -e "$tmp/shots/win.png" ] || fail "the window screenshot was written without the view's"
run_app 50 "$tmp/tube.mha" --frames 2 --size 160x120 --window-screenshot "$tmp/shots/win.png" \
  --screenshot "$tmp/shots/view.png" --quit
[ $rc -eq 0 ] || fail "two screenshots gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
win_kib=$(( $(stat -c %s "$tmp/shots/win.png") / 1024 )); view_kib=$(( $(stat -c %s "$tmp/shots/view.png") / 1024 ))
rm -f "$tmp/shots/win.png" "$tmp/shots/view.png"
if [ "$win_kib" -gt $(( view_kib + 8 )) ]; then
  # Every file limited to between the two sizes: the view's PNG fits, the window's does not.
  limit=$(( view_kib + 4 ))
  MESA_SHADER_CACHE_DISABLE=true full_disk "$limit" timeout 50 "$exe" "$tmp/tube.mha" --frames 2 --size 160x120 \
    --window-screenshot "$tmp/shots/win.png" --screenshot "$tmp/shots/view.png" --quit >"$tmp/out" 2>"$tmp/err"; rc=$?
  [ $rc -eq 2 ] || fail "a full disk gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "full disk: not one line: $(cat "$tmp/err")"
  [ ! -e "$tmp/shots/view.png" ] && [ ! -e "$tmp/shots/win.png" ] || fail "a screenshot was left on a full disk: $(ls "$tmp/shots")"
  no_temporaries "$tmp/shots"
else
  echo "note: the window screenshot ($win_kib KiB) is not larger than the view's ($view_kib KiB); full-disk case not run"
fi

# A path played to its end without --frames, in a view so small that a frame renders faster
# than the ticker's interval: the run lasts the whole path (1.5 s at one 1/30 s step per frame:
# about 45 frames). It once ended after 3 frames with exit 0 (script.cpp took the idle renderer
# between two ticks for the end of the flight).
"$cli" phantom colon --scale 0.3 -o "$tmp/tube2.mha" --path-out "$tmp/full.json" >/dev/null || fail "writing the path"
python3 - "$tmp/full.json" "$tmp/short.json" <<'PY' || fail "writing the short path"
import json, sys
p = json.load(open(sys.argv[1]))
p["frames"] = [dict(p["frames"][0], t=0.0), dict(p["frames"][1], t=1.5)]
json.dump(p, open(sys.argv[2], "w"))
PY
run_app 60 "$tmp/tube.mha" --play "$tmp/short.json" --size 32x32 --endo-only --quit
[ $rc -eq 0 ] || fail "playback gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
frames=$(sed -n 's/^vcnav: \([0-9]*\) frames in.*/\1/p' "$tmp/out")
[ -n "$frames" ] && [ "$frames" -ge 40 ] || fail "the playback ended early: $(cat "$tmp/out")"

# A path file that does not parse (it is read off the GUI thread, the error arrives later):
# exit 2, one line naming the file, no flight.
printf '{"format":"vcnav-path","version":1,"frames":[{"t":0,"eye":[1,2]}]}' >"$tmp/bad-path.json"
run_app 60 "$tmp/tube.mha" --play "$tmp/bad-path.json" --size 32x32 --endo-only --quit
[ $rc -eq 2 ] || fail "a broken path file gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
[ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q "bad-path.json" "$tmp/err" || fail "broken path file: $(cat "$tmp/err")"
# vcnav takes SIGINT, SIGTERM and SIGHUP on a thread of its own (io/atomic_file.hpp:
# temporaries removed first): they are blocked in every other thread, the main one included,
# so a death by the signal (below) is that thread's re-raise and not the default action. A
# signal that was ignored when vcnav started (nohup; SIGINT for a background job of a shell
# without job control, as here) stays ignored. SigBlk and SigIgn in /proc/PID/status are the
# main thread's masks: bits 0, 1 and 14 (HUP, INT, TERM) must each be in one of them.
exe_real=$(readlink -f "$exe")
blk="" ign=""
masks() { # the masks of $pid once it runs vcnav (not the shell's child before exec), as hex
  blk="" ign=""
  [ "$(readlink "/proc/$pid/exe" 2>/dev/null)" = "$exe_real" ] || return 0
  blk=$(sed -n 's/^SigBlk:[[:space:]]*//p' "/proc/$pid/status" 2>/dev/null)
  ign=$(sed -n 's/^SigIgn:[[:space:]]*//p' "/proc/$pid/status" 2>/dev/null)
}
taken() { [ -n "$blk" ] && [ -n "$ign" ] && [ $(( (0x$blk | 0x$ign) & 0x4003 )) -eq $(( 0x4003 )) ]; }
mask_run() { # starts vcnav, reads its masks (10 s at most), sends SIGTERM, waits 20 s at most
  "$exe" "$tmp/tube.mha" --size 64x48 --endo-only >"$tmp/out" 2>"$tmp/err" &
  pid=$!
  for _ in $(seq 1 100); do # the mask is set early in main(); before it (exec, start-up) it is not
    masks
    taken && break
    kill -0 $pid 2>/dev/null || break
    sleep 0.1
  done
  seen_blk=$blk seen_ign=$ign
  kill -TERM $pid 2>/dev/null
  for _ in $(seq 1 200); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
  if kill -0 $pid 2>/dev/null; then
    kill -KILL $pid 2>/dev/null; wait $pid
    fail "vcnav still ran 20 s after SIGTERM (SigBlk $seen_blk, SigIgn $seen_ign): $(cat "$tmp/err")"
  fi
  wait $pid; rc=$?
}
mask_run
if [ $rc -eq 134 ] && grep -q "could not connect to display" "$tmp/err"; then
  echo "note: the X display refused the connection; retrying once in 2 s"
  sleep 2
  mask_run
fi
blk=$seen_blk ign=$seen_ign
[ -n "$blk" ] || fail "could not read the application's signal mask (exit $rc): $(cat "$tmp/err")"
taken || fail "SIGHUP, SIGINT and SIGTERM not all taken from the main thread after 10 s (SigBlk $blk, SigIgn $ign): no signal thread"
[ $(( 0x$blk & 0x4000 )) -ne 0 ] || fail "SIGTERM not blocked in the main thread (SigBlk $blk)"
[ $rc -eq 143 ] || fail "SIGTERM after the mask check gave exit $rc: $(cat "$tmp/out" "$tmp/err")"
# A SIGTERM (timeout, kill) or a Ctrl+C ends the open application by that signal (exit 143,
# 130), within the time the kill allows: the signal thread re-raises them.
for sig in TERM INT; do
  TIMEOUT_SIG=$sig run_app 3 "$tmp/tube.mha" --size 64x48 --endo-only
  want=$(( 128 + $(kill -l $sig) ))
  [ $rc -eq $want ] || fail "SIG$sig gave exit $rc (want $want, ended by the signal): $(cat "$tmp/out" "$tmp/err")"
done
echo "OK"
