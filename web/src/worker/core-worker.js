// The caller's side of the worker protocol (see handlers.js, protocol.d.ts), for any Worker-like
// object: the page's Web Worker (client.js) or a Node worker thread (web/cli/node-worker.mjs).
// call() returns a promise of { ok, value | error } and never rejects. A worker that dies (a trap
// in the core, or cancel()) is replaced on the next call; its pending calls resolve with an error.
import { buffersOf } from './transfer.js';

export class CoreWorker {
  /** @param spawn () => a Worker-like object (postMessage, terminate, onmessage, onerror) */
  constructor(spawn) {
    this.spawn = spawn;
    this.worker = null;
    this.pending = new Map();
    this.nextId = 1;
  }

  ensure() {
    if (this.worker) return this.worker;
    const w = this.spawn();
    w.onmessage = (e) => this.receive(e.data);
    w.onerror = (e) => {
      e?.preventDefault?.();
      this.fail('worker-crashed', `the computation worker stopped: ${e?.message ?? 'unknown error'}`);
    };
    this.worker = w;
    return w;
  }

  receive(msg) {
    const p = this.pending.get(msg.id);
    if (!p) return;
    if (msg.type === 'progress') { p.onProgress?.(msg.done, msg.total, msg.stage); return; }
    this.pending.delete(msg.id);
    p.resolve(msg.ok ? { ok: true, value: msg.value } : { ok: false, error: msg.error });
    if (msg.fatal) this.restart();
  }

  fail(code, message) {
    const pending = [...this.pending.values()];
    this.pending.clear();
    this.restart();
    for (const p of pending) p.resolve({ ok: false, error: { code, message } });
  }

  restart() {
    this.worker?.terminate();
    this.worker = null;
  }

  /**
   * Sends { id, type, data }. options.transfer: true to transfer the buffers under data (the
   * caller gives them up); onProgress(done, total, stage).
   */
  call(type, data = {}, { onProgress, transfer = false } = {}) {
    const id = this.nextId++;
    return new Promise((resolve) => {
      this.pending.set(id, { resolve, onProgress });
      try {
        this.ensure().postMessage({ id, type, data }, transfer ? [...buffersOf(data)] : []);
      } catch (e) {
        this.pending.delete(id);
        resolve({ ok: false, error: { code: 'invalid-input', message: `could not send to the worker: ${e.message}` } });
      }
    });
  }

  /** Stops whatever is running; pending calls resolve with code 'cancelled'. */
  cancel() { this.fail('cancelled', 'cancelled'); }

  dispose() { this.cancel(); }
}
