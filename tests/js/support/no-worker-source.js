// Stands in for virtual:jointfit-core-worker (the bundled worker source) under Vitest, where the
// worker runs as a Node worker thread instead (web/cli/node-worker.mjs).
export default '';
