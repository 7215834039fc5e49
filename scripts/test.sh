#!/usr/bin/env bash
# npm test: sets up, builds, and runs every suite — native GoogleTest, the reader fuzzers'
# smoke runs, and the Vitest suites over the real WebAssembly module (plus the browser
# end-to-end suites when present). Tests that need a file of the optional extended corpus
# (JOINTFIT_DATA, else ../shared/data) skip when it is absent; the log names each skipped test
# ("skipped: NAME (needs the extended corpus: FILE)"). Ends with one line:
# "N passed, N failed, M skipped".
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh || { echo "setup failed"; echo "0 passed, 1 failed, 0 skipped"; exit 1; }
if ! bash scripts/build.sh; then echo "build failed"; echo "0 passed, 1 failed, 0 skipped"; exit 1; fi

mkdir -p build-native/reports
passed=0; failed=0; skipped=0
count() { passed=$((passed + $1)); failed=$((failed + $2)); skipped=$((skipped + ${3:-0})); }
# Reads a report with scripts/test-report.mjs: prints its "skipped: ..." lines, sets p f s.
report() {
  local out; out=$(node scripts/test-report.mjs "$1" "$2")
  echo "$out" | sed '$d'
  read -r p f s <<< "$(echo "$out" | tail -n 1)"
}

echo "== native tests (GoogleTest)"
rm -f build-native/reports/gtest.json
./build-native/jointfit_tests --gtest_output=json:build-native/reports/gtest.json --gtest_brief=1; native_rc=$?
report gtest build-native/reports/gtest.json
# a crash or an abort after the report was written still fails the run
[ "$native_rc" -ne 0 ] && [ "$f" -eq 0 ] && f=1
count "$p" "$f" "$s"
echo "native: $p passed, $f failed, $s skipped"

if [ -x scripts/fuzz.sh ] && [ -d tests/fuzz ]; then
  echo "== fuzz smoke (libFuzzer, ASan + UBSan)"
  fuzz_out=$(bash scripts/fuzz.sh "${FUZZ_SECONDS:-10}" 2>&1); fuzz_rc=$?
  echo "$fuzz_out" | grep -E "^fuzz " || true
  fp=$(echo "$fuzz_out" | grep -cE "^fuzz .* 0 crashes"); ff=$(echo "$fuzz_out" | grep -E "^fuzz " | grep -cvE " 0 crashes")
  [ "$fuzz_rc" -ne 0 ] && [ "$ff" -eq 0 ] && ff=1
  count "$fp" "$ff"
fi

echo "== app builds (dist/app for the served tests, dist/jointfit.html for file://)"
if bash scripts/build-app.sh; then :; else count 0 1; fi

echo "== JavaScript tests (Vitest: real wasm module, CLI, Chromium end to end)"
rm -f build-native/reports/vitest.json
npx vitest run --reporter=default --reporter=json --outputFile=build-native/reports/vitest.json; vitest_rc=$?
report vitest build-native/reports/vitest.json
[ "$vitest_rc" -ne 0 ] && [ "$f" -eq 0 ] && f=1
count "$p" "$f" "$s"
echo "vitest: $p passed, $f failed, $s skipped"

echo "$passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ]
