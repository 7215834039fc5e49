// Teaching mode end to end in Debian's Chromium (playwright-core), from the single-file build via
// file:// and offline: the live trial shows every method's Eq. 3 error and answers the controls;
// a small grid fills the six plots, checks the paper's statements, and exports the CLI's CSV.
// The HTML is $JOINTFIT_HTML or dist/jointfit.html; skipped when there is no build.
import { describe, it, expect, beforeAll, afterAll } from 'vitest';
import { chromium } from 'playwright-core';
import { existsSync, mkdirSync, mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { spawnSync } from 'node:child_process';
import { AXIS_METHODS } from '../../web/src/lib/results.js';

const HTML = resolve(process.env.JOINTFIT_HTML ?? 'dist/jointfit.html');
const SHOTS = 'build-native/reports';
const TRIALS = 10, SEED = 3;
let ctx, page;
const errors = [], requests = [];

describe.skipIf(!existsSync(HTML))('teaching mode from file://', () => {
  beforeAll(async () => {
    mkdirSync(SHOTS, { recursive: true });
    ctx = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), 'jf-chromium-')), {
      executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1440, height: 1000 }, acceptDownloads: true,
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
        '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
    });
    page = ctx.pages()[0] ?? (await ctx.newPage());
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(e.message));
    page.on('request', (r) => requests.push(r.url()));
    await page.goto('file://' + HTML);
    await page.click('#tab-teach');
    await page.waitForSelector('#teach-live[data-state="ready"]', { timeout: 60000 });
  }, 90000);
  afterAll(async () => { await ctx?.close(); });

  it('shows the live trial with an Eq. 3 error (or an explicit failure) for every axis method', async () => {
    const cells = await page.$$eval('#teach-errors tbody tr[data-method]', (trs) => trs.map((tr) => [tr.dataset.method, tr.querySelector('.err').textContent]));
    expect(cells.map((c) => c[0])).toEqual(AXIS_METHODS);
    for (const [m, text] of cells) expect(text, m).toMatch(/^(\d[\d.e+]* (mm|cm|m)(off the view)?|failed: .+)$/);
    expect(await page.textContent('#teach-live-status')).toMatch(/collective noise 1\.0 mm, angles in ±5°.*computed in \d+ ms/);
    // Default: A, collective, 5° — SARA within millimetres, the cylinder fit far off.
    const sara = cells.find((c) => c[0] === 'sara')[1];
    expect(sara).toMatch(/ mm$/);
    await page.waitForTimeout(300);
    await page.locator('#teach-live').screenshot({ path: `${SHOTS}/teach-live.png` });
  });

  it('answers the controls (debounced) and draws only the latest answer', async () => {
    const seq0 = Number(await page.getAttribute('#teach-live', 'data-seq'));
    // Four quick changes (as a student dragging and clicking): one debounced request, one answer drawn, for the last setting.
    await page.evaluate(() => {
      const set = (id, v, type = 'input') => { const e = document.getElementById(id); e.value = v; e.dispatchEvent(new Event(type, { bubbles: true })); };
      set('teach-noise', 'independent', 'change');
      set('teach-frames', '400');
      const b = document.getElementById('teach-scenario-B');
      b.checked = true;
      b.dispatchEvent(new Event('change', { bubbles: true }));
      set('teach-rom', '45');
    });
    await page.waitForFunction(() => /angles in ±45°/.test(document.getElementById('teach-live-status').textContent)
      && document.getElementById('teach-live').dataset.state === 'ready', null, { timeout: 30000 });
    await page.waitForTimeout(500);
    expect(Number(await page.getAttribute('#teach-live', 'data-seq'))).toBe(seq0 + 1);
    expect(await page.textContent('#teach-live-status')).toMatch(/Scenario B, independent noise 1\.0 mm.*400 frames/);
    // A bad value is an explicit message, not a NaN.
    await page.fill('#teach-frames', '3');
    await page.waitForSelector('#teach-live[data-state="error"]');
    expect(await page.textContent('#teach-live-status')).toMatch(/frames must be/);
    await page.fill('#teach-frames', '200');
    await page.waitForSelector('#teach-live[data-state="ready"]');
    await page.selectOption('#teach-exaggerate', '10');
    await page.waitForTimeout(300);
    await page.locator('#teach-live').screenshot({ path: `${SHOTS}/teach-live-B.png` });
  });

  it(`runs a ${TRIALS}-trial grid, fills the six plots with the paper's annotations, and exports the CLI's CSV`, async () => {
    await page.fill('#teach-trials', String(TRIALS));
    await page.fill('#teach-grid-seed', String(SEED));
    await page.click('#teach-run');
    await page.waitForSelector('#teach-grid[data-state="done"]', { timeout: 120000 });
    // Every panel has its six cells, and its plot's series hold numbers.
    for (const id of ['A-independent', 'A-collective', 'A-combined', 'B-independent', 'B-collective', 'B-combined'])
      expect(await page.getAttribute(`#teach-plot-${id}`, 'data-cells'), id).toBe('6');
    const drawn = await page.$eval('#teach-plot-A-collective canvas', (c) => {
      // Saturated pixels on the canvas: the methods' coloured lines (axes, grid and the paper's
      // marks are grey or black). SARA's red alone, as a check that the first series is there.
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let coloured = 0, red = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (d[i + 3] < 200) continue;
        if (Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) > 60) coloured++;
        if (d[i] > 180 && d[i + 1] < 90 && d[i + 2] < 90) red++;
      }
      return { coloured, red };
    });
    expect(drawn.coloured).toBeGreaterThan(500);
    expect(drawn.red).toBeGreaterThan(30);
    // The paper's statements are there, each with a verdict.
    const notes = await page.$$eval('#teach-figs .teach-note', (lis) => lis.map((li) => [li.querySelector('q').textContent, li.dataset.state]));
    expect(notes.length).toBeGreaterThanOrEqual(12);
    expect(notes.some(([q]) => /least errors of 0\.2 cm, even for small RoMs/.test(q))).toBe(true);
    for (const [q, state] of notes) expect(['agrees', 'partly', 'differs'], q).toContain(state);
    expect(await page.textContent('#teach-headline')).toMatch(/jointfit: \d+ of 60/);

    const cli = spawnSync('node', ['web/cli/jointfit.mjs', 'reproduce', '--trials', String(TRIALS), '--seed', String(SEED)], { encoding: 'utf8' });
    expect(cli.status, cli.stderr).toBe(0);
    const shown = await page.inputValue('#teach-csv');
    expect(shown).toBe(cli.stdout);
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#teach-export')]);
    expect(download.suggestedFilename()).toBe(`reproduction-n${TRIALS}-seed${SEED}.csv`);
    expect(readFileSync(await download.path(), 'utf8')).toBe(cli.stdout);
    await page.locator('#teach-grid').screenshot({ path: `${SHOTS}/teach-grid.png` });
  });

  it('takes the open choices in the live trial, draws the bias toward the noisy cluster, and explains the two presets', async () => {
    const seq0 = Number(await page.getAttribute('#teach-live', 'data-seq'));
    await page.evaluate(() => {
      const set = (id, v) => { const e = document.getElementById(id); e.value = v; e.dispatchEvent(new Event('change', { bubbles: true })); };
      document.getElementById('teach-scenario-A').checked = true;
      set('teach-noise', 'independent');
      set('teach-rom', '5');
      set('teach-layout', 'angled');
      set('teach-angle-law', 'one-sided');
      set('teach-planes', '80');
      set('teach-fit-start', 'sara');
    });
    await page.waitForFunction((s) => Number(document.getElementById('teach-live').dataset.seq) > s
      && /clusters at 90°, angles in \[0, RoM\], Eq\. 3 planes ±80 mm, fits from the SARA start/.test(document.getElementById('teach-live-status').textContent)
      && document.getElementById('teach-live').dataset.state === 'ready', seq0, { timeout: 30000 });
    expect(await page.textContent('#teach-live-status')).toMatch(/angles in \[0, 5°\]/);
    // Scenario A, 5°, independent noise: the mean SARA axis of further trials lies centimetres toward the shank.
    const bias = await page.textContent('#teach-bias-status');
    const m = /Mean SARA axis of (\d+) more trials: (-?[\d.]+) (mm|cm) toward the shank/.exec(bias);
    expect(m, bias).not.toBeNull();
    expect(Number(m[1])).toBeGreaterThanOrEqual(10);
    expect(Number(m[2]) * (m[3] === 'cm' ? 10 : 1)).toBeGreaterThan(5);
    // The presets set every choice and say why.
    await page.click('button[data-preset="4"]');
    await page.waitForFunction(() => /Scenario B, independent noise.*clusters at 90°, angles in ±RoM, Eq\. 3 planes ±10 mm, fits from two starts/.test(document.getElementById('teach-live-status').textContent)
      && document.getElementById('teach-live').dataset.state === 'ready', null, { timeout: 30000 });
    expect(await page.textContent('#teach-notice-text')).toMatch(/errors in variables.*opposite sides.*partly cancel/);
    expect(await page.inputValue('#teach-layout')).toBe('angled');
    await page.click('button[data-preset="5"]');
    await page.waitForFunction(() => /Eq\. 3 planes ±80 mm/.test(document.getElementById('teach-live-status').textContent)
      && document.getElementById('teach-live').dataset.state === 'ready', null, { timeout: 30000 });
    expect(await page.textContent('#teach-notice-text')).toMatch(/far less accurate throughout.*depends on where the planes are/);
    expect(await page.inputValue('#teach-layout')).toBe('opposite');
    await page.locator('#teach-live').screenshot({ path: `${SHOTS}/teach-live-planes.png` });
  });

  it('runs the grid for a chosen variant, with the CLI\'s CSV for the same options and the verdicts recomputed', async () => {
    await page.fill('#teach-trials', '2');
    await page.fill('#teach-grid-seed', String(SEED));
    await page.selectOption('#teach-grid-layout', 'angled');
    await page.fill('#teach-grid-planes', '80');
    await page.click('#teach-run');
    await page.waitForSelector('#teach-grid[data-state="done"]', { timeout: 120000 });
    expect(await page.getAttribute('#teach-grid', 'data-variant')).toBe('angled/symmetric/best/80');
    expect(await page.textContent('#teach-grid-status')).toMatch(/clusters at 90°.*±80 mm/);
    const cli = spawnSync('node', ['web/cli/jointfit.mjs', 'reproduce', '--trials', '2', '--seed', String(SEED), '--layout', 'angled', '--planes-mm', '80'], { encoding: 'utf8' });
    expect(cli.status, cli.stderr).toBe(0);
    expect(await page.inputValue('#teach-csv')).toBe(cli.stdout);
    // The verdicts under the plots are the checks of annotations.js on these rows.
    const { indexRows, PANEL_NOTES } = await import('../../web/src/teach/annotations.js');
    const lines = cli.stdout.trim().split('\n').slice(1).map((l) => l.split(','));
    const ix = indexRows(lines.map((c) => ({ scenario: c[0], noise: c[1], romDeg: Number(c[2]), method: c[3], rmsCm: c[4] === 'nan' ? NaN : c[4] === 'inf' ? Infinity : Number(c[4]) })));
    const expected = Object.values(PANEL_NOTES).flat().map((n) => n.check(ix).state);
    const shown = await page.$$eval('#teach-figs .teach-note', (lis) => lis.map((li) => li.dataset.state));
    expect(shown).toEqual(expected);
    await page.selectOption('#teach-grid-layout', 'opposite');
    await page.fill('#teach-grid-planes', '10');
  });

  it('cancels a running grid at once', async () => {
    await page.fill('#teach-trials', '1000');
    await page.click('#teach-run');
    await page.waitForSelector('#teach-grid[data-state="running"]');
    await page.waitForTimeout(500);
    await page.click('#teach-cancel');
    await page.waitForSelector('#teach-grid[data-state="cancelled"]', { timeout: 5000 });
    expect(await page.isDisabled('#teach-export')).toBe(true);
    expect(await page.isEnabled('#teach-run')).toBe(true);
  });

  it('shows functional, anatomical and fused error against RoM, the crossing and the weights from the core\'s study', async () => {
    await page.selectOption('#teach-fusion-joint', 'knee');
    await page.fill('#teach-fusion-trials', '4');
    await page.fill('#teach-fusion-seed', '2');
    await page.click('#teach-fusion-run');
    await page.waitForSelector('#teach-fusion[data-state="done"]', { timeout: 180000 });
    const rows = await page.$$eval('#teach-fusion-table tbody tr', (trs) => trs.map((tr) => ({
      rom: Number(tr.dataset.rom), f: Number(tr.dataset.functional), a: Number(tr.dataset.anatomical), u: Number(tr.dataset.fused) })));
    const { fusionStudyRoms, fusionStudy } = await import('../../web/src/lib/jointfit.js');
    const roms = (await fusionStudyRoms('knee')).value;
    expect(rows.map((r) => r.rom)).toEqual(roms);
    // The page shows the core's numbers (the same study in Node, same seed).
    const first = (await fusionStudy({ joint: 'knee', romDeg: roms[0], trials: 4, seed: 2 })).value;
    expect(rows[0].f).toBeCloseTo(first.functionalMm.median, 9);
    expect(rows[0].u).toBeCloseTo(first.fusedMm.median, 9);
    // The lesson: the anatomy wins at the smallest RoM, SARA at the largest, the fused answer stays near the better.
    expect(rows[0].a).toBeLessThan(rows[0].f);
    expect(rows.at(-1).f).toBeLessThan(rows.at(-1).a);
    for (const r of rows) expect(r.u, `${r.rom}°`).toBeLessThanOrEqual(1.5 * Math.min(r.f, r.a));
    expect(await page.textContent('#teach-fusion-notice')).toMatch(/the epicondyle line beats SARA up to \d+° and SARA wins from \d+°/);
    // A bad value is an explicit message; the table of the last run stays.
    await page.fill('#teach-fusion-trials', '0');
    await page.click('#teach-fusion-run');
    await page.waitForSelector('#teach-fusion[data-state="error"]');
    expect(await page.textContent('#teach-fusion-status')).toMatch(/Subjects per RoM must be a whole number from 1 to 200/);
    expect(await page.$$eval('#teach-fusion-table tbody tr', (trs) => trs.length)).toBe(roms.length);
    await page.locator('#teach-fusion').screenshot({ path: `${SHOTS}/teach-fusion.png` });
    // The hip, stopped after its first RoM.
    await page.selectOption('#teach-fusion-joint', 'hip');
    await page.fill('#teach-fusion-trials', '3');
    await page.click('#teach-fusion-run');
    await page.waitForFunction(() => Number(document.getElementById('teach-fusion').dataset.roms) >= 1, null, { timeout: 60000 });
    await page.click('#teach-fusion-cancel');
    await page.waitForSelector('#teach-fusion[data-state="cancelled"]', { timeout: 60000 });
    expect(await page.textContent('#teach-fusion-table thead')).toMatch(/anatomy’s weight/);
    expect(await page.textContent('#teach-fusion-notice')).toMatch(/Harrington’s regression|SCoRE/);
  }, 300000);

  it('made no network request and logged no error', () => {
    expect(requests.filter((u) => !u.startsWith('file:') && !u.startsWith('data:') && !u.startsWith('blob:'))).toEqual([]);
    expect(errors).toEqual([]);
  });
});
