// The app in headless Chromium, from dist/jointfit.html via file:// (what a clinic PC opens):
// file size, time to the first paint of the page (interactive: panels respond), time until the
// core is ready in its worker, and the example and right_knee.c3d from click to drawn axis.
// One JSON object per line, like the other benches. Needs scripts/build-app.sh first.
import { chromium } from 'playwright-core';
import { mkdtempSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';

const HTML = resolve('dist/jointfit.html');
const KNEE = resolve('tests/data/c3d/right_knee.c3d');
const quick = process.argv.includes('--quick');
const out = (o) => process.stdout.write(JSON.stringify({ impl: 'chromium', ...o }) + '\n');
out({ bench: 'app-file-size', median_s: 0, bytes: statSync(HTML).size, status: `${(statSync(HTML).size / 1048576).toFixed(2)} MiB` });

const ctx = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), 'jf-bench-')), {
  executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1400, height: 1000 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader', '--no-first-run', '--disable-background-networking'],
});
const page = ctx.pages()[0] ?? (await ctx.newPage());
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
const median = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];
out({ bench: 'app-first-paint', median_s: median(runs.paint) });
out({ bench: 'app-core-ready', median_s: median(runs.ready) });
out({ bench: 'app-example-to-axis', median_s: median(runs.example), status: 'load + suggest + SARA with 200 bootstrap and 100-trial expected error' });
out({ bench: 'app-right-knee-to-axis', median_s: median(runs.knee), status: 'read + suggest + SARA with 200 bootstrap and 100-trial expected error' });
for (const trials of [0, 100])
  out({ bench: 'app-right-knee-estimate', trials, median_s: median(accuracyRuns[trials]), status: `SARA + 200 bootstrap${trials ? ' + expected error, 100 trials' : ''}` });
