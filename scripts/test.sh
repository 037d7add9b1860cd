#!/usr/bin/env bash
# The README's test command: install dependencies, configure (Release), build with Ninja and
# run the whole CTest suite (GUI tests under xvfb-run when there is no display), then the
# reliability stages of issue 8: the unit and integration tests again under AddressSanitizer +
# UndefinedBehaviorSanitizer (GCC), the libFuzzer targets for a bounded time (clang), and the
# engine's tests and io's threaded ones under ThreadSanitizer (clang, libomp with Archer).
# Exits non-zero on any failure.
#
#   VCNAV_SKIP_SANITIZE=1  skip the sanitizer stage      VCNAV_SKIP_FUZZ=1  skip the fuzzers
#   VCNAV_FUZZ_SECONDS=N   seconds per fuzzer (default 15)
#   VCNAV_SKIP_TSAN=1      skip the ThreadSanitizer stage
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

BUILD_DIR=${VCNAV_BUILD_DIR:-build}
JOBS=${VCNAV_JOBS:-$(nproc)}

echo "== stage 1: Release build and the whole suite"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DVCNAV_BUILD_TESTS=ON
cmake --build "$BUILD_DIR" -j "$JOBS"
CTEST=(ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" "$@")
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null 2>&1; then
  # One virtual display for the whole suite (GUI tests need it; others ignore it). The search
  # for a free display starts at a random number, not xvfb-run's 99, which other jobs on a
  # shared machine also start from (-n must come before -a, which searches from it).
  xvfb-run -n $((100 + RANDOM % 800)) -a -s "-screen 0 1600x1000x24" "${CTEST[@]}"
else
  "${CTEST[@]}"
fi

if [ -z "${VCNAV_SKIP_SANITIZE:-}" ]; then
  echo "== stage 2: unit and integration tests under ASan + UBSan"
  cmake --preset sanitize >/dev/null
  cmake --build --preset sanitize -j "$JOBS"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --preset sanitize -j "$JOBS" -LE "gui|slow|perf"
fi

if [ -z "${VCNAV_SKIP_FUZZ:-}" ]; then
  echo "== stage 3: libFuzzer targets, ${VCNAV_FUZZ_SECONDS:-15} s each"
  cmake --preset fuzz -DVCNAV_FUZZ_SECONDS="${VCNAV_FUZZ_SECONDS:-15}" >/dev/null
  cmake --build --preset fuzz -j "$JOBS"
  ctest --preset fuzz -j "$JOBS"
fi

# LLVM 14's ThreadSanitizer cannot map its shadow memory when the kernel randomises mmap with
# more than 28 bits (newer host kernels default to 32; Debian 12's own kernel uses 28): it
# aborts with "unexpected memory mapping". The stage then says so and is skipped.
RND_BITS=$(cat /proc/sys/vm/mmap_rnd_bits 2>/dev/null || echo 28)
if [ -z "${VCNAV_SKIP_TSAN:-}" ] && [ "$RND_BITS" -gt 28 ]; then
  echo "== stage 4 skipped: ThreadSanitizer (LLVM 14) cannot run with vm.mmap_rnd_bits=$RND_BITS;" \
       "'sysctl vm.mmap_rnd_bits=28' (as root) enables it"
elif [ -z "${VCNAV_SKIP_TSAN:-}" ]; then
  echo "== stage 4: the engine's tests and io's threaded tests under ThreadSanitizer"
  cmake --preset tsan >/dev/null
  cmake --build --preset tsan -j "$JOBS"
  ctest --preset tsan -j "$JOBS"
fi
echo "== all stages passed"
