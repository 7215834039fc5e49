// The core worker (web/src/worker/worker.js) in a Node worker thread, as a browser runs it in a
// Web Worker: `self.onmessage` receives { data }, `self.postMessage` answers with transfers.
// spawnNodeCoreWorker() gives the Worker-like object CoreWorker expects, for the CLI's grid and
// for the tests.
import { Worker, isMainThread, parentPort, workerData } from 'node:worker_threads';
import { cpus } from 'node:os';
import { GridRunner } from '../src/worker/grid-runner.js';

if (!isMainThread && workerData?.jointfitCoreWorker) {
  globalThis.self = globalThis;
  globalThis.postMessage = (msg, transfer) => parentPort.postMessage(msg, transfer);
  await import('../src/worker/worker.js');
  parentPort.on('message', (data) => globalThis.onmessage({ data }));
}

/** A Worker-like object (postMessage, terminate, onmessage, onerror) over a new worker thread. */
export function spawnNodeCoreWorker() {
  const w = new Worker(new URL(import.meta.url), { workerData: { jointfitCoreWorker: true } });
  const facade = {
    onmessage: null, onerror: null,
    postMessage: (msg, transfer) => w.postMessage(msg, transfer),
    terminate: () => { w.terminate(); },
  };
  w.on('message', (data) => facade.onmessage?.({ data }));
  w.on('error', (e) => facade.onerror?.({ message: e.message, preventDefault() {} }));
  return facade;
}

/**
 * The paper's grid on one worker thread per core, through the same pool as teaching mode
 * (web/src/worker/grid-runner.js): rows in grid order, the CSV byte for byte the page's.
 * onCell(cellsDone, cells) as each cell completes. Throws on a core error.
 */
export async function reproduceOnThreads(options, onCell = () => {}, threads = cpus().length) {
  const runner = new GridRunner({ workers: threads, spawn: spawnNodeCoreWorker });
  let done = 0;
  try {
    const spec = await runner.gridSpec();
    if (!spec.ok) throw new Error(`${spec.error.message} [${spec.error.code}]`);
    const cells = spec.value.cells.length;
    const r = await runner.run(options, { onCell: () => onCell(++done, cells) });
    if (!r.ok) throw new Error(`${r.error.message} [${r.error.code}]`);
    return r.value;
  } finally {
    runner.dispose();
  }
}
