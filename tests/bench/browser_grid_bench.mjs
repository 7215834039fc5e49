// The paper's grid in headless Chromium, through teaching mode of the single-file build (file://),
// on navigator.hardwareConcurrency workers: the time from pressing "Run the experiment" to the
// last cell, as the page measures it (data-elapsed-ms), for 100 and 1000 trials per cell
// (--quick: 100 only). One JSON object per line, like the other benches:
//   {"bench":"browser grid","impl":"chromium","trials":100,"workers":2,"seconds":13.2}
// The HTML is $JOINTFIT_HTML or dist/jointfit.html. --csv-dir DIR also writes each run's exported
// table to DIR/browser-nN-seed1.csv (to compare with `jointfit reproduce`).
import { chromium } from 'playwright-core';
import { existsSync, mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';

const HTML = resolve(process.env.JOINTFIT_HTML ?? 'dist/jointfit.html');
const quick = process.argv.includes('--quick');
const counts = quick ? [100] : [100, 1000];
const csvDir = process.argv.includes('--csv-dir') ? process.argv[process.argv.indexOf('--csv-dir') + 1] : null;
if (!existsSync(HTML)) {
  process.stderr.write(`browser_grid_bench: no ${HTML}; build it first (SINGLE=1 npx vite build)\n`);
  process.exit(1);
}

const ctx = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), 'jf-bench-')), {
  executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1440, height: 1000 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
});
try {
  const page = ctx.pages()[0] ?? (await ctx.newPage());
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto('file://' + HTML);
  await page.click('#tab-teach');
  await page.waitForSelector('#teach-live[data-state="ready"]', { timeout: 60000 });
  const workers = await page.evaluate(() => navigator.hardwareConcurrency);
  await page.locator('#teach-grid').scrollIntoViewIfNeeded();
  for (const trials of counts) {
    await page.fill('#teach-trials', String(trials));
    await page.fill('#teach-grid-seed', '1');
    const t0 = performance.now();
    await page.click('#teach-run');
    await page.waitForFunction(() => ['done', 'error', 'cancelled'].includes(document.getElementById('teach-grid').dataset.state)
      && document.getElementById('teach-grid').dataset.state !== 'running', null, { timeout: 3600e3, polling: 200 });
    const wall = (performance.now() - t0) / 1000;
    const state = await page.getAttribute('#teach-grid', 'data-state');
    if (state !== 'done') throw new Error(`the grid ended "${state}": ${await page.textContent('#teach-grid-status')} ${errors.join('; ')}`);
    const seconds = Number(await page.getAttribute('#teach-grid', 'data-elapsed-ms')) / 1000;
    if (csvDir) writeFileSync(join(csvDir, `browser-n${trials}-seed1.csv`), await page.inputValue('#teach-csv'));
    process.stdout.write(JSON.stringify({ bench: 'browser grid', impl: 'chromium', trials, workers, seconds, median_s: seconds, wall_s: Number(wall.toFixed(3)) }) + '\n');
  }
} finally {
  await ctx.close();
}
