// Runs web/src/worker/worker.js inside a Node worker thread, as a browser would run it in a Web
// Worker: `self.onmessage` receives { data }, `self.postMessage` answers with transfers.
import { parentPort } from 'node:worker_threads';

globalThis.self = globalThis;
globalThis.postMessage = (msg, transfer) => parentPort.postMessage(msg, transfer);
await import('../../../web/src/worker/worker.js');
parentPort.on('message', (data) => globalThis.onmessage({ data }));
