#!/usr/bin/env bash
# npm test: sets up, builds, and runs every suite — native GoogleTest, the reader fuzzers'
# smoke runs, and the Vitest suites over the real WebAssembly module (plus the browser
# end-to-end suites when present). Ends with one line: "N passed, N failed".
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh || { echo "setup failed"; echo "0 passed, 1 failed"; exit 1; }
if ! bash scripts/build.sh; then echo "build failed"; echo "0 passed, 1 failed"; exit 1; fi

mkdir -p build-native/reports
passed=0; failed=0
count() { passed=$((passed + $1)); failed=$((failed + $2)); }

echo "== native tests (GoogleTest)"
rm -f build-native/reports/gtest.json
./build-native/jointfit_tests --gtest_output=json:build-native/reports/gtest.json --gtest_brief=1
read -r p f < <(node -e '
  try { const r = require("./build-native/reports/gtest.json"); console.log(r.tests - r.failures - (r.disabled||0), r.failures); }
  catch { console.log(0, 1); }')
count "$p" "$f"
echo "native: $p passed, $f failed"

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
npx vitest run --reporter=default --reporter=json --outputFile=build-native/reports/vitest.json
read -r p f < <(node -e '
  try { const r = require("./build-native/reports/vitest.json"); console.log(r.numPassedTests, r.numFailedTests + (r.numFailedTestSuites||0) + (r.numTotalTestSuites===0?1:0)); }
  catch { console.log(0, 1); }')
count "$p" "$f"
echo "vitest: $p passed, $f failed"

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
