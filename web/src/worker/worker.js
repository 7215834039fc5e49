// The core worker: the WebAssembly module lives here, so the page never freezes.
//
// In the page's bundle the module's wasm travels gzip-compressed (see vite.config.js, which moves
// it out of the Emscripten module's data URI into `wasmGzipBase64`); it is unpacked here with the
// browser's DecompressionStream and handed to the module. Run as-is (Node tests), the module
// carries its own wasm and `wasmGzipBase64` is undefined.
import * as glue from '../wasm/jointfit.mjs';
import { configureModule } from '../lib/jointfit.js';
import { serve } from './handlers.js';

const packed = glue.wasmGzipBase64;
if (packed) {
  configureModule(async () => {
    const gz = Uint8Array.from(atob(packed), (c) => c.charCodeAt(0));
    const stream = new Blob([gz]).stream().pipeThrough(new DecompressionStream('gzip'));
    return { wasmBinary: new Uint8Array(await new Response(stream).arrayBuffer()) };
  });
}

self.onmessage = serve(self);
