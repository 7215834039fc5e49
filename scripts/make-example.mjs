// Writes public/examples/virtual-knee.csv: a small, realistic knee functional trial made from the
// project's own virtual joint (paper §2.1 marker layout and axis, from the simulator), moved the
// way a subject moves in a functional trial, so a first-time user has data to try:
//   - knee flexion 5..90 deg and back, twice in 3 s (smooth, not the simulator's random angles);
//   - the whole leg swinging about the hip (both segments moving, the joint moving in space);
//   - skin-marker artefact: each cluster slides and deforms smoothly with the knee angle
//     (a few mm, as reported for thigh and shank markers) plus 0.3 mm measurement noise;
//   - a few gaps (SHK3 occluded for 12 frames, THI2 for 5).
// Regenerate with: node scripts/make-example.mjs
import { writeFileSync } from 'node:fs';
import * as jf from '../web/src/lib/jointfit.js';

const FRAMES = 300, RATE = 100;
const sim = await jf.simulate({ scenario: 'A', noise: 'independent', noiseSdMm: 0, romDeg: 30, frames: 2, seed: 2026, globalTranslationMm: 0 });
if (!sim.ok) throw new Error(sim.error.message);
const s = sim.value, t0 = s.trial, M = t0.markers;
const axisP = Array.from(s.axisDesign.point), axisD = Array.from(s.axisDesign.direction);
const at = (f, m) => [0, 1, 2].map((k) => t0.xyz[(f * M + m) * 3 + k]);

// Rodrigues rotation of p about the line (c, unit u) by a degrees.
function rotate(p, c, u, a) {
  const th = (a * Math.PI) / 180, co = Math.cos(th), si = Math.sin(th);
  const v = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
  const d = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  const x = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
  return [0, 1, 2].map((k) => c[k] + v[k] * co + x[k] * si + u[k] * d * (1 - co));
}
const add = (a, b, k = 1) => [a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]];
const unit = (a) => { const n = Math.hypot(...a); return a.map((x) => x / n); };
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];

// Design positions: the reference (thigh) markers as simulated; the moving (shank) markers
// rotated back to 0 deg about the design axis.
const ref = Array.from(s.reference), mov = Array.from(s.moving);
const thigh = ref.map((m) => at(0, m));
const shank = mov.map((m) => rotate(at(0, m), axisP, axisD, -s.angleDeg[0]));
const centroid = (ps) => ps.reduce((a, p) => add(a, p, 1 / ps.length), [0, 0, 0]);
const toThigh = add(centroid(thigh), axisP, -1);
const dotp = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const up = unit(add(toThigh, axisD, -dotp(toThigh, axisD))); // knee -> thigh, across the axis
const hip = add(axisP, up, 420);                               // hip about 42 cm above the knee
const side = unit(cross(up, axisD));

// A small deterministic generator for the noise (xorshift32 + Box-Muller).
let seed = 20261213;
const rnd = () => { seed ^= seed << 13; seed >>>= 0; seed ^= seed >>> 17; seed ^= seed << 5; seed >>>= 0; return seed / 4294967296; };
const gauss = () => Math.sqrt(-2 * Math.log(rnd() + 1e-12)) * Math.cos(2 * Math.PI * rnd());
const artefact = [...thigh, ...shank].map(() => ({ dir: unit([gauss(), gauss(), gauss()]), size: 1 + 2 * rnd(), phase: 2 * Math.PI * rnd() }));

// Into a gait-lab frame (Z up, X along the knee axis, the knee 500 mm above the floor).
const forward = cross(up, axisD);
const toLab = (q) => { const v = add(q, axisP, -1); return [300 + dotp(v, axisD), 800 + dotp(v, forward), 500 + dotp(v, up)]; };

const xyz = new Float64Array(FRAMES * M * 3);
for (let f = 0; f < FRAMES; f++) {
  const time = f / RATE, w = (2 * Math.PI * time) / 1.5;
  const knee = 5 + 42.5 * (1 - Math.cos(w));                  // 5..90 deg
  const hipFlex = 25 * Math.sin(w + 0.6);                     // the leg swings about the hip
  const hipAbd = 4 * Math.sin(0.5 * w);
  const sway = [8 * Math.sin(0.3 * w), 5 * Math.cos(0.4 * w), 3 * Math.sin(0.7 * w)];
  const place = (p) => add(rotate(rotate(p, hip, axisD, hipFlex), hip, side, hipAbd), sway);
  const kneeRad = (knee * Math.PI) / 180;
  // Cluster slide along the thigh/shank with flexion (skin moving over bone), and per-marker
  // smooth deformation.
  const slide = [add([0, 0, 0], up, 4 * Math.sin(kneeRad)), add([0, 0, 0], up, -3 * Math.sin(kneeRad))];
  const markers = [
    ...thigh.map((p, i) => ({ m: ref[i], p: add(p, slide[0]), a: artefact[i] })),
    ...shank.map((p, i) => ({ m: mov[i], p: add(rotate(p, axisP, axisD, knee), slide[1]), a: artefact[thigh.length + i] })),
  ];
  for (const { m, p, a } of markers) {
    const deform = add([0, 0, 0], a.dir, a.size * Math.sin(kneeRad + a.phase));
    const q = place(add(p, deform));
    const lab = toLab(q);
    for (let k = 0; k < 3; k++) xyz[(f * M + m) * 3 + k] = lab[k] + 0.3 * gauss();
  }
}
const trial = { frames: FRAMES, markers: M, xyz, rateHz: RATE, firstFrame: 1,
  labels: Array.from({ length: M }, (_, m) => (ref.includes(m) ? `THI${ref.indexOf(m) + 1}` : `SHK${mov.indexOf(m) + 1}`)) };
for (const [label, from, n] of [['SHK3', 120, 12], ['THI2', 40, 5]]) {
  const m = trial.labels.indexOf(label);
  for (let f = from; f < from + n; f++) for (let c = 0; c < 3; c++) xyz[(f * M + m) * 3 + c] = NaN;
}
const csv = await jf.convert(trial, 'csv');
if (!csv.ok) throw new Error(csv.error.message);
writeFileSync(new URL('../public/examples/virtual-knee.csv', import.meta.url), csv.value);
console.log(`wrote public/examples/virtual-knee.csv (${csv.value.length} bytes)`);
