// The app in headless Chromium, from dist/jointfit.html via file:// (what a clinic PC opens):
// file size, time to the first paint of the page (interactive: panels respond), time until the
// core is ready in its worker, and the example and right_knee.c3d from click to drawn axis.
// The large trial: a generated 130-marker x 100 000-frame C3D (208 MB, float storage; 13 hinged
// rigid segments, build-native/jointfit_native_bench_readers --write-joint) chosen in the file
// input, from the choice to the drawn axis, and its phases as the status line shows them: the
// browser's file read, decode (the worker's openTrial, the trial back to the page), cluster
// search, estimate (SARA without bootstrap or expected error; --large-defaults: the page's defaults,
// where axis_drawn_s is the time to the answer, drawn before its bootstrap and expected error).
// One JSON object per line, like the other benches. Needs scripts/build-app.sh first.
//   node tests/bench/browser_app_bench.mjs [--quick] [--large-only] [--large-defaults] [--frames N (0: no large trial)] [--html FILE]
import { execFileSync } from 'node:child_process';
import { chromium } from 'playwright-core';
import { mkdtempSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';

const htmlArg = process.argv.indexOf('--html');  // another build of the page, for a side-by-side run
const HTML = resolve(htmlArg >= 0 ? process.argv[htmlArg + 1] : 'dist/jointfit.html');
const KNEE = resolve('tests/data/c3d/right_knee.c3d');
const quick = process.argv.includes('--quick');
const largeOnly = process.argv.includes('--large-only'), largeDefaults = process.argv.includes('--large-defaults');
const framesArg = process.argv.indexOf('--frames');
const largeFrames = framesArg >= 0 ? Number(process.argv[framesArg + 1]) : 100000;
const out = (o) => process.stdout.write(JSON.stringify({ impl: 'chromium', ...o }) + '\n');
if (!largeOnly) out({ bench: 'app-file-size', median_s: 0, bytes: statSync(HTML).size, status: `${(statSync(HTML).size / 1048576).toFixed(2)} MiB` });
const median = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];

const ctx = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), 'jf-bench-')), {
  executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1400, height: 1000 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader', '--no-first-run', '--disable-background-networking'],
});
const page = ctx.pages()[0] ?? (await ctx.newPage());

// The status line's texts with their times (ms, the page's clock), from the file choice on.
async function timeLargeDrop(file, name) {
  await page.goto('file://' + HTML + '?test&large=' + Date.now());
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('Ready'), null, { timeout: 60000 });
  // The file is chosen once the worker has warmed the core (web/src/worker/handlers.js warmUp,
  // started at "Ready"; a user takes longer than it to choose a file): warm_s is its time.
  const warm = await page.evaluate(async () => {
    const t = performance.now();
    await window.jointfit?.warm;  // (older builds of the page, --html, have no warm-up)
    return (performance.now() - t) / 1000;
  });
  await page.evaluate(() => {
    const el = document.getElementById('status');
    window.__marks = [];
    new MutationObserver(() => window.__marks.push([performance.now(), el.textContent])).observe(el, { childList: true, characterData: true, subtree: true });
  });
  // The axis alone (SARA, no bootstrap, no expected error) unless --large-defaults: the page's
  // defaults add 200 bootstrap fits and 100 simulated trials of 100 000 frames each.
  if (!largeDefaults) {
    await page.fill('#bootstrap', '0');
    if (await page.$('#accuracy')) await page.fill('#accuracy', '0');  // (older builds have no expected error)
  }
  const t0 = await page.evaluate(() => performance.now());
  await page.setInputFiles('#file', file);
  const done = await page.waitForFunction((n) => /^Done/.test(document.getElementById('status').textContent) && (window.jointfit?.store ? window.jointfit.store.recording?.fileName === n : true),
    name, { timeout: 600000 }).then(() => true, () => false);
  const marks = await page.evaluate(() => window.__marks);
  if (!done) throw new Error(`the large trial never reached "Done"; the status line said: ${marks.map(([t, text]) => `${(t / 1000).toFixed(1)} s ${text.slice(0, 80)}`).join(' | ')}`);
  const at = (re) => marks.find(([, text]) => re.test(text))?.[0] ?? NaN;
  const tRead = at(/^Reading/), tDecode = at(/^Decoding/), tSearch = at(/^Looking for rigid/), tEstimate = at(/Estimating/), tDone = at(/^Done/);
  // With the page's defaults a long trial's answer is drawn before its bootstrap and expected error.
  const tAxis = at(/the answer is drawn/) || tDone;
  return { warm, total: (tDone - t0) / 1000, axis: (tAxis - t0) / 1000, read: (tDecode - tRead) / 1000, decode: (tSearch - tDecode) / 1000,
    search: (tEstimate - tSearch) / 1000, estimate: (tDone - tEstimate) / 1000, status: marks.at(-1)[1] };
}

if (largeFrames > 0) {
  const dir = mkdtempSync(join(tmpdir(), 'jf-large-'));
  const name = 'large-130x' + largeFrames + '.c3d', file = join(dir, name);
  execFileSync(resolve('build-native/jointfit_native_bench_readers'), ['--write-joint', file, '--frames', String(largeFrames), '--points', '130']);
  const bytes = statSync(file).size;
  const large = [];
  for (let i = 0; i < (quick ? 1 : 3); i++) large.push(await timeLargeDrop(file, name));
  rmSync(dir, { recursive: true, force: true });
  const m = (k) => median(large.map((r) => r[k]));
  out({ bench: 'app-large-c3d-to-axis', frames: largeFrames, markers: 130, bytes, median_s: m('total'), axis_drawn_s: m('axis'), warm_up_wait_s: m('warm'), read_s: m('read'), decode_s: m('decode'),
    search_s: m('search'), estimate_s: m('estimate'), settings: largeDefaults ? 'page defaults' : 'bootstrap 0, expected error 0',
    status: large.at(-1).status });
}
if (largeOnly) {
  await ctx.close();
  process.exit(0);
}
const runs = { paint: [], ready: [], example: [], knee: [] };
for (let i = 0; i < (quick ? 2 : 5); i++) {
  const t0 = Date.now();
  await page.goto('file://' + HTML + '?test&run=' + i);
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('Ready'), null, { timeout: 60000 });
  const tReady = Date.now() - t0;
  const paint = await page.evaluate(() => performance.getEntriesByName('first-contentful-paint')[0]?.startTime ?? NaN);
  runs.paint.push(paint / 1000);
  runs.ready.push(tReady / 1000);
  let t = Date.now();
  await page.click('#example');
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('Done'), null, { timeout: 60000 });
  runs.example.push((Date.now() - t) / 1000);
  t = Date.now();
  await page.setInputFiles('#file', KNEE);
  await page.waitForFunction(() => /^Done/.test(document.getElementById('status').textContent) && window.jointfit.store.recording.fileName === 'right_knee.c3d', null, { timeout: 60000 });
  runs.knee.push((Date.now() - t) / 1000);
}
// The expected error in the page: SARA on right_knee.c3d (the suggested segments) with 200
// bootstrap resamples, without and with 100 simulated trials, from the click to "Done".
const accuracyRuns = { 0: [], 100: [] };
for (let i = 0; i < (quick ? 1 : 3); i++) {
  for (const trials of [0, 100]) {
    await page.fill('#accuracy', String(trials));
    const t = Date.now();
    await page.click('#run');
    await page.waitForFunction(() => /^Done/.test(document.getElementById('status').textContent), null, { timeout: 60000 });
    accuracyRuns[trials].push((Date.now() - t) / 1000);
  }
}
await ctx.close();
out({ bench: 'app-first-paint', median_s: median(runs.paint) });
out({ bench: 'app-core-ready', median_s: median(runs.ready) });
out({ bench: 'app-example-to-axis', median_s: median(runs.example), status: 'load + suggest + SARA with 200 bootstrap and 100-trial expected error' });
out({ bench: 'app-right-knee-to-axis', median_s: median(runs.knee), status: 'read + suggest + the default (fused: SARA with the epicondyle prior) with 200 bootstrap and 100-trial expected error' });
for (const trials of [0, 100])
  out({ bench: 'app-right-knee-estimate', trials, median_s: median(accuracyRuns[trials]), status: `SARA + 200 bootstrap${trials ? ' + expected error, 100 trials' : ''}` });
