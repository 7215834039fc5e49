// The page's core worker: CoreWorker (core-worker.js) over a Web Worker started from the inlined
// worker bundle, which works from file:// and from a server alike.
import { CoreWorker as Base } from './core-worker.js';
import workerSource from 'virtual:jointfit-core-worker';

/** A new core worker from the inlined worker bundle. */
export function spawnCoreWorker() {
  const url = URL.createObjectURL(new Blob([workerSource], { type: 'text/javascript' }));
  const w = new Worker(url, { name: 'jointfit-core' });
  setTimeout(() => URL.revokeObjectURL(url), 60000);
  return w;
}

/** A CoreWorker on the page's own worker unless told otherwise. */
export class CoreWorker extends Base {
  constructor(spawn = spawnCoreWorker) { super(spawn); }
}
