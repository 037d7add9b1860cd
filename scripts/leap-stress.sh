#!/usr/bin/env bash
# LEAP against PRC on volumes and flights that the engine's tests do not use (docs/bench/
# experiments.md sec. 17; tests/cli/leap_stress.sh runs one of them through this script):
# the phantoms resampled to thick slices, flown plain, jerky, rolling, backwards, retrograde and
# fast, with two other transfer functions, several image sizes, fields of view, thread counts
# and steps; the chest CT too when ../shared/data has it. One `vcnav-cli bench --modes prc,leap`
# per run (default LEAP options unless LEAP_OPTS is set); prints missed first hits, wrong-pixel
# fraction, max diff and fallback frames per run, and exits 1 if any run misses a first hit or
# has a wrong-pixel fraction of 1e-4 or more (the issue's error goals), or if bench fails; exits
# 2 if ONLY picks no run.
#
#   scripts/leap-stress.sh [OUT_DIR]          (default out/leap-stress; 63 runs, about 15 minutes on 2 cores)
#   ONLY=REGEX  runs only the runs whose name matches;  LEAP_OPTS=key=value,...  --leap for every run
#   VCNAV_CLI=build/app/vcnav-cli  VCNAV_SHARED_DATA=../shared/data
set -euo pipefail
cd "$(dirname "$0")/.."
CLI=$(realpath "${VCNAV_CLI:-build/app/vcnav-cli}")
TOOLS=$(realpath scripts/leap_stress_tools.py)
OUT=${1:-out/leap-stress}
SHARED=$(realpath -m "${VCNAV_SHARED_DATA:-../shared/data}")
ONLY=${ONLY:-.}
command -v jq >/dev/null || { echo "leap-stress.sh: jq is required (scripts/install-deps.sh installs it)"; exit 2; }
mkdir -p "$OUT"
cd "$OUT"
py() { python3 "$TOOLS" "$@"; }

# Volumes and flights, each made the first time a picked run needs it (so ONLY pays for its
# own only). Volumes: the phantoms with their paths, then every n-th voxel per axis.
declare -A PHANTOM=([colon]="colon" [pipe]="pipe" [floating]="floating" [tagged]="colon --fluid")
declare -A THIN=([colon113]="colon 1 1 3" [colon115]="colon 1 1 5" [colon222]="colon 2 2 2"
    [pipe114]="pipe 1 1 4" [pipe222]="pipe 2 2 2" [float113]="floating 1 1 3" [tagged113]="tagged 1 1 3")
volume() { # NAME: NAME.mha (and, for a phantom, NAME.path.json)
    local n=$1
    [ -f "$n.mha" ] && return 0
    if [ -n "${THIN[$n]:-}" ]; then
        local src sx sy sz
        read -r src sx sy sz <<<"${THIN[$n]}"
        volume "$src"
        py thin "$src.mha" "$n.mha" "$sx" "$sy" "$sz"
    else
        # shellcheck disable=SC2086 # the phantom's name and options, word by word
        "$CLI" phantom ${PHANTOM[$n]} -o "$n.mha" >/dev/null
    fi
}
# Flights (in mm, so they fit the resampled volumes as well): the phantom whose path they
# take, then leap_stress_tools.py flight's options.
declare -A FLIGHT=([c-plain]="colon --frames 100:160" [c-roll15]="colon --frames 100:160 --roll 15"
    [c-roll25]="colon --frames 100:160 --roll 25" [c-back]="colon --frames 200:260 --reverse"
    [c-retro]="colon --frames 200:260 --reverse --look-back" [c-fast]="colon --frames 0:240 --stride 4"
    [c-fastretro]="colon --frames 0:240 --stride 3 --reverse --look-back"
    [p-plain]="pipe --frames 0:60" [p-retro]="pipe --frames 100:160 --reverse --look-back"
    [p-roll]="pipe --frames 0:60 --roll 12" [p-fast]="pipe --frames 0:180 --stride 3"
    [f-plain]="floating" [f-retro]="floating --reverse --look-back"
    [t-retro]="tagged --frames 150:210 --reverse --look-back" [t-roll]="tagged --frames 40:100 --roll 20")
declare -A FLOWN=() # the flights made by this invocation (made afresh each time, as the volumes are not)
flight() { # NAME.json, if FLIGHT names it (the chest's flights are made by crun)
    local n=${1%.json}
    [ -n "${FLIGHT[$n]:-}" ] && [ -z "${FLOWN[$n]:-}" ] || return 0
    FLOWN[$n]=1
    local src opts
    read -r src opts <<<"${FLIGHT[$n]}"
    volume "$src"
    # shellcheck disable=SC2086 # the flight's options, word by word
    py flight "$src.path.json" "$1" $opts
}
cat >tf-glass.json <<'EOF'
{ "format": "vcnav-tf", "version": 1, "opacity_unit_mm": 1.0,
  "opacity": [[-1024, 0.0], [-700, 0.0], [-500, 0.15], [-300, 0.05], [-100, 0.0], [3071, 0.0]],
  "color": [[-1024, [0.85, 0.45, 0.40]], [3071, [0.95, 0.80, 0.75]]] }
EOF
cat >tf-soft.json <<'EOF'
{ "format": "vcnav-tf", "version": 1, "opacity_unit_mm": 8.0,
  "opacity": [[-1024, 0.0], [-800, 0.0], [-200, 0.6], [3071, 1.0]],
  "color": [[-1024, [0.85, 0.45, 0.40]], [0, [0.9, 0.6, 0.5]], [3071, [0.95, 0.80, 0.75]]] }
EOF

bad=0
ran=0
printf '%-28s %7s %12s %5s %9s\n' run missed wrong_frac max fallback
run() { # NAME VOLUME PATH [bench options...]
    local name=$1 vol=$2 path=$3
    shift 3
    [[ $name =~ $ONLY ]] || return 0
    ran=$((ran + 1))
    [[ $vol == *.mha ]] && volume "${vol%.mha}"
    flight "$path"
    local leap=()
    [ -n "${LEAP_OPTS:-}" ] && leap=(--leap "$LEAP_OPTS")
    if ! "$CLI" bench "$vol" --path "$path" --modes prc,leap --json "$name.json" "${leap[@]}" "$@" >"$name.txt" 2>&1; then
        echo "$name: bench failed: $(tail -1 "$name.txt")"
        bad=1
        return 0
    fi
    read -r missed wrong maxd fell < <(jq -r '.modes.leap | "\(.missed_first_hits) \(.wrong_pixel_fraction) \(.max_abs_diff) \(.fallback_frames)"' "$name.json")
    printf '%-28s %7s %12s %5s %9s\n' "$name" "$missed" "$wrong" "$maxd" "$fell"
    if [ "$missed" != 0 ] || [ "$(jq '.modes.leap.wrong_pixel_fraction >= 1e-4' "$name.json")" = true ]; then bad=1; fi
}
for v in colon113 colon115 colon222; do
    run "$v-plain" $v.mha c-plain.json --threads 2
    run "$v-jerk15" $v.mha c-plain.json --threads 2 --jerk 15
    run "$v-roll15" $v.mha c-roll15.json --threads 2
    run "$v-roll25" $v.mha c-roll25.json --threads 2
    run "$v-back" $v.mha c-back.json --threads 2
    run "$v-back-jerk12" $v.mha c-back.json --threads 2 --jerk 12
    run "$v-retro" $v.mha c-retro.json --threads 2
    run "$v-retro-jerk15" $v.mha c-retro.json --threads 2 --jerk 15
done
for v in pipe114 pipe222; do
    run "$v-plain" $v.mha p-plain.json --threads 2
    run "$v-retro" $v.mha p-retro.json --threads 2
    run "$v-roll12" $v.mha p-roll.json --threads 2
    run "$v-fast" $v.mha p-fast.json --threads 2
    run "$v-jerk15" $v.mha p-plain.json --threads 2 --jerk 15
done
run pipe-fast-512 pipe.mha p-fast.json --threads 2 --size 512x512
run pipe-retro-fov60 pipe.mha p-retro.json --threads 3 --fov 60 --size 300x200
run float113-plain float113.mha f-plain.json --threads 2
run float113-retro float113.mha f-retro.json --threads 2
run float113-jerk12 float113.mha f-plain.json --threads 2 --jerk 12 --size 320x240 --fov 100
run float-retro-fov110 floating.mha f-retro.json --threads 2 --fov 110 --size 320x200
run colon-fast colon.mha c-fast.json --threads 2
run colon-fastretro colon.mha c-fastretro.json --threads 1 --size 200x300
run colon113-fast colon113.mha c-fast.json --threads 2
run colon115-retro-512 colon115.mha c-retro.json --threads 2 --size 512x512
run colon113-retro-fov110 colon113.mha c-retro.json --threads 2 --fov 110 --size 384x216
run colon-64x48-fov120 colon.mha c-retro.json --threads 2 --size 64x48 --fov 120
run colon113-roll-step025 colon113.mha c-roll15.json --threads 3 --step 0.25
run colon115-retro-step1 colon115.mha c-retro.json --threads 1 --step 1.0 --jerk 10
run colon-roll25-512x384 colon.mha c-roll25.json --threads 4 --size 512x384
run glass-colon colon.mha c-plain.json --threads 2 --tf tf-glass.json
run glass-colon-retro-jerk15 colon.mha c-retro.json --threads 2 --tf tf-glass.json --jerk 15
run glass-colon113-retro colon113.mha c-retro.json --threads 2 --tf tf-glass.json
run soft-colon-jerk15 colon.mha c-plain.json --threads 2 --tf tf-soft.json --jerk 15
run soft-colon113-back colon113.mha c-back.json --threads 2 --tf tf-soft.json
run tagged113-retro tagged113.mha t-retro.json --threads 2
run tagged113-roll20 tagged113.mha t-roll.json --threads 2
run tagged-retro-jerk15 tagged.mha t-retro.json --threads 2 --jerk 15
CHEST=$SHARED/chest-ct-lungfcp
chest_ready=0
crun() { # as run, on the chest CT; its autopilot path and flights are made before the first chest run ONLY picks
    [[ $1 =~ $ONLY ]] || return 0
    if [ "$chest_ready" = 0 ]; then
        [ -f chest.json ] || "$CLI" fly "$CHEST" -o chest.json --speed 40 --fps 15 >/dev/null
        py flight chest.json ch-roll.json --frames 0:60 --roll 10
        py flight chest.json ch-retro.json --frames 0:60 --reverse --look-back
        py flight chest.json ch-fast.json --stride 3
        chest_ready=1
    fi
    run "$1" "$CHEST" "${@:2}"
}
if [ -d "$CHEST" ]; then
    crun chest-roll10 ch-roll.json --threads 2
    crun chest-retro ch-retro.json --threads 2
    crun chest-fast ch-fast.json --threads 2
    crun chest-fast-jerk15 ch-fast.json --threads 2 --jerk 15
    crun glass-chest-retro ch-retro.json --threads 2 --tf tf-glass.json
    crun soft-chest-roll10 ch-roll.json --threads 2 --tf tf-soft.json
else
    echo "note: $CHEST absent, the chest CT runs skipped"
fi
if [ "$ran" = 0 ]; then
    echo "leap-stress: no run's name matches ONLY=$ONLY"
    exit 2
fi
[ "$bad" = 0 ] && echo "leap-stress: $ran run(s), every one met the error goals" || echo "leap-stress: $ran run(s), some missed the error goals"
exit "$bad"
