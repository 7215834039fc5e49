// The jointfit command line on real files of the bundled corpus (tests/data), and its strict
// option parsing.
import { describe, it, expect } from 'vitest';
import { spawnSync } from 'node:child_process';
import { cpSync, mkdtempSync, mkdirSync, readdirSync, writeFileSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { bundledFile } from './support/data.js';

const KNEE = bundledFile('c3d/right_knee.c3d');
const run = (...args) => spawnSync('node', ['web/cli/jointfit.mjs', ...args], { encoding: 'utf8', maxBuffer: 1 << 28 });
const SEG = ['--reference', 'RTHI1,RTHI2,RTHI3', '--moving', 'RLEG1,RLEG2,RLEG3'];

describe('jointfit CLI', () => {
  it('info describes a C3D file', () => {
    const r = run('info', KNEE, '--json');
    expect(r.status).toBe(0);
    const d = JSON.parse(r.stdout);
    expect(d.format).toBe('c3d');
    expect(d.markers).toBe(73);
    expect(d.frames).toBe(922);
    expect(d.firstFrame).toBe(100);
    expect(d.rateHz).toBe(100);
  });

  it('estimate --json gives the SARA knee axis with the documented fields', () => {
    const r = run('estimate', KNEE, ...SEG, '--method', 'sara', '--json', '--bootstrap', '50');
    expect(r.status, r.stderr).toBe(0);
    const o = JSON.parse(r.stdout.trim());
    expect(o).toMatchObject({ file: 'right_knee.c3d', method: 'sara', status: 'ok', units: 'mm', framesUsed: 922 });
    expect(o.axis.lab.frame).toBe(100);
    expect(o.axis.lab.point).toHaveLength(3);
    // A knee flexion axis is roughly medio-lateral: in this lab that is the y axis.
    expect(Math.abs(o.axis.lab.direction[1])).toBeGreaterThan(0.95);
    expect(o.romDeg).toBeGreaterThan(90);
    expect(o.singularValues[5] / o.singularValues[4]).toBeLessThan(0.3);
    expect(o.bootstrap.resamples).toBe(50);
    expect(o.bootstrap.coneHalfAngleDeg).toBeGreaterThan(0);
    expect(o.bootstrap.coneHalfAngleDeg).toBeLessThan(2);
  });

  it('--at-frame moves the lab axis with the thigh, and the local axes stay put', () => {
    const a = JSON.parse(run('estimate', KNEE, ...SEG, '--json').stdout);
    const b = JSON.parse(run('estimate', KNEE, ...SEG, '--json', '--at-frame', '600').stdout);
    expect(b.axis.lab.frame).toBe(600);
    expect(b.axis.reference).toEqual(a.axis.reference);
    const moved = Math.hypot(...a.axis.lab.point.map((x, i) => x - b.axis.lab.point[i]));
    expect(moved).toBeGreaterThan(1);
  });

  it('keeps going past a bad file, reports it specifically and exits non-zero', () => {
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const bad = join(dir, 'broken.c3d');
    writeFileSync(bad, readFileSync(KNEE).subarray(0, 700));
    const r = run('estimate', bad, KNEE, ...SEG, '--json');
    expect(r.status).toBe(1);
    expect(r.stderr).toMatch(/broken\.c3d: .+/);
    const lines = r.stdout.trim().split('\n').map((l) => JSON.parse(l));
    expect(lines).toHaveLength(1);
    expect(lines[0].file).toBe('right_knee.c3d');
    const missing = run('info', join(dir, 'nope.c3d'));
    expect(missing.status).toBe(1);
    expect(missing.stderr).toMatch(/no such file/);
    const folder = run('info', dir);
    expect(folder.status).toBe(1);
    expect(folder.stderr).toMatch(/cannot read .+: it is a directory \[io\]/);
  });

  it('reads a file through the core a few MB at a time: the same trial as from its bytes', async () => {
    // A 30 MB CSV (several of the reader's 4 MB windows); the CLI prints its summary as JSON.
    const jf = await import('../../web/src/lib/jointfit.js');
    const sim = await jf.simulate({ frames: 160000, noiseSdMm: 0.5, seed: 9 });
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const file = join(dir, 'big.csv');
    writeFileSync(file, (await jf.convert(sim.value.trial, 'csv')).value);
    const r = run('info', file, '--json');
    expect(r.status, r.stderr).toBe(0);
    const o = JSON.parse(r.stdout.trim());
    const whole = await jf.readTrial(new Uint8Array(readFileSync(file)), 'big.csv');
    expect(o.frames).toBe(whole.value.trial.frames);
    expect(o.markers).toBe(whole.value.trial.markers);
  });

  it('names the knee epicondyle markers in the thigh as not rigid, and --drop-non-rigid re-estimates without them (Test_func_rknee)', () => {
    const file = bundledFile('c3d/Test_func_rknee.c3d');
    const seg = ['--reference', 'RTHI,RTHIB,RTHID,RKNE,RKNEM', '--moving', 'RTIB,RTIBF,RTIBD', '--method', 'sara'];
    const a = run('estimate', file, ...seg, '--json');
    expect(a.status, a.stderr).toBe(0);
    const o = JSON.parse(a.stdout.trim());
    expect(o.nonRigidMarkers.map((m) => m.label).sort()).toEqual(['RKNE', 'RKNEM']);
    for (const m of o.nonRigidMarkers) {
      expect(m.segment).toBe('reference');
      expect(m.relativeTo).toEqual(['RTHI', 'RTHIB', 'RTHID']);
      expect(m.rmsMm).toBeGreaterThan(3 * m.expectedRmsMm / 2);
    }
    expect(o.warnings.filter((w) => /^RKNEM? moves \d+\.\d mm RMS relative to RTHI,RTHIB,RTHID/.test(w))).toHaveLength(2);
    expect(a.stderr).toMatch(/RKNE \(reference\), RKNEM \(reference\) not rigid with their segment; --drop-non-rigid/);
    const text = run('estimate', file, ...seg);
    expect(text.stdout).toMatch(/warning: RKNE moves/);
    const b = run('estimate', file, ...seg, '--json', '--drop-non-rigid');
    expect(b.status, b.stderr).toBe(0);
    const d = JSON.parse(b.stdout.trim());
    expect(d.droppedMarkers.map((m) => m.label).sort()).toEqual(['RKNE', 'RKNEM']);
    expect(d.nonRigidMarkers).toEqual([]);
    expect(d.warnings.join()).not.toMatch(/RKNE/);
    expect(b.stderr).toMatch(/dropped RKNE \(reference\), RKNEM \(reference\)/);
    // The axis moves by several degrees (7.2 deg natively).
    const u = o.axis.lab.direction, v = d.axis.lab.direction;
    const deg = (Math.acos(Math.min(1, Math.abs(u[0] * v[0] + u[1] * v[1] + u[2] * v[2]))) * 180) / Math.PI;
    expect(deg).toBeGreaterThan(5);
    expect(deg).toBeLessThan(10);
  });

  it('names an unknown marker and suggests near matches', () => {
    const r = run('estimate', KNEE, '--reference', 'RTHI1,RTHI2,RTHX', '--moving', 'RLEG1,RLEG2,RLEG3');
    expect(r.status).toBe(1);
    expect(r.stderr).toMatch(/RTHX/);
  });

  it('segments suggests the right thigh (its cluster, not the epicondyles) and shank', () => {
    const r = run('segments', KNEE, '--json');
    expect(r.status, r.stderr).toBe(0);
    const s = JSON.parse(r.stdout);
    expect(s.reference.some((l) => l.startsWith('RTHI'))).toBe(true);
    expect(s.reference).not.toContain('RLFE');
    expect(s.reference).not.toContain('RMFE');
    expect(s.moving.some((l) => l.startsWith('RLEG'))).toBe(true);
    expect(s.landmarks).toEqual(['RLFE', 'RMFE']);
  });

  it('estimate without --reference/--moving uses the suggested segments, as the page does', () => {
    const r = run('estimate', bundledFile('c3d/Test_func_lhip.c3d'), '--json');
    expect(r.status, r.stderr).toBe(0);
    const x = JSON.parse(r.stdout.trim().split('\n')[0]);
    // A hip with its pelvis landmarks: SCoRE fused with the Harrington prediction.
    expect(x.method).toBe('fused');
    expect(x.status).toBe('ok');
    expect(x.fusion.functionalMethod).toBe('score');
    expect(x.plausibility).toEqual([]);
    const plain = JSON.parse(run('estimate', bundledFile('c3d/Test_func_lhip.c3d'), '--json', '--prior', 'none').stdout.trim().split('\n')[0]);
    expect(plain.method).toBe('score');
    expect(x.fusion.functionalWeight + x.fusion.anatomicalWeight).toBeCloseTo(1, 9);
    expect(x.fusion.functionalScale).toBeGreaterThanOrEqual(1);
    // The text output says what was fused and with what weights.
    const text = run('estimate', bundledFile('c3d/Test_func_lhip.c3d'));
    const parts = /\n {2}fused: functional \(score\) (\d+) %, anatomical \(harrington-2007, from this trial's landmarks\) (\d+) %; they differ by [\d.]+ mm \((agree|disagree) at the 99 % level\)/.exec(text.stdout);
    expect(parts, text.stdout).not.toBeNull();
    expect(Number(parts[1])).toBe(Math.round(100 * x.fusion.functionalWeight));
    expect(Number(parts[2])).toBe(Math.round(100 * x.fusion.anatomicalWeight));
    expect(r.stderr).toMatch(/suggested segments --reference \S*LASI\S* --moving (?=.*LTHI)(?!.*LTIB)/);
    expect(x.joint).toBe('hip');
    // One of the two alone is a usage error; a file with no joint in it says so.
    expect(run('estimate', KNEE, '--reference', 'RTHI1,RTHI2,RTHI3').status).toBe(2);
    const none = run('estimate', bundledFile('c3d/kyowadengyo.c3d'));
    expect(none.status).toBe(1);
    expect(none.stderr).toMatch(/no segments suggested/);
  });

  it('segments refuses a pair of bones that form no joint, with the reason', () => {
    const r = run('segments', bundledFile('c3d/kyowadengyo.c3d'), '--json');
    expect(r.status).toBe(1);
    const s = JSON.parse(r.stdout);
    expect(s.ok).toBe(false);
    expect(s.message).toMatch(/joint/);
  });

  it('convert writes CSV that reads back as the same trial', () => {
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const out = join(dir, 'knee.csv');
    expect(run('convert', KNEE, '--to', 'csv', '--out', out).status).toBe(0);
    const a = JSON.parse(run('info', KNEE, '--json').stdout);
    const b = JSON.parse(run('info', out, '--json').stdout);
    expect(b.frames).toBe(a.frames);
    expect(b.labels).toEqual(a.labels);
    expect(b.firstFrame).toBe(a.firstFrame);
    const ea = JSON.parse(run('estimate', KNEE, ...SEG, '--json').stdout);
    const eb = JSON.parse(run('estimate', out, ...SEG, '--json').stdout);
    for (let i = 0; i < 3; i++) expect(Math.abs(ea.axis.lab.point[i] - eb.axis.lab.point[i])).toBeLessThan(1e-3);
  });

  it('estimate --json carries the hinge reading and the fit starts; --fit-start and --schwartz-origin pass through', () => {
    const r = run('estimate', KNEE, ...SEG, '--method', 'geometric', '--json');
    expect(r.status, r.stderr).toBe(0);
    const o = JSON.parse(r.stdout.trim());
    expect(o.jointReading).toMatchObject({ kind: 'hinge' });
    expect(o.jointReading.ratio).toBeLessThan(o.jointReading.expectedHingeRatio * 1.25 + 0.3);
    expect(o.fitStarts.map((f) => f.from)).toEqual(['algebraic', 'sara']);
    expect(o.fitStarts.filter((f) => f.kept)).toHaveLength(1);
    const one = JSON.parse(run('estimate', KNEE, ...SEG, '--method', 'geometric', '--json', '--fit-start', 'algebraic').stdout.trim());
    expect(one.fitStarts.map((f) => f.from)).toEqual(['algebraic']);
    const bad = run('estimate', KNEE, ...SEG, '--fit-start', 'random');
    expect(bad.status).toBe(2);
    expect(bad.stderr).toMatch(/--fit-start must be one of best\|algebraic\|sara, got "random"/);
    const badOrigin = run('reproduce', '--trials', '1', '--schwartz-origin', 'lab');
    expect(badOrigin.status).toBe(2);
    expect(badOrigin.stderr).toMatch(/--schwartz-origin must be one of joint\|midpoint\|reference-centroid\|moving-centroid/);
  });

  it('reproduce --fit-start algebraic --schwartz-origin moving-centroid matches the native program with the same options', () => {
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const opts = ['--trials', '2', '--seed', '3', '--fit-start', 'algebraic', '--schwartz-origin', 'moving-centroid'];
    const r = run('reproduce', ...opts, '--out', join(dir, 'w.csv'));
    expect(r.status, r.stderr).toBe(0);
    const n = spawnSync('build-native/jointfit_reproduce', [...opts, '--out', join(dir, 'n.csv')]);
    expect(n.status).toBe(0);
    const d = spawnSync('build-native/jointfit_reproduce', ['--trials', '2', '--seed', '3', '--out', join(dir, 'd.csv')]);
    expect(d.status).toBe(0);
    const rows = (f) => readFileSync(join(dir, f), 'utf8').trim().split('\n').map((l) => l.split(','));
    const w = rows('w.csv'), v = rows('n.csv'), def = rows('d.csv');
    let differs = 0;
    for (let i = 1; i < w.length; i++) {
      if (w[i][3] === 'cylinder') continue;
      expect(Math.abs(Number(w[i][4]) - Number(v[i][4]))).toBeLessThanOrEqual(1e-5 * Math.abs(Number(v[i][4])));
      if (w[i][3].startsWith('schwartz') && w[i][4] !== def[i][4]) differs++;
    }
    expect(differs).toBeGreaterThan(30);  // the origin reached the grid
  });

  it('reproduce writes the grid CSV with the documented columns, equal to the native program', () => {
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const r = run('reproduce', '--trials', '3', '--seed', '4', '--out', join(dir, 'w.csv'));
    expect(r.status, r.stderr).toBe(0);
    const csv = readFileSync(join(dir, 'w.csv'), 'utf8').trim().split('\n');
    expect(csv[0]).toBe('scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm');
    expect(csv).toHaveLength(1 + 36 * 10);
    const n = spawnSync('build-native/jointfit_reproduce', ['--trials', '3', '--seed', '4', '--out', join(dir, 'n.csv')]);
    expect(n.status).toBe(0);
    const native = readFileSync(join(dir, 'n.csv'), 'utf8').trim().split('\n');
    // Same rows and the same rms to the printed 6 significant digits, except the cylinder fit,
    // whose iterations on short arcs diverge chaotically (the last bit decides; golden.test.js).
    for (let i = 1; i < csv.length; i++) {
      const w = csv[i].split(','), v = native[i].split(',');
      expect(w.slice(0, 4)).toEqual(v.slice(0, 4));
      expect(w[5]).toEqual(v[5]);
      if (w[3] === 'cylinder') continue;
      expect(w[6]).toEqual(v[6]);
      expect(Math.abs(Number(w[4]) - Number(v[4]))).toBeLessThanOrEqual(1e-5 * Math.abs(Number(v[4])));
    }
  });
});

// Strict options (web/cli/options.mjs): whatever a command does not understand is refused with
// one line that names it, and exit code 2, before any file is read.
describe('jointfit CLI option checking', () => {
  const refused = (r, pattern) => {
    expect(r.status, r.stdout + r.stderr).toBe(2);
    const lines = r.stderr.trim().split('\n');
    expect(lines, r.stderr).toHaveLength(1);
    expect(lines[0]).toMatch(pattern);
    expect(r.stdout).toBe('');
  };

  it.each([
    ['info', [KNEE, '--jsn'], /unknown option --jsn for info; did you mean --json\?/],
    ['estimate', [KNEE, ...SEG, '--bootstrp', '200'], /unknown option --bootstrp for estimate; did you mean --bootstrap\?/],
    ['estimate', [KNEE, ...SEG, '--bogus', '3'], /unknown option --bogus for estimate; options of estimate: --reference --moving --method .*--bootstrap/],
    ['estimate', [KNEE, ...SEG, '--refrence', 'A,B,C'], /unknown option --refrence for estimate; did you mean --reference\?/],
    ['segments', [KNEE, '--jason'], /unknown option --jason for segments; did you mean --json\?/],
    ['convert', [KNEE, '--too', 'csv'], /unknown option --too for convert; did you mean --to\?/],
    ['reproduce', ['--trails', '3'], /unknown option --trails for reproduce; did you mean --trials\?/],
    ['reproduce', ['--seed', '4', '--json'], /unknown option --json for reproduce; options of reproduce: --trials --seed --out --fit-start --schwartz-origin --layout --angle-law --planes-mm --global-rotation --global-translation --sensitivity --help/],
    ['estimate', [KNEE, ...SEG, '-x'], /unknown option -x for estimate; options of estimate: /],
    ['estimate', [KNEE, ...SEG, '--at-fame', '600'], /unknown option --at-fame for estimate; did you mean --at-frame\?/],
  ])('%s refuses an unknown or misspelt option: %j', (cmd, args, pattern) => refused(run(cmd, ...args), pattern));

  it.each([
    ['estimate', [KNEE, '--moving', 'RLEG1,RLEG2,RLEG3', '--reference'], /estimate --reference needs a value/],
    ['estimate', [KNEE, ...SEG, '--bootstrap', '--json'], /estimate --bootstrap needs an integer/],
    ['estimate', [KNEE, ...SEG, '--method'], /estimate --method needs a value \(sara\|.*\|all\|axes\|centres\)/],
    ['convert', [KNEE, '--to'], /convert --to needs a value \(csv\|trc\)/],
    ['convert', [KNEE, '--to', 'csv', '--out'], /convert --out needs a value/],
    ['reproduce', ['--trials'], /reproduce --trials needs an integer/],
  ])('%s refuses a missing value: %j', (cmd, args, pattern) => refused(run(cmd, ...args), pattern));

  it.each([
    ['estimate', [KNEE, ...SEG, '--bootstrap', '2OO'], /estimate --bootstrap needs an integer, got "2OO"/],
    ['estimate', [KNEE, ...SEG, '--at-frame', '600.5'], /estimate --at-frame needs an integer, got "600.5"/],
    ['estimate', [KNEE, ...SEG, '--bootstrap=-3'], /estimate --bootstrap must be at least 0, got -3/],
    ['reproduce', ['--trials', '1e3'], /reproduce --trials needs an integer, got "1e3"/],
    ['reproduce', ['--trials', '0'], /reproduce --trials must be at least 1, got 0/],
    ['reproduce', ['--seed', 'x'], /reproduce --seed needs an integer, got "x"/],
  ])('%s refuses a malformed number: %j', (cmd, args, pattern) => refused(run(cmd, ...args), pattern));

  it.each([
    ['estimate', [KNEE, ...SEG, '--method', 'saraa'], /estimate --method must be one of sara\|.*, got "saraa"/],
    ['convert', [KNEE, '--to', 'c3d'], /convert --to must be one of csv\|trc, got "c3d"/],
    ['info', [KNEE, '--json=yes'], /info --json takes no value, got "yes"/],
    ['segments', [KNEE, KNEE], /segments takes 1 FILE, got 2/],
    ['reproduce', ['--trials', '3', 'extra.csv'], /reproduce takes no FILE, got "extra.csv"/],
    ['info', ['--json'], /info needs at least one FILE/],
  ])('%s refuses a bad value or argument count: %j', (cmd, args, pattern) => refused(run(cmd, ...args), pattern));

  it('accepts every valid option, in both spellings, and negative numbers as values', () => {
    const a = run('estimate', KNEE, ...SEG, '--method=sara', '--frames', '200-700', '--at-frame=600', '--bootstrap', '0', '--json');
    expect(a.status, a.stderr).toBe(0);
    const o = JSON.parse(a.stdout);
    expect(o.axis.lab.frame).toBe(600);
    expect(o.framesUsed).toBe(501);
    // a negative number is a value (not an option); the library then refuses the frame, exit 1
    const b = run('estimate', KNEE, ...SEG, '--at-frame', '-5', '--json');
    expect(b.status).toBe(1);
    expect(b.stderr).toMatch(/--at-frame -5 is before the file's first frame 100/);
    // and so is a frame before the first one (was silently the default frame)
    expect(run('estimate', KNEE, ...SEG, '--at-frame', '50', '--json').stderr).toMatch(/--at-frame 50 is before the file's first frame 100/);
    expect(run('info', KNEE, '--json').status).toBe(0);
    expect(run('segments', KNEE, '--json').status).toBe(0);
    const h = run('estimate', '--help');
    expect(h.status).toBe(0);
    expect(h.stdout).toMatch(/^usage:/);
  });

  it('the option tables are what the parser uses: one line adds an option', async () => {
    const { OPTIONS, parseOptions, nearestOption, UsageError } = await import('../../web/cli/options.mjs');
    const saved = OPTIONS.estimate.slice();
    try {
      OPTIONS.estimate.push({ name: 'drop-non-rigid', kind: 'flag' }, { name: 'accuracy', kind: 'int', min: 1 },
        { name: 'fit-start', kind: 'enum', values: ['algebraic', 'sara', 'best'] }, { name: 'tolerance', kind: 'number' });
      const p = parseOptions('estimate', ['f.c3d', '--drop-non-rigid', '--accuracy', '20', '--fit-start=best', '--tolerance', '-1.5e-3']);
      expect(p).toEqual({ files: ['f.c3d'], opts: { 'drop-non-rigid': true, accuracy: 20, 'fit-start': 'best', tolerance: -0.0015 } });
      expect(() => parseOptions('estimate', ['f.c3d', '--tolerance', '1.2.3'])).toThrow(/--tolerance needs a number, got "1.2.3"/);
      expect(() => parseOptions('estimate', ['f.c3d', '--fit-start', 'worst'])).toThrow(UsageError);
      expect(nearestOption('estimate', 'acuracy')).toEqual({ option: '--accuracy', distance: 1 });
    } finally {
      OPTIONS.estimate.splice(0, OPTIONS.estimate.length, ...saved);
    }
  });
});

describe('jointfit CLI without a built module', () => {
  it('says to run npm run build, builds and installs nothing, and exits 2', () => {
    // a copy of the CLI next to an empty src/wasm: the module is missing
    const dir = mkdtempSync(join(tmpdir(), 'jf-nowasm-'));
    mkdirSync(join(dir, 'web/src/wasm'), { recursive: true });
    cpSync('web/cli', join(dir, 'web/cli'), { recursive: true });
    cpSync('web/src/lib', join(dir, 'web/src/lib'), { recursive: true });
    cpSync('web/src/generated', join(dir, 'web/src/generated'), { recursive: true });  // the core's tables, committed
    writeFileSync(join(dir, 'package.json'), '{"type":"module"}');
    const r = spawnSync('node', [join(dir, 'web/cli/jointfit.mjs'), 'info', KNEE], { encoding: 'utf8', cwd: dir, timeout: 20000 });
    expect(r.status).toBe(2);
    const lines = r.stderr.trim().split('\n');
    expect(lines).toHaveLength(1);
    expect(lines[0]).toMatch(/not built; run `npm run build`/);
    expect(r.stdout).toBe('');
    expect(readdirSync(join(dir, 'web/src/wasm'))).toEqual([]);
    expect(readdirSync(dir).sort()).toEqual(['package.json', 'web']);
  });
});
