#!/usr/bin/env bash
# The README's results table (the form of the paper's Table 1): every mode (PRC, DFB, LEAP,
# ORACLE and VTK's CPU ray caster) on the pipe and the colon phantom's flight paths, 1 and 2
# threads, 256x256 and 512x512, one `vcnav-cli bench` run per row, then the markdown table.
#
#   scripts/bench-table.sh [OUT_DIR]     (default out/bench-table)
#   VCNAV_CLI=build/app/vcnav-cli  REPEAT=3  FRAMES=0:60  PHANTOMS="pipe colon"  SIZES="256x256 512x512"
#   THREADS="1 2"  MODES=prc,dfb,leap,oracle,vtk  TABLE_ONLY=1 (only rebuild table.md from the JSONs)
#
# vtk needs an X display: without one the runs go under xvfb-run. Each row's JSON keeps the
# exact settings and the load average; the table repeats the load average per row.
set -euo pipefail
cd "$(dirname "$0")/.."
CLI=${VCNAV_CLI:-build/app/vcnav-cli}
OUT=${1:-out/bench-table}
REPEAT=${REPEAT:-3}
FRAMES=${FRAMES:-}
PHANTOMS=${PHANTOMS:-pipe colon}
SIZES=${SIZES:-256x256 512x512}
THREADS=${THREADS:-1 2}
MODES=${MODES:-prc,dfb,leap,oracle,vtk}
mkdir -p "$OUT"
RUN=()
if [ -z "${DISPLAY:-}" ] && [[ $MODES == *vtk* ]]; then RUN=(xvfb-run -a); fi

frames_arg=()
[ -n "$FRAMES" ] && frames_arg=(--frames "$FRAMES")
for ph in $PHANTOMS; do
  [ -n "${TABLE_ONLY:-}" ] && break
  for th in $THREADS; do
    for sz in $SIZES; do
      json="$OUT/$ph-$sz-t$th.json"
      cmd=("$CLI" bench "phantom:$ph" --size "$sz" --threads "$th" --modes "$MODES" --repeat "$REPEAT"
           "${frames_arg[@]}" --json "$json")
      echo "+ ${cmd[*]}"
      "${RUN[@]}" "${cmd[@]}" | tee "$OUT/$ph-$sz-t$th.txt"
      printf '%s\n' "${cmd[*]}" >"$OUT/$ph-$sz-t$th.cmd"
    done
  done
done

# One line per row of the table: the jq program $1 run on each row's JSON (with $ph, $sz, $th).
table_rows() {
  for ph in $PHANTOMS; do
    for th in $THREADS; do
      for sz in $SIZES; do
        jq -r --arg ph "$ph" --arg sz "$sz" --arg th "$th" "$1" "$OUT/$ph-$sz-t$th.json"
      done
    done
  done
}

# Markdown: median ms per frame per mode, then the ratios that the issues' goals name.
{
  echo "| phantom | image | threads | frames | PRC ms | DFB ms | LEAP ms | ORACLE ms | VTK ms | PRC/LEAP | DFB/LEAP | LEAP/ORACLE | VTK/LEAP | saving DFB | saving LEAP | LEAP missed first hits | LEAP wrong px | load avg |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
  table_rows '
    def f(x): if x == null then "-" else (x * 100 | round / 100 | tostring) end;
    def e(x): if x == null then "-" elif x == 0 then "0" else (x | tostring) end;
    .modes as $m |
    "| \($ph) | \($sz) | \($th) | \($m.prc.frames) | \(f($m.prc.median_ms)) | \(f($m.dfb.median_ms)) | \(f($m.leap.median_ms)) | \(f($m.oracle.median_ms)) | \(f($m.vtk.median_ms)) | \(f($m.leap.speedup_vs_prc)) | \(f($m.leap.speedup_vs_dfb)) | \(f($m.leap.time_vs_oracle)) | \(f($m.leap.speedup_vs_vtk)) | \(f($m.dfb.saving)) | \(f($m.leap.saving)) | \(e($m.leap.missed_first_hits)) | \(e($m.leap.wrong_pixel_fraction)) | \(f(.load_average_1m.start)) -> \(f(.load_average_1m.end)) |"'

  # The same ratios frame by frame: the median over frames of the two modes' times of one frame
  # (bench's paired ratios, recomputed from frame_ms so that older JSONs give them too). The
  # modes take turns on every frame, so these cancel a drift of the machine's speed during a run.
  echo
  echo "Per-frame ratios (median over the frames of the two modes' times of the same frame; three digits, as the goals sit at round numbers):"
  echo
  echo "| phantom | image | threads | PRC/LEAP | DFB/LEAP | LEAP/ORACLE | VTK/LEAP |"
  echo "|---|---|---|---|---|---|---|"
  table_rows '
    def f(x): if x == null then "-" else (x * 1000 | round / 1000 | tostring) end;
    def median: sort | if length == 0 then null elif length % 2 == 1 then .[length / 2 | floor]
                                                else (.[length / 2 - 1] + .[length / 2]) / 2 end;
    def paired(a; b): if a == null or b == null then null else
      [a, b] | transpose | map(select(.[0] > 0 and .[1] > 0) | .[0] / .[1]) | median end;
    .modes as $m |
    "| \($ph) | \($sz) | \($th) | \(f(paired($m.prc.frame_ms; $m.leap.frame_ms))) | \(f(paired($m.dfb.frame_ms; $m.leap.frame_ms))) | \(f(paired($m.leap.frame_ms; $m.oracle.frame_ms))) | \(f(paired($m.vtk.frame_ms; $m.leap.frame_ms))) |"'
} | tee "$OUT/table.md"
