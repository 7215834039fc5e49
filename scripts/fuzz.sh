#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, ASan + UBSan) in build-fuzz and runs each one for the
# given number of seconds on a copy of its committed seed corpus (tests/fuzz/corpus/<target>,
# copied to tests/fuzz/corpus-work/<target>, git-ignored; plus excerpts of the extended corpus when
# present). Exits non-zero on any crash.
#   scripts/fuzz.sh [seconds-per-target] [target...]     (default 10 s, targets c3d text)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-10}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(c3d text)

source scripts/ccache.sh
cmake -S . -B build-fuzz -G Ninja -DJOINTFIT_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "${LAUNCHER[@]}" >/dev/null
cmake --build build-fuzz -j2 --target $(printf '%s_fuzz ' "${targets[@]}") >/dev/null

status=0
for t in "${targets[@]}"; do
  work="tests/fuzz/corpus-work/$t"
  rm -rf "tests/fuzz/corpus-work/artifacts-$t"
  mkdir -p "$work" "tests/fuzz/corpus-work/artifacts-$t"
  cp -f tests/fuzz/corpus/"$t"/* "$work"/ 2>/dev/null || true
  # the extended corpus, when present ($JOINTFIT_DATA, else ../shared/data): a 20 kB excerpt of
  # each of its files joins the working copy only (its licences do not all allow committing them)
  ext="${JOINTFIT_DATA:-../shared/data}"
  if [ -d "$ext/$t" ]; then
    for f in "$ext/$t"/*; do
      [ -f "$f" ] && head -c 20480 "$f" > "$work/extended_$(basename "$f" | tr ' ' '_')"
    done
  fi
  log="tests/fuzz/corpus-work/$t.log"
  set +e
  # a smaller ASan quarantine keeps freed pages in reuse and short allocation stacks are cheaper
  # (the readers allocate per input); set ASAN_OPTIONS to override
  ASAN_OPTIONS="${ASAN_OPTIONS:-quarantine_size_mb=16:malloc_context_size=3}" \
  "./build-fuzz/${t}_fuzz" -max_total_time="$seconds" -max_len=20480 -rss_limit_mb=2048 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="tests/fuzz/corpus-work/artifacts-$t/" "$work" >"$log" 2>&1
  rc=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  crashes=$(ls "tests/fuzz/corpus-work/artifacts-$t" | wc -l)
  if [ "$rc" -ne 0 ]; then
    status=1
    echo "fuzz $t: ${runs:-?} runs, CRASH (exit $rc), artifacts in tests/fuzz/corpus-work/artifacts-$t/, log $log"
    grep -m1 -E 'ERROR|SUMMARY|deadly' "$log" || true
  else
    echo "fuzz $t: ${runs:-0} runs, ${crashes} crashes"
  fi
done
exit $status
