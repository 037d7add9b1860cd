# Sourced by tests/cli/leap_*.sh: leap_check JERK OPTIONS benchmarks PRC against LEAP on $VOL
# (with --path $PATHFILE unless it is empty), frames $FRAMES, 256x256, 2 threads, the view
# turned by JERK degrees between frames and --leap OPTIONS, and requires no missed first hit, no
# wrong pixel and at most $MAXFELL frames rendered by the DFB fallback. The parallax fallback
# (fallback-clear) is switched off: the autopilot's airway flights move by more than 0.4 of the
# eye's clearance on most frames, and these checks are of the reprojection, not of the rule
# (tests/engine FrameCutsAndCoherenceRule tests the rule). Needs $CLI, $TMP, fail.
MAXFELL=${MAXFELL:-4}
leap_check() {
    local json="$TMP/bench-$1-$2.json" path=()
    [ -n "${PATHFILE:-}" ] && path=(--path "$PATHFILE")
    "$CLI" bench "$VOL" "${path[@]}" --size 256x256 --threads 2 --modes prc,leap --frames "$FRAMES" \
        --jerk "$1" --leap "$2,fallback-clear=0" --json "$json" >"$TMP/bench.txt" || fail "bench --jerk $1 --leap $2: $(tail -1 "$TMP/bench.txt")"
    local missed wrong fell
    missed=$(jq '.modes.leap.missed_first_hits' "$json")
    wrong=$(jq '.modes.leap.wrong_pixel_fraction' "$json")
    fell=$(jq '.modes.leap.fallback_frames' "$json")
    echo "jerk $1, --leap $2: missed first hits $missed, wrong-pixel fraction $wrong, fallback frames $fell"
    [ "$fell" -le "$MAXFELL" ] || fail "jerk $1: $fell frames of $FRAMES fell back to DFB (LEAP must render the turns)"
    [ "$missed" -eq 0 ] || fail "jerk $1, --leap $2: $missed missed first hits"
    [ "$(jq '.modes.leap.wrong_pixel_fraction == 0' "$json")" = true ] || fail "jerk $1, --leap $2: wrong-pixel fraction $wrong"
}
