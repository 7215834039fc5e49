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

const WORKER_ENTRY = fileURLToPath(new URL('./web/src/worker/worker.js', import.meta.url));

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
  plugins: [coreWorkerSource(), ...(process.env.SINGLE ? [viteSingleFile()] : [])],
  server: { host: '127.0.0.1', port: 5173, strictPort: false },
  preview: { host: '127.0.0.1', port: 5173, strictPort: false },
}));
