#!/usr/bin/env bash
# Builds the libFuzzer harnesses of the readers (tests/fuzz/) with clang, ASan and UBSan in
# build-fuzz/, writes their seed corpora from ../shared/data and the files the tests wrote, and
# runs each harness for SECONDS. Prints one line per harness (execs, execs/s, coverage, result)
# and exits 1 when any harness found a crash, hang, leak or sanitizer report (its input is in
# build-fuzz/artifacts/<target>/; move it to tests/fuzz/regressions/<target>/ with the fix).
#
#   scripts/fuzz.sh SECONDS [TARGET...]     (make fuzz FUZZ_SECONDS=N [FUZZ_TARGETS="a b"])
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=${1:?usage: scripts/fuzz.sh SECONDS [TARGET...]}
shift
build=${FUZZ_BUILD_DIR:-build-fuzz}
shared=${DND_SHARED_DATA:-$root/../shared/data}
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"

# FUZZ_SKIP_BUILD=1 runs the harnesses already built (e.g. while sources are being edited).
if [ "${FUZZ_SKIP_BUILD:-0}" != 1 ]; then
CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DDND_FUZZ=ON -DDND_WITH_TORCH=OFF -DDND_BUILD_TESTS=OFF -DDND_BUILD_BENCHMARKS=OFF \
  -DDND_WERROR=OFF "-DDND_FOLDERS=util;pack;core;core_io" > /dev/null
cmake --build "$build" -j "${FUZZ_JOBS:-$(nproc)}"
fi

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for exe in "$build"/fuzz/fuzz_*; do targets+=("$(basename "$exe" | sed 's/^fuzz_//')"); done
fi

# Seeds are rewritten on every run; the working corpus (what the fuzzer found) is kept.
rm -rf "$build/seeds"
test_outputs=()
for dir in build/test_tmp build-asan/test_tmp; do [ -d "$dir" ] && test_outputs+=("$dir"); done
"$build/fuzz/dnd_fuzz_seeds" "$shared" "$build/seeds" "${test_outputs[@]}" > "$build/seeds.txt"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$root/.ci/lsan_suppressions.txt:${LSAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
# The harnesses write each input to files: a RAM disk makes that cheap.
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
mkdir -p "$build/logs"
failed=0
printf '%-22s %6s %10s %8s %7s %7s %7s  %s\n' harness seconds execs execs/s cov ft corpus result
for t in "${targets[@]}"; do
  exe="$build/fuzz/fuzz_$t"
  [ -x "$exe" ] || { echo "error: $exe: no such harness" >&2; exit 1; }
  mkdir -p "$build/corpus/$t" "$build/artifacts/$t" "$build/seeds/$t"
  regressions=()
  [ -d "tests/fuzz/regressions/$t" ] && regressions=("tests/fuzz/regressions/$t")
  log="$build/logs/$t.log"
  start=$(date +%s)
  rc=0
  "$exe" -max_total_time="$seconds" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$build/artifacts/$t/" "$build/corpus/$t" "$build/seeds/$t" \
    "${regressions[@]}" > "$log" 2>&1 || rc=$?
  elapsed=$(( $(date +%s) - start ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  corpus=$(find "$build/corpus/$t" -type f | wc -l)
  result=ok
  if [ "$rc" -ne 0 ]; then
    result="FOUND (rc $rc): $(grep -m1 -E 'ERROR: |SUMMARY: |runtime error|deadly signal|timeout|out-of-memory' "$log" | cut -c1-100) see $log"
    failed=1
  fi
  printf '%-22s %6s %10s %8s %7s %7s %7s  %s\n' "$t" "$elapsed" "${execs:-?}" "${rate:-?}" \
    "${cov:-?}" "${ft:-?}" "$corpus" "$result"
done
exit $failed
