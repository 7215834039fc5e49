// End to end in Debian's Chromium (playwright-core), twice: the served app (dist/app through
// `vite preview`, what `npm start` serves) and the single file dist/jointfit.html from file://.
// Run by `npm test` after scripts/build-app.sh; skipped when there is no build.
//
// What a user does: open the page, load right_knee.c3d, accept the suggested segments, estimate,
// read the axis (equal to `jointfit estimate --json`), export, load a corrupt file (error shown,
// trial kept), click markers, play, brush a frame range — and no request leaves the page.
import { describe, it, expect, beforeAll, afterAll } from 'vitest';
import { chromium } from 'playwright-core';
import { existsSync, mkdtempSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { spawn, spawnSync } from 'node:child_process';
import { bundledFile } from '../js/support/data.js';
import * as jf from '../../web/src/lib/jointfit.js';

const HTML = resolve('dist/jointfit.html');
const APP = resolve('dist/app/index.html');
const KNEE = bundledFile('c3d/right_knee.c3d');
const REPORTS = resolve('build-native/reports');
mkdirSync(REPORTS, { recursive: true });

// The suggested segments of right_knee.c3d (asserted below, then used for the CLI run).
// The thigh by its labels without the epicondyles (they are the landmarks); still markers set aside.
const SUGGESTED = { reference: 'RGT,RTHI1,RTHI2,RTHI3', moving: 'RLM,RSPH,RATT,RLEG1,RLEG2,RLEG3' };
const cli = (...args) => spawnSync('node', ['web/cli/jointfit.mjs', ...args], { encoding: 'utf8' }).stdout;
const cliJson = (method) => cli('estimate', KNEE, '--reference', SUGGESTED.reference, '--moving', SUGGESTED.moving, '--method', method, '--json')
  .trim().split('\n').map((l) => JSON.parse(l));

function launch() {
  return chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), 'jf-chromium-')), {
    executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1400, height: 1000 }, acceptDownloads: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
  });
}

// Serves dist/app with the same command `npm start` ends with.
async function preview() {
  const port = 4300 + Math.floor(Math.random() * 500);
  // vite itself (not through npx) so that kill() stops the server; --bypass-lock lets a user's
  // own `npm start` keep running meanwhile.
  const proc = spawn(process.execPath, ['node_modules/vite/bin/vite.js', 'preview', '--host', '127.0.0.1', '--port', String(port), '--strictPort', '--bypass-lock'],
    { stdio: ['ignore', 'ignore', 'inherit'] });
  const url = `http://127.0.0.1:${port}/`;
  for (let i = 0; i < 100; i++) {
    try { if ((await fetch(url)).ok) return { url, proc }; } catch { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 200));
  }
  proc.kill();
  throw new Error('vite preview did not start');
}

function suite(name, target) {
  describe.skipIf(!existsSync(target.file))(name, () => {
    let ctx, page, server, origin;
    const errors = [], requests = [];
    const waitStatus = (re) => page.waitForFunction((s) => new RegExp(s).test(document.getElementById('status').textContent), re.source, { timeout: 90000 });
    const shot = (n) => page.screenshot({ path: join(REPORTS, `${target.tag}-${n}.png`), fullPage: true });

    beforeAll(async () => {
      if (target.serve) { server = await preview(); origin = server.url; } else origin = 'file://' + target.file;
      ctx = await launch();
      page = ctx.pages()[0] ?? (await ctx.newPage());
      page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
      page.on('pageerror', (e) => errors.push(e.message));
      page.on('request', (r) => requests.push(r.url()));
      const t0 = Date.now();
      // ?test exposes window.jointfit (the store and the viewer) to these tests.
      await page.goto(origin + '?test');
      await waitStatus(/^Ready/);
      target.readyMs = Date.now() - t0;
    }, 120000);
    afterAll(async () => { await ctx?.close(); server?.proc.kill(); });

    it('is ready (core loaded in its worker) within a few seconds', () => {
      expect(target.readyMs).toBeLessThan(10000);
    });

    it('runs the built-in example: segments suggested, SARA axis drawn', async () => {
      await page.click('#example');
      await waitStatus(/^Done/);
      expect(await page.inputValue('#reference')).toBe('THI1,THI2,THI3,THI4');
      expect(await page.inputValue('#moving')).toBe('SHK1,SHK2,SHK3,SHK4');
      const drawn = await page.evaluate(() => window.jointfit.viewer.methods.map((m) => m.method));
      expect(drawn).toEqual(['sara']);
      // The example's knee axis is the lab X axis (scripts/make-example.mjs) to within a few degrees.
      const d = JSON.parse(await page.getAttribute('#results-table tr[data-method="sara"] .lab-direction', 'data-value'));
      expect(Math.abs(d[0])).toBeGreaterThan(0.99);
      await shot('example');
    });

    it('estimates right_knee.c3d with the suggested segments and shows the axis `jointfit estimate --json` gives', async () => {
      await page.setInputFiles('#file', KNEE);
      await waitStatus(/^Done/);
      expect(await page.inputValue('#reference')).toBe(SUGGESTED.reference);
      expect(await page.inputValue('#moving')).toBe(SUGGESTED.moving);
      // A knee with its epicondyles: the fused answer by default, its two parts and weights shown,
      // and the landmarks filled in.
      expect(await page.inputValue('#method')).toBe('fused');
      expect(await page.inputValue('#landmarks')).toBe('RLFE,RMFE');
      expect(await page.textContent('#results-table tr[data-fusion-of="fused"]')).toMatch(/functional \(sara\) \d+ %, anatomical \(epicondyles/);
      await shot('knee-fused');
      // SARA alone, as the CLI gives it.
      await page.selectOption('#method', 'sara');
      await page.click('#run');
      await waitStatus(/^Done/);
      const [sara] = cliJson('sara');
      const row = '#results-table tr[data-method="sara"]';
      expect(await page.textContent('#results-frame')).toBe(String(sara.axis.lab.frame));
      const point = JSON.parse(await page.getAttribute(`${row} .lab-point`, 'data-value'));
      const dir = JSON.parse(await page.getAttribute(`${row} .lab-direction`, 'data-value'));
      for (let k = 0; k < 3; k++) {
        expect(point[k]).toBeCloseTo(sara.axis.lab.point[k], 6);
        expect(dir[k]).toBeCloseTo(sara.axis.lab.direction[k], 9);
      }
      // The rod in the view is centred on that point.
      const drawn = await page.evaluate(() => window.jointfit.viewer.drawnPoint('sara'));
      for (let k = 0; k < 3; k++) expect(drawn[k]).toBeCloseTo(sara.axis.lab.point[k], 3);
      // The text the user reads is the same number, rounded.
      expect(await page.textContent(`${row} .lab-direction`)).toBe(`(${sara.axis.lab.direction.map((x) => x.toFixed(4)).join(', ')})`);
      await page.waitForTimeout(300);
      await shot('knee-sara');
    });

    it('shows the expected error beside the bootstrap, with its wording, equal to `jointfit estimate --accuracy 100`', async () => {
      // The run above estimated SARA with the page's defaults: 200 bootstrap resamples, 100 simulated trials.
      expect(await page.textContent('#results-table thead')).toContain('expected error');
      const cell = await page.textContent('#results-table tr[data-method="sara"] .expected-error');
      const [cliSara] = cli('estimate', KNEE, '--reference', SUGGESTED.reference, '--moving', SUGGESTED.moving, '--method', 'sara',
        '--accuracy', '100', '--json').trim().split('\n').map((l) => JSON.parse(l));
      expect(cliSara.accuracy.trials).toBe(100);
      expect(cell).toBe(`${cliSara.accuracy.angleDeg.p95.toFixed(2)}°, ${cliSara.accuracy.eq3Mm.p95.toFixed(1)} mm`);
      // The expected error includes the literature prior of angle-locked artefact (default typical, as in the CLI).
      expect(await page.textContent('#accuracy-note')).toContain("simulated from this trial's own motion and noise, plus skin artefact that follows the joint angle, which the data cannot show");
      expect(await page.inputValue('#artefact-prior')).toBe('typical');
      // The verdict as a coloured word, the CLI's.
      const verdict = await page.textContent('#results-table tr[data-method="sara"] .verdict b');
      expect(verdict).toBe(cliSara.quality.verdict);
      expect(await page.getAttribute('#results-table tr[data-method="sara"] .verdict', 'class')).toContain(`verdict-${cliSara.quality.verdict}`);
      await shot('knee-expected-error');
    });

    it('compares every method side by side, equal to the CLI, and exports JSON and CSV with the CLI\'s fields', async () => {
      await page.selectOption('#method', 'all');
      await page.fill('#bootstrap', '0');
      await page.fill('#accuracy', '0');
      await page.click('#run');
      await waitStatus(/^Done/);
      const all = cliJson('all');
      expect(await page.$$eval('#results-table tbody tr[data-method]', (r) => r.map((x) => x.dataset.method))).toEqual(all.map((x) => x.method));
      const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export-json')]);
      const exported = JSON.parse(readFileSync(await download.path(), 'utf8'));
      expect(exported.length).toBe(all.length);
      for (let i = 0; i < all.length; i++) {
        expect(Object.keys(exported[i]).sort()).toEqual(Object.keys(all[i]).sort());
        expect(exported[i].status).toBe(all[i].status);
        expect(exported[i].warnings).toEqual(all[i].warnings);
        const a = all[i].axis?.lab.direction ?? all[i].centre?.lab, b = exported[i].axis?.lab.direction ?? exported[i].centre?.lab;
        if (a) for (let k = 0; k < 3; k++) expect(b[k]).toBeCloseTo(a[k], 6);
      }
      const [csv] = await Promise.all([page.waitForEvent('download'), page.click('#export-csv')]);
      const lines = readFileSync(await csv.path(), 'utf8').trim().split('\n');
      const cliCsv = cli('estimate', KNEE, '--reference', SUGGESTED.reference, '--moving', SUGGESTED.moving, '--method', 'all', '--csv').trim().split('\n');
      expect(lines[0]).toBe(cliCsv[0]);
      expect(lines.length).toBe(cliCsv.length);
      expect(lines.map((l) => l.split(',').slice(0, 3).join(','))).toEqual(cliCsv.map((l) => l.split(',').slice(0, 3).join(',')));
      const [png] = await Promise.all([page.waitForEvent('download'), page.click('#export-png')]);
      const bytes = readFileSync(await png.path());
      expect([...bytes.subarray(0, 4)]).toEqual([0x89, 0x50, 0x4e, 0x47]);
      expect(bytes.length).toBeGreaterThan(5000);
      const [txt] = await Promise.all([page.waitForEvent('download'), page.click('#export-report')]);
      const report = readFileSync(await txt.path(), 'utf8');
      expect(report).toContain('file: right_knee.c3d');
      expect(report).toMatch(/SARA: axis through \(/);
      expect(await page.textContent('#report')).toBe(report);
      await page.waitForTimeout(300);
      await shot('knee-all');
    });

    it('shows a corrupt file\'s error and keeps the previous trial and result', async () => {
      await page.setInputFiles('#file', { name: 'broken.c3d', mimeType: 'application/octet-stream', buffer: Buffer.from([0x02, 0x50, 1, 2, 3, 4, 5]) });
      await page.waitForFunction(() => document.getElementById('status').classList.contains('error'), null, { timeout: 20000 });
      expect(await page.textContent('#status')).toMatch(/Could not read broken\.c3d: .+\[.+\] — right_knee\.c3d is still loaded/);
      expect(await page.textContent('#summary')).toMatch(/right_knee\.c3d/);
      expect(await page.$$eval('#results-table tbody tr[data-method]', (r) => r.length)).toBe(14);
      await shot('corrupt');
    });

    it('assigns markers by clicking them in the list and in the 3D view', async () => {
      // RLFE: a landmark of the knee, in neither segment.
      await page.check('input[name=assign][value=moving]');
      await page.click('#marker-list [data-m]:has-text("RLFE")');
      expect((await page.inputValue('#moving')).split(',')).toContain('RLFE');
      expect(await page.textContent('#results')).toMatch(/segments changed since this estimate/);
      // In the view: click where the viewer draws RLFE, which removes it again.
      const m = await page.evaluate(() => window.jointfit.store.recording.trial.labels.indexOf('RLFE'));
      await page.locator('#viewer canvas').scrollIntoViewIfNeeded();
      const box = await page.locator('#viewer canvas').boundingBox();
      const [x, y] = await page.evaluate((i) => window.jointfit.viewer.markerScreenPosition(i), m);
      const picked = await page.evaluate(([cx, cy]) => {
        const r = window.jointfit.viewer.renderer.domElement.getBoundingClientRect();
        return window.jointfit.viewer.pick({ clientX: r.left + cx, clientY: r.top + cy });
      }, [x, y]);
      expect(picked).toBe(m);
      const under = await page.evaluate(([px, py]) => document.elementFromPoint(px, py)?.tagName, [box.x + x, box.y + y]);
      expect(under).toBe('CANVAS');
      await page.mouse.click(box.x + x, box.y + y);
      expect((await page.inputValue('#moving')).split(',')).not.toContain('RLFE');
      // Hiding the other markers leaves only the two segments' markers drawn.
      await page.uncheck('#show-others');
      const visible = await page.evaluate(() => Array.from(window.jointfit.viewer.visible).reduce((a, b) => a + b, 0));
      expect(visible).toBe(SUGGESTED.reference.split(',').length + SUGGESTED.moving.split(',').length);
      await page.check('#show-others');
      await page.click('#swap');
      expect(await page.inputValue('#reference')).toBe(SUGGESTED.moving);
      await page.click('#swap');
      expect(await page.inputValue('#reference')).toBe(SUGGESTED.reference);
    });

    it('plays, scrubs, and chooses frames with a brush on the angle plot', async () => {
      const frame0 = await page.evaluate(() => window.jointfit.store.frame);
      await page.click('#play');
      await page.waitForTimeout(600);
      await page.click('#play');
      const frame1 = await page.evaluate(() => window.jointfit.store.frame);
      expect(frame1).not.toBe(frame0);
      // The lab axis follows the frame shown.
      expect(await page.textContent('#results-frame')).toBe(String(frame1 + 100));
      const over = await page.locator('#plot-angle .u-over').boundingBox();
      await page.mouse.move(over.x + over.width * 0.2, over.y + over.height / 2);
      await page.mouse.down();
      await page.mouse.move(over.x + over.width * 0.6, over.y + over.height / 2, { steps: 8 });
      await page.mouse.up();
      const frames = await page.inputValue('#frames');
      const m = /^(\d+)-(\d+)$/.exec(frames);
      expect(m).not.toBeNull();
      const [a, b] = [Number(m[1]), Number(m[2])];
      expect(a).toBeGreaterThan(200); expect(b).toBeLessThan(800); expect(b - a).toBeGreaterThan(250);
      await page.selectOption('#method', 'sara');
      await page.click('#run');
      await waitStatus(/^Done/);
      const used = await page.evaluate(() => window.jointfit.store.analysis.framesUsed);
      expect(used).toBeLessThanOrEqual(b - a + 1);
      expect(used).toBeGreaterThan((b - a) * 0.9);
      await shot('brushed');
    });

    it('shows a -Z-up C3D upright (Test_func_rknee.c3d: the head has the most negative Z)', async () => {
      await page.setInputFiles('#file', bundledFile('c3d/Test_func_rknee.c3d'));
      await waitStatus(/^Done/);
      expect(await page.evaluate(() => window.jointfit.viewer.up)).toBe('-z');
      expect(await page.$eval('#up-axis', (s) => s.options[0].text)).toBe('auto (−Z)');
      await page.waitForTimeout(300);
      await shot('minus-z');
    });

    it('names the knee epicondyle markers put in the thigh as not rigid and drops them with one click (Test_func_rknee.c3d)', async () => {
      await page.setInputFiles('#file', resolve('tests/data/c3d/Test_func_rknee.c3d'));
      await waitStatus(/^Done/);
      await page.fill('#reference', 'RTHI,RTHIB,RTHID,RKNE,RKNEM');
      await page.dispatchEvent('#reference', 'change');
      await page.fill('#moving', 'RTIB,RTIBF,RTIBD');
      await page.dispatchEvent('#moving', 'change');
      await page.selectOption('#method', 'sara');
      await page.click('#run');
      await waitStatus(/^Done/);
      const box = await page.textContent('#non-rigid');
      expect(box).toMatch(/RKNE is not rigid with the reference segment: it moves \d+\.\d mm RMS relative to RTHI, RTHIB, RTHID/);
      expect(box).toMatch(/RKNEM is not rigid with the reference segment/);
      const warnings = await page.textContent('#results-table tr[data-warnings-of="sara"]');
      expect(warnings).toMatch(/RKNE moves \d+\.\d mm RMS relative to RTHI,RTHIB,RTHID/);
      expect(warnings).toMatch(/RKNEM moves \d+\.\d mm RMS relative to RTHI,RTHIB,RTHID/);
      const before = await page.evaluate(() => Array.from(window.jointfit.store.analysis.results[0].axis.lab.direction));
      await shot('non-rigid');
      expect(await page.textContent('#drop-non-rigid')).toBe('drop RKNE, RKNEM and re-estimate');
      await page.click('#drop-non-rigid');
      await waitStatus(/^Done/);
      expect(await page.inputValue('#reference')).toBe('RTHI,RTHIB,RTHID');
      expect(await page.$('#non-rigid')).toBeNull();
      expect(await page.$('#drop-non-rigid')).toBeNull();
      expect(await page.textContent('#results')).not.toMatch(/RKNE/);
      // The new result replaced the old one: asked without the two markers, and a different axis.
      expect(await page.evaluate(() => window.jointfit.store.asked.reference)).toEqual(['RTHI', 'RTHIB', 'RTHID']);
      const after = await page.evaluate(() => Array.from(window.jointfit.store.analysis.results[0].axis.lab.direction));
      expect(Math.abs(before[0] * after[0] + before[1] * after[1] + before[2] * after[2])).toBeLessThan(Math.cos(Math.PI / 180));
    });

    it('downloads the trial as C3D with the SARA axis as virtual markers, read back with the original markers unchanged (Test_func_rknee.c3d)', async () => {
      const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#export-c3d')]);
      expect(dl.suggestedFilename()).toBe('Test_func_rknee-virtual.c3d');
      const back = await jf.readTrial(new Uint8Array(readFileSync(await dl.path())), 'x.c3d');
      expect(back.ok).toBe(true);
      const orig = await jf.readTrial(new Uint8Array(readFileSync(bundledFile('c3d/Test_func_rknee.c3d'))), 'Test_func_rknee.c3d');
      const M = orig.value.trial.markers;
      expect(back.value.trial.labels.slice(0, M)).toEqual(orig.value.trial.labels);
      expect(back.value.trial.labels.slice(M)).toEqual(['RKJC', 'RKAX_LAT', 'RKAX_MED']);
      const f = 20, N = M + 3;
      for (let m = 0; m < M; m++) for (let k = 0; k < 3; k++) {
        const a = orig.value.trial.xyz[(f * M + m) * 3 + k], b = back.value.trial.xyz[(f * N + m) * 3 + k];
        expect(Object.is(a, b) || (Number.isNaN(a) && Number.isNaN(b))).toBe(true);
      }
      // The centre is where the page's own result puts it at that frame, carried by the thigh.
      const want = await page.evaluate((i) => {
        const a = window.jointfit.store.analysis, T = a.poses.reference.transforms, p = a.results[0].axis.reference.point;
        return [0, 1, 2].map((r) => T[12 * i + 3 * r] * p[0] + T[12 * i + 3 * r + 1] * p[1] + T[12 * i + 3 * r + 2] * p[2] + T[12 * i + 9 + r]);
      }, f);
      for (let k = 0; k < 3; k++) expect(Math.abs(back.value.trial.xyz[(f * N + M) * 3 + k] - want[k])).toBeLessThan(1e-3);
      const [trc] = await Promise.all([page.waitForEvent('download'), page.click('#export-trc')]);
      expect(readFileSync(await trc.path(), 'utf8')).toMatch(/^PathFileType/);
    });

    it('labels the angle plot\'s y axis with several ticks that fit, and keeps the status line off the results header', async () => {
      await page.setInputFiles('#file', KNEE);
      await waitStatus(/^Done/);
      // The y axis is as wide as its longest tick label needs.
      const fits = await page.evaluate(() => {
        const u = window.jointfit.plots.plots[0], axis = u.axes[1];
        const labels = axis._values.map(String);
        const ctx = document.createElement('canvas').getContext('2d');
        ctx.font = '11px system-ui';
        const longest = Math.max(...labels.map((l) => ctx.measureText(l).width));
        return { labels, size: axis._size, need: longest + axis.ticks.size + axis.gap, box: u.root.querySelectorAll('.u-axis')[1].getBoundingClientRect().width };
      });
      // right_knee.c3d's angle spans 127°: at least three tick labels, spread over half that range.
      const ticks = fits.labels.filter((l) => l !== '' && l !== 'null').map(Number);
      expect(ticks.length, fits.labels.join(' ')).toBeGreaterThanOrEqual(3);
      expect(Math.max(...ticks) - Math.min(...ticks)).toBeGreaterThanOrEqual(60);
      expect(fits.size).toBeGreaterThanOrEqual(fits.need);
      expect(fits.box).toBeGreaterThanOrEqual(fits.need);
      // A long status stays one line, and scrolling to the results leaves their header visible.
      await page.evaluate(() => { document.getElementById('status').textContent = 'x '.repeat(400); document.getElementById('results-panel').scrollIntoView({ block: 'end' }); });
      const [head, foot] = await page.evaluate(() => [document.querySelector('#results-panel .results-head').getBoundingClientRect().bottom, document.querySelector('footer').getBoundingClientRect().top]);
      expect(head).toBeLessThanOrEqual(foot);
      expect(await page.evaluate(() => document.querySelector('footer').getBoundingClientRect().height)).toBeLessThan(40);
    });

    it('runs a session: the four Test_func_* trials and anatomical_posture.c3d dropped together give four joints with their sides, and the static trial with every virtual marker', async () => {
      await page.fill('#accuracy', '0');
      const names = ['Test_func_rknee.c3d', 'Test_func_lknee.c3d', 'Test_func_rhip.c3d', 'Test_func_lhip.c3d', 'anatomical_posture.c3d'];
      const files = names.map((n) => ({ name: n, b64: readFileSync(bundledFile(`c3d/${n}`)).toString('base64') }));
      const t0 = Date.now();
      const dt = await page.evaluateHandle((list) => {
        const d = new DataTransfer();
        for (const f of list) d.items.add(new File([Uint8Array.from(atob(f.b64), (c) => c.charCodeAt(0))], f.name));
        return d;
      }, files);
      await page.dispatchEvent('body', 'drop', { dataTransfer: dt });
      await waitStatus(/^Session: \d of 4 joints estimated/);
      target.sessionMs = Date.now() - t0;
      process.stderr.write(`${target.tag}: page session of 5 files ${(target.sessionMs / 1000).toFixed(1)} s\n`);
      const rows = await page.$$eval('#session-table tbody tr', (r) => r.map((x) => ({ file: x.dataset.file, side: x.dataset.side, joint: x.dataset.joint, failed: x.classList.contains('failed'), text: x.textContent })));
      expect(rows.map((r) => [r.file, r.side, r.joint])).toEqual([
        ['Test_func_rknee.c3d', 'right', 'knee'], ['Test_func_lknee.c3d', 'left', 'knee'], ['Test_func_rhip.c3d', 'right', 'hip'], ['Test_func_lhip.c3d', 'left', 'hip']]);
      expect(rows.map((r) => r.failed)).toEqual([false, false, false, false]);
      await shot('session');
      // The static trial with all virtual markers, read back.
      const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#session-static')]);
      expect(dl.suggestedFilename()).toBe('anatomical_posture-virtual.c3d');
      const back = await jf.readTrial(new Uint8Array(readFileSync(await dl.path())), 'static.c3d');
      expect(back.ok).toBe(true);
      const orig = await jf.readTrial(new Uint8Array(readFileSync(bundledFile('c3d/anatomical_posture.c3d'))), 'anatomical_posture.c3d');
      const M = orig.value.trial.markers;
      expect(back.value.trial.labels.slice(0, M)).toEqual(orig.value.trial.labels);
      expect(back.value.trial.labels.slice(M)).toEqual(['RKJC', 'RKAX_LAT', 'RKAX_MED', 'LKJC', 'LKAX_LAT', 'LKAX_MED', 'RHJC', 'LHJC']);
      const mid = Math.floor(back.value.trial.frames / 2), N = back.value.trial.markers;
      for (let m = M; m < N; m++) for (let k = 0; k < 3; k++) expect(Number.isFinite(back.value.trial.xyz[(mid * N + m) * 3 + k])).toBe(true);
      // The session table equals `jointfit session` (the same library code on the same files).
      const [js] = await Promise.all([page.waitForEvent('download'), page.click('#session-json')]);
      const pageRows = JSON.parse(readFileSync(await js.path(), 'utf8')).rows;
      const dir = mkdtempSync(join(tmpdir(), 'jf-session-'));
      spawnSync('node', ['web/cli/jointfit.mjs', 'session', ...names.slice(0, 4).map((n) => bundledFile(`c3d/${n}`)), '--static', bundledFile('c3d/anatomical_posture.c3d'), '--out', dir], { encoding: 'utf8' });
      const cliRows = JSON.parse(readFileSync(join(dir, 'session.json'), 'utf8')).rows;
      expect(pageRows.map((r) => [r.side, r.joint, r.method, r.point])).toEqual(cliRows.map((r) => [r.side, r.joint, r.method, r.point]));
      // Each trial stays open for inspection: "open" shows it in the single-trial view.
      await page.click('#session-table tr[data-file="Test_func_lknee.c3d"] [data-open]');
      await waitStatus(/^Test_func_lknee\.c3d from the session/);
      expect(await page.evaluate(() => window.jointfit.store.recording.fileName)).toBe('Test_func_lknee.c3d');
      expect(await page.inputValue('#reference')).toBe(pageRows[1].reference.join(','));
      expect(await page.$('#results-table tr[data-method="fused"]')).not.toBeNull();
      // The hips' parent segment is the pelvis, their moving one the thigh cluster.
      for (const r of pageRows.filter((x) => x.joint === 'hip')) {
        expect(r.reference.join(','), r.file).toMatch(/ASI|PSI|SACR/);
        expect(r.moving.join(','), r.file).toMatch(/^[LR]THI/);
      }
      // The hips' symmetry and regression check is shown under the table.
      expect(await page.textContent('#session-hips')).toMatch(/RHJC and LHJC [\d.]+ mm from mirror images/);
    }, 240000);

    it('draws a long trial\'s answer first, its bootstrap and expected error marked as computing, then completes them', async () => {
      // 30 000 frames (above STAGED_FRAMES in web/src/app/panels/estimate.js), as a CSV file.
      const sim = await jf.simulate({ scenario: 'B', frames: 30000, noiseSdMm: 0.5, romDeg: 60, seed: 4 });
      const file = join(mkdtempSync(join(tmpdir(), 'jf-long-')), 'long-knee.csv');
      writeFileSync(file, (await jf.convert(sim.value.trial, 'csv')).value);
      const before = { bootstrap: await page.inputValue('#bootstrap'), accuracy: await page.inputValue('#accuracy') };
      await page.fill('#bootstrap', '50');
      await page.fill('#accuracy', '4');
      await page.selectOption('#method', 'sara');  // the session above left its trial's fused method chosen
      await page.evaluate(() => {
        window.__staged = null;
        const el = document.getElementById('status');
        const seen = () => {
          if (window.__staged || !/the answer is drawn/.test(el.textContent)) return;
          const row = document.querySelector('#results-table tr[data-method="sara"]');
          window.__staged = { pending: row ? row.querySelectorAll('.pending').length : -1, point: row?.querySelector('.lab-point')?.dataset.value ?? null };
        };
        new MutationObserver(seen).observe(el, { childList: true, characterData: true, subtree: true });
      });
      await page.setInputFiles('#file', file);
      await waitStatus(/^Done/);
      const staged = await page.evaluate(() => window.__staged);
      expect(staged, 'the staged answer was never shown').not.toBe(null);
      expect(staged.pending).toBe(2);  // the bootstrap and the expected error cells
      const row = '#results-table tr[data-method="sara"]';
      expect(await page.$$eval(`${row} .pending`, (x) => x.length)).toBe(0);
      expect(await page.textContent(`${row} .expected-error`)).toMatch(/°, [\d.]+ mm/);
      // The final answer is the staged one, with its figures added.
      expect(await page.getAttribute(`${row} .lab-point`, 'data-value')).toBe(staged.point);
      await page.fill('#bootstrap', before.bootstrap);
      await page.fill('#accuracy', before.accuracy);
    });

    it('made no network request beyond the page itself and logged no error', () => {
      const foreign = requests.filter((u) => !u.startsWith('data:') && !u.startsWith('blob:') && !(target.serve ? u.startsWith(origin) : u.startsWith('file:')));
      expect(foreign).toEqual([]);
      expect(errors).toEqual([]);
    });
  });
}

suite('the single-file app from file://', { file: HTML, tag: 'file' });
suite('the app served by npm start', { file: APP, tag: 'served', serve: true });
