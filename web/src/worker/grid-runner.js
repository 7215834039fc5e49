// The paper's experiment (§2.3) on a pool of core workers: teaching mode's grid (Web Workers) and
// `jointfit reproduce` (Node worker threads, web/cli/node-worker.mjs).
//
// Each of the 36 cells' trials is cut into chunks that the workers pull from one queue in cell
// order, so both cores stay busy and the cells complete one after another (the plots fill in as
// they go). Every trial is seeded by (seed, cell, trial) in the core, so the split does not change
// a number: a cell's distances are put back in trial order and summarised by the core exactly as
// `jointfit reproduce` does, and the rows give the same CSV byte for byte.
//
// No WebAssembly on this side: the workers hold the module.
import { CoreWorker } from './core-worker.js';
import { checkOption } from '../lib/schema.js';

const CANCELLED = { ok: false, error: { code: 'cancelled', message: 'cancelled' } };

/** Trials per chunk: about two chunks per worker per cell, at least one trial. */
export function defaultChunk(trials, workers) {
  return Math.max(1, Math.ceil(trials / (2 * workers)));
}

/** The chunks [begin, end) of every cell, in the order the workers take them. */
export function planChunks(cells, trials, chunk) {
  const out = [];
  for (let cell = 0; cell < cells; cell++)
    for (let begin = 0; begin < trials; begin += chunk) out.push({ cell, begin, end: Math.min(trials, begin + chunk) });
  return out;
}

export class GridRunner {
  /**
   * @param workers  how many core workers (default navigator.hardwareConcurrency, at least 1)
   * @param spawn    Worker factory for CoreWorker (the page's spawnCoreWorker, or the CLI's)
   */
  constructor({ workers, spawn } = {}) {
    const n = workers ?? (globalThis.navigator?.hardwareConcurrency || 2);
    this.size = Math.max(1, Math.floor(n));
    this.spawn = spawn;
    this.pool = [];
    this.generation = 0;
    this.running = false;
    this.grid = null;
    this.warming = null;
  }

  workersReady() {
    while (this.pool.length < this.size) this.pool.push(new CoreWorker(this.spawn));
    return this.pool;
  }

  /**
   * Starts the workers and warms their grid code (two trials each), so that the first run does
   * not pay for compiling and for the baseline tier. Resolves { ok } when every worker is warm;
   * a run started meanwhile simply queues behind the warm-up.
   */
  warm() {
    if (!this.warming) {
      const pool = this.workersReady();
      const warming = Promise.all(pool.map((w) => w.call('warmGrid'))).then((all) => {
        const bad = all.find((r) => !r.ok);
        // Cancelled or failed: the next warm() tries again (unless a newer warm-up has begun).
        if (bad && this.warming === warming) this.warming = null;
        return bad ?? { ok: true, value: 'warm' };
      });
      this.warming = warming;
    }
    return this.warming;
  }

  /** { cells: [{scenario, noise, romDeg}], methods } from the core (asked once). */
  async gridSpec() {
    if (this.grid) return { ok: true, value: this.grid };
    const r = await this.workersReady()[0].call('reproductionGrid');
    if (r.ok) this.grid = r.value;
    return r;
  }

  /**
   * Runs the grid. options: { trials, seed, chunk? } (plus any ReproductionOptions).
   * callbacks: onCell(cellIndex, rows) as each cell completes; onProgress(trialsDone, trialsTotal, cellsDone).
   * Resolves { ok, value: rows in grid order (the CLI's order) } or { ok: false, error } —
   * code 'cancelled' after cancel().
   */
  async run(options, { onCell = () => {}, onProgress = () => {} } = {}) {
    const { trials, seed, chunk: chunkOption, ...rest } = options ?? {};
    // The core's types and ranges (schema.json's reproduce).
    for (const [key, value] of [['trials', trials], ['seed', seed]]) {
      const bad = checkOption('reproduce', key, value);
      if (bad) return { ok: false, error: { code: 'invalid-input', message: bad } };
    }
    if (this.running) return { ok: false, error: { code: 'busy', message: 'a grid is already running' } };
    this.running = true;
    const generation = ++this.generation;
    const live = () => generation === this.generation;
    try {
      const spec = await this.gridSpec();
      if (!live()) return CANCELLED;
      if (!spec.ok) return spec;
      const cells = spec.value.cells.length, methods = spec.value.methods.length;
      const chunk = chunkOption ?? defaultChunk(trials, this.size);
      const queue = planChunks(cells, trials, chunk);
      const cellOptions = { ...rest, trials, seed };
      const pieces = Array.from({ length: cells }, () => []);
      const left = Array.from({ length: cells }, (_, c) => queue.filter((q) => q.cell === c).length);
      const rows = new Array(cells);
      let trialsDone = 0, cellsDone = 0, error = null;
      const total = cells * trials;

      // A completed cell's summary is asked for without waiting for it: the worker answers it
      // before its next chunk (a worker takes its messages in order), and the page draws the cell
      // while that chunk runs, so neither the round trip nor the drawing leaves a core idle.
      const summaries = [];
      const work = async (w) => {
        while (queue.length && !error && live()) {
          const job = queue.shift();
          const d = await w.call('reproduceCell', { options: cellOptions, cell: job.cell, begin: job.begin, end: job.end });
          if (!live()) return;
          if (!d.ok) { error = error ?? d.error; return; }
          pieces[job.cell].push({ begin: job.begin, distances: d.value });
          trialsDone += job.end - job.begin;
          onProgress(trialsDone, total, cellsDone);
          if (--left[job.cell] > 0) continue;
          // The cell is complete: its distances in trial order, summarised by the core.
          const all = new Float64Array(trials * methods);
          for (const p of pieces[job.cell]) all.set(p.distances, p.begin * methods);
          pieces[job.cell] = null;
          const cell = job.cell;
          summaries.push(w.call('summariseCell', { cell, distances: all, trials }, { transfer: true }).then((s) => {
            if (!live()) return;
            if (!s.ok) { error = error ?? s.error; return; }
            rows[cell] = s.value;
            cellsDone++;
            onCell(cell, s.value);
            onProgress(trialsDone, total, cellsDone);
          }));
        }
      };
      await Promise.all(this.workersReady().map(work));
      await Promise.all(summaries);
      if (!live()) return CANCELLED;
      if (error) {
        this.stopWorkers();
        return { ok: false, error };
      }
      return { ok: true, value: rows.flat() };
    } finally {
      if (live()) this.running = false;
    }
  }

  stopWorkers() {
    this.warming = null;  // (the workers are replaced by cold ones)
    for (const w of this.pool) w.cancel();
  }

  /** Stops a running grid at once (the workers are terminated; the next run starts fresh ones). */
  cancel() {
    if (!this.running) return;
    this.generation++;
    this.running = false;
    this.stopWorkers();
  }

  dispose() {
    this.cancel();
    for (const w of this.pool) w.dispose();
    this.pool = [];
  }
}
