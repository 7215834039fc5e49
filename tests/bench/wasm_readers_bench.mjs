// Reader throughput in wasm (Node) on the large generated C3D and CSV that the native reader
// bench writes (same files, so the figures compare). JSON lines like the other benches.
// Each file is read in a fresh Node process, because a wasm heap never shrinks: the heap peak of
// one format would otherwise hide the next one's. heap_ratio = wasm heap at its peak / decoded
// trial (frames x markers x 3 doubles); median_s is readTrial end to end (bytes in, trial out:
// a copy of the marker data the caller keeps). The "open-" rows are openTrial, as the page's
// worker reads a file: the trial kept in the module and its marker data handed over as a view
// (released after each run).
//   node tests/bench/wasm_readers_bench.mjs [--quick] [--lib path/to/jointfit.js]
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
const libArg = args.indexOf('--lib');
const lib = libArg >= 0 ? resolve(args[libArg + 1]) : fileURLToPath(new URL('../../web/src/lib/jointfit.js', import.meta.url));
const childArg = args.indexOf('--child');

if (childArg >= 0) {
  const [file, bench] = [args[childArg + 1], args[childArg + 2]];
  const jf = await import(pathToFileURL(lib).href);
  const M = await jf.loadModule();
  const bytes = new Uint8Array(readFileSync(file));
  const times = [];
  let frames = 0, markers = 0, heapPeak = 0;
  for (let i = 0; i < 3; i++) {
    const t0 = performance.now();
    const open = bench.startsWith('open-');
    const r = await (open ? jf.openTrial : jf.readTrial)(bytes, file.endsWith('.c3d') ? 'bench.c3d' : 'bench.csv');
    times.push((performance.now() - t0) / 1000);
    if (!r.ok) throw new Error(`${file}: ${r.error.message}`);
    frames = r.value.trial.frames;
    markers = r.value.trial.markers;
    heapPeak = Math.max(heapPeak, M.HEAP8.buffer.byteLength);
    if (open) await jf.releaseTrial(r.value.handle);
  }
  times.sort((a, b) => a - b);
  const s = times[1];
  const decoded = frames * markers * 3 * 8;
  process.stdout.write(JSON.stringify({ bench, impl: 'wasm', bytes: bytes.length, frames, median_s: s,
    mb_per_s: bytes.length / 1e6 / s, wasm_heap_mb: heapPeak / 1e6, decoded_trial_mb: decoded / 1e6,
    heap_ratio: heapPeak / decoded }) + '\n');
} else {
  const dir = mkdtempSync(join(tmpdir(), 'jf-bench-'));
  const quick = args.includes('--quick');
  const here = fileURLToPath(new URL('../..', import.meta.url));
  execFileSync(join(here, 'build-native/jointfit_native_bench_readers'), ['--write', dir, ...(quick ? ['--frames', '20000'] : [])]);
  for (const [name, bench] of [['bench.c3d', 'read-c3d'], ['bench.c3d', 'open-c3d'], ['bench.csv', 'read-csv'], ['bench.csv', 'open-csv']]) {
    const out = execFileSync(process.execPath, [fileURLToPath(import.meta.url), '--lib', lib, '--child', join(dir, name), bench],
      { maxBuffer: 1 << 20 });
    process.stdout.write(out);
  }
  rmSync(dir, { recursive: true, force: true });
}
