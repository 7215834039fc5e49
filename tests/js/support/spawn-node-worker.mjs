// A Worker-like object (postMessage, terminate, onmessage, onerror) over a Node worker thread
// running the core worker, for CoreWorker in tests.
import { Worker } from 'node:worker_threads';

export function spawnNodeCoreWorker() {
  const w = new Worker(new URL('./node-core-worker.mjs', import.meta.url));
  const facade = {
    onmessage: null, onerror: null,
    postMessage: (msg, transfer) => w.postMessage(msg, transfer),
    terminate: () => { w.terminate(); },
  };
  w.on('message', (data) => facade.onmessage?.({ data }));
  w.on('error', (e) => facade.onerror?.({ message: e.message, preventDefault() {} }));
  return facade;
}
