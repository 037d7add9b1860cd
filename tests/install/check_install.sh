#!/usr/bin/env bash
# cmake --install of the build tree into a temporary prefix: the executables, the desktop file
# and the icon the README lists land where it says, and the installed vcnav-cli runs (its
# presets and phantoms are compiled in). VCNAV_BUILD_DIR: the build tree; VCNAV_WITH_GUI=1 when
# the GUI was built; VCNAV_CMAKE: the cmake that configured it.
set -u
build=${VCNAV_BUILD_DIR:?}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"${VCNAV_CMAKE:-cmake}" --install "$build" --prefix "$T/p" >"$T/log" 2>&1 || fail "cmake --install: $(tail -5 "$T/log")"
[ -x "$T/p/bin/vcnav-cli" ] || fail "no bin/vcnav-cli"
if [ "${VCNAV_WITH_GUI:-0}" = 1 ]; then
  [ -x "$T/p/bin/vcnav" ] || fail "no bin/vcnav"
  [ -f "$T/p/share/applications/vcnav.desktop" ] || fail "no share/applications/vcnav.desktop"
  grep -q '^Exec=vcnav' "$T/p/share/applications/vcnav.desktop" || fail "the desktop file does not run vcnav"
  [ -f "$T/p/share/icons/hicolor/scalable/apps/vcnav.svg" ] || fail "no icon"
  "$T/p/bin/vcnav" --help >"$T/help" || fail "installed vcnav --help exited $?"
fi
# Run from elsewhere, away from the source and build trees.
cd "$T" || exit 1
"$T/p/bin/vcnav-cli" phantom pipe --scale 0.2 -o "$T/pipe.mha" >/dev/null || fail "installed vcnav-cli phantom"
"$T/p/bin/vcnav-cli" render "phantom:pipe:scale=0.2" --path phantom --frame 0 --size 16x16 -o "$T/r.png" >/dev/null ||
  fail "installed vcnav-cli render"
echo "OK: installed $(find "$T/p" -type f | wc -l) files"
