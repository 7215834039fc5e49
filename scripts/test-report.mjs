#!/usr/bin/env node
// Counts a test report for scripts/test.sh: prints "skipped: NAME (REASON)" for each skipped
// test, then one line "PASSED FAILED SKIPPED".
//   node scripts/test-report.mjs gtest  build-native/reports/gtest.json
//   node scripts/test-report.mjs vitest build-native/reports/vitest.json
// A missing or unreadable report (a crashed run) counts as one failure.
import { readFileSync } from 'node:fs';

const [kind, file] = process.argv.slice(2);
let report;
try {
  report = JSON.parse(readFileSync(file, 'utf8'));
} catch (e) {
  console.log(`${kind}: no readable report ${file} (${e.code ?? e.message}): counted as a failure`);
  console.log('0 1 0');
  process.exit(0);
}

let passed = 0, failed = 0;
const skipped = [];
if (kind === 'gtest') {
  // GoogleTest 1.12 JSON: testsuites[].testsuite[] with result COMPLETED | SKIPPED | SUPPRESSED
  // and a "failures" array; tests/native/test_data.h records the skip reason as "skip_reason".
  for (const suite of report.testsuites ?? [])
    for (const t of suite.testsuite ?? []) {
      const name = `${suite.name}.${t.name}`;
      if (t.failures?.length) failed++;
      else if (t.result === 'SKIPPED') skipped.push(t.skip_reason ? `${name} (${t.skip_reason})` : name);
      else if (t.result === 'COMPLETED') passed++;
    }
  // a report that disagrees with its own totals is not trusted
  if (Number.isInteger(report.failures) && report.failures > failed) failed = report.failures;
} else if (kind === 'vitest') {
  // Vitest JSON (Jest-compatible): testResults[].assertionResults[] with status passed | failed
  // | skipped | pending | todo; a suite that failed to load has no assertions but status failed.
  for (const suite of report.testResults ?? []) {
    const rel = String(suite.name ?? '').replace(`${process.cwd()}/`, '');
    if (suite.status === 'failed' && !(suite.assertionResults ?? []).some((a) => a.status === 'failed')) failed++;
    for (const a of suite.assertionResults ?? []) {
      if (a.status === 'passed') passed++;
      else if (a.status === 'failed') failed++;
      else skipped.push([rel, ...(a.ancestorTitles ?? []), a.title].join(' > '));
    }
  }
  if ((report.numTotalTestSuites ?? 0) === 0) failed++;
} else {
  console.error(`test-report: unknown kind "${kind}"`);
  process.exit(2);
}
for (const s of skipped) console.log(`skipped: ${s}`);
console.log(`${passed} ${failed} ${skipped.length}`);
