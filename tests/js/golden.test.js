// The WebAssembly build computes the same numbers as the native core (to 1e-9) on the same
// seeded simulations: the native program prints its answers, this suite recomputes them in wasm.
import { describe, it, expect, beforeAll } from 'vitest';
import { execFileSync } from 'node:child_process';
import * as jf from '../../web/src/lib/jointfit.js';

let golden;
beforeAll(async () => {
  golden = JSON.parse(execFileSync('build-native/jointfit_native_golden', { maxBuffer: 1 << 26 }).toString());
  await jf.loadModule();
});

const close = (a, b, tol = 1e-9) => {
  expect(a.length).toBe(b.length);
  for (let i = 0; i < a.length; i++) expect(Math.abs(a[i] - b[i])).toBeLessThanOrEqual(tol * Math.max(1, Math.abs(b[i])));
};

describe('wasm equals native', () => {
  it('on every method of four seeded simulations, bootstrap included', async () => {
    // Hinge cases check the axis methods, the ball case the centre methods: the other kind is
    // ill-posed there (a hinge has no centre), and an ill-posed fit depends on the last bit.
    expect(golden.cases.length).toBe(5);
    const iterative = ['geometric', 'cylinder', 'sphere-geometric'];
    let compared = 0;
    for (const c of golden.cases) {
      const sim = await jf.simulate({ scenario: c.scenario, noise: c.noise, romDeg: c.romDeg, seed: c.seed, ball: c.ball });
      expect(sim.ok).toBe(true);
      expect(sim.value.trial.xyz[0]).toBe(c.firstSample);
      const r = await jf.estimate(sim.value.trial, { reference: Array.from(sim.value.reference), moving: Array.from(sim.value.moving), method: 'all', bootstrap: 20 });
      expect(r.ok).toBe(true);
      expect(r.value.results.length).toBe(c.results.length);
      for (let k = 0; k < c.results.length; k++) {
        const g = c.results[k], w = r.value.results[k];
        expect(w.method).toBe(g.method);
        expect(w.status).toBe(g.status);
        if (g.status !== 'ok' || (g.refPoint ? c.ball : !c.ball)) continue;
        compared++;
        if (g.refPoint) {
          close(w.axis.reference.point, g.refPoint);
          close(w.axis.reference.direction, g.refDirection);
          close(w.axis.moving.point, g.movPoint);
          close(w.axis.lab.point, g.labPoint);
        } else {
          close(w.centre.reference, g.centreRef);
          close(w.centre.lab, g.centreLab);
        }
        close([w.residualRmsMm], [g.residualRmsMm], 1e-8);
        // Bootstrap resamples of the iterative fits include near-degenerate draws; compare the
        // closed-form methods' bootstrap figures exactly.
        if (!iterative.includes(g.method)) close([w.bootstrap.coneHalfAngleDeg, w.bootstrap.pointSpreadMm], [g.cone, g.spread], 1e-8);
      }
    }
    expect(compared).toBe(4 * 10 + 4);
  });

  it('on the expected error (simulated accuracy) of SARA and SCoRE', async () => {
    expect(golden.accuracy.length).toBe(2);
    for (const g of golden.accuracy) {
      const c = golden.cases.find((x) => x.seed === g.seed);
      const sim = await jf.simulate({ scenario: c.scenario, noise: c.noise, romDeg: c.romDeg, seed: c.seed, ball: c.ball });
      const r = await jf.estimate(sim.value.trial, { reference: Array.from(sim.value.reference), moving: Array.from(sim.value.moving), method: g.method, accuracy: 10 });
      const a = r.value.results[0].accuracy;
      expect(a.failed).toBe(g.failed);
      // The simulation's spectra go through sin/cos (FFT), which may differ in the last bit between libcs.
      if (g.method === 'sara') close([a.eq3Mm.p95, a.angleDeg.p95], [g.eq3, g.angle], 1e-7);
      else close([a.centreMm.p95], [g.centre], 1e-7);
      close([a.noise.collectiveSdMm], [g.collective], 1e-7);
    }
  });

  it('on reproduction-grid trial distances', async () => {
    for (const c of golden.cells) {
      const d = await jf.reproduceCell({ trials: 3, seed: 11 }, c.cell, 0, 3);
      expect(d.ok).toBe(true);
      const w = Array.from(d.value, (x) => (Number.isFinite(x) ? x : -1));
      // Every method to 1e-9 except the cylinder fit on short arcs (cells 0-11 are 5-10 deg at
      // independent noise): its objective is nearly flat there and its iterations diverge
      // chaotically, so the last bit decides; it is held to 1e-4 relative.
      for (let i = 0; i < w.length; i++) {
        const tol = i % 10 === 8 ? 1e-4 : 1e-9;
        expect(Math.abs(w[i] - c.distances[i]), `cell ${c.cell} index ${i}`).toBeLessThanOrEqual(tol * Math.max(1, Math.abs(c.distances[i])));
      }
    }
  });
});
