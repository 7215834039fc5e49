// vite serves and builds the app from web/. SINGLE=1 builds one self-contained HTML file
// (dist/jointfit.html) that works from file:// with no server.
//
// The core worker (web/src/worker/worker.js, which holds the WebAssembly module) is bundled on
// its own and handed to the page as a JavaScript string (virtual:jointfit-core-worker); the page
// starts it from a Blob. One code path for the server and for file://, and the wasm, already
// base64 inside the module, is not base64-encoded a second time as an inline worker would be.
import { defineConfig, build } from 'vite';
import { viteSingleFile } from 'vite-plugin-singlefile';
import { fileURLToPath } from 'node:url';
import { gzipSync } from 'node:zlib';
import { licencePanel } from './scripts/licences.mjs';

const WORKER_ENTRY = fileURLToPath(new URL('./web/src/worker/worker.js', import.meta.url));

// The Emscripten module carries its wasm as a base64 data URI (SINGLE_FILE, the one format that
// works in Node, Vite and file://). For the page, the wasm is gzip-compressed (666 KB -> ~250 KB)
// and exported as `wasmGzipBase64`; the data URI is left empty and the worker passes the unpacked
// bytes as Module.wasmBinary, which the module's loader uses before looking at its URI.
function packWasm() {
  const prefix = 'wasmBinaryFile="data:application/octet-stream;base64,';
  return {
    name: 'jointfit-pack-wasm',
    transform(code, id) {
      if (!id.endsWith('/wasm/jointfit.mjs')) return null;
      const start = code.indexOf(prefix) + prefix.length;
      const end = code.indexOf('"', start);
      if (start < prefix.length || end < 0) this.error('jointfit.mjs has no inlined wasm; is it built with SINGLE_FILE?');
      const wasm = Buffer.from(code.slice(start, end), 'base64');
      const packed = gzipSync(wasm, { level: 9 }).toString('base64');
      return { code: code.slice(0, start) + code.slice(end) + `\nexport const wasmGzipBase64 = ${JSON.stringify(packed)};\n`, map: null };
    },
  };
}

function coreWorkerSource() {
  const id = '\0jointfit-core-worker';
  return {
    name: 'jointfit-core-worker',
    resolveId: (source) => (source === 'virtual:jointfit-core-worker' ? id : null),
    async load(source) {
      if (source !== id) return null;
      const out = await build({
        configFile: false, logLevel: 'warn', publicDir: false,
        // The Emscripten module reads import.meta.url for its own location; in the worker that is
        // the worker's (Blob) URL. With the wasm inlined nothing is fetched from it.
        define: { 'import.meta.url': 'self.location.href' },
        plugins: [packWasm()],
        build: {
          write: false, minify: true, target: 'es2022', reportCompressedSize: false,
          lib: { entry: WORKER_ENTRY, formats: ['iife'], name: 'jointfitCoreWorker', fileName: () => 'worker.js' },
        },
      });
      const chunk = (Array.isArray(out) ? out[0] : out).output.find((o) => o.type === 'chunk');
      return `export default ${JSON.stringify(chunk.code)};`;
    },
  };
}

// Built pages may make no request at all: scripts, styles and the worker are inline or from the
// page's own origin, the wasm is compiled from bytes in the page, and connect-src is 'none'.
// (The development server keeps index.html's looser policy for its reload socket.)
const BUILD_CSP = "default-src 'none'; script-src 'self' 'unsafe-inline' 'wasm-unsafe-eval'; style-src 'self' 'unsafe-inline'; " +
  "img-src 'self' data: blob:; worker-src blob:; connect-src 'none'; font-src 'none'; object-src 'none'; base-uri 'none'; form-action 'none'";

function strictCsp() {
  return {
    name: 'jointfit-strict-csp',
    apply: 'build',
    transformIndexHtml(html) {
      const out = html.replace(/(<meta http-equiv="Content-Security-Policy" content=")[^"]*(")/, `$1${BUILD_CSP}$2`);
      if (out === html) throw new Error('index.html has no Content-Security-Policy meta tag to tighten');
      return out.replace(/\s*<!-- The development server's policy;[^>]*-->/, '');
    },
  };
}

export default defineConfig(() => ({
  root: 'web',
  publicDir: false,
  base: './',
  build: {
    outDir: process.env.SINGLE ? '../dist/single' : '../dist/app',
    emptyOutDir: true,
    chunkSizeWarningLimit: 4000,
    target: 'es2022',
  },
  plugins: [coreWorkerSource(), strictCsp(), licencePanel(), ...(process.env.SINGLE ? [viteSingleFile()] : [])],
  server: { host: '127.0.0.1', port: 5173, strictPort: false },
  preview: { host: '127.0.0.1', port: 5173, strictPort: false },
}));
