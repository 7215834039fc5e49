import { defineConfig } from 'vitest/config';
import { fileURLToPath } from 'node:url';

export default defineConfig({
  resolve: {
    alias: { 'virtual:jointfit-core-worker': fileURLToPath(new URL('./tests/js/support/no-worker-source.js', import.meta.url)) },
  },
  test: {
    include: ['tests/js/**/*.test.js', 'tests/e2e/**/*.test.js'],
    testTimeout: 120000,
    hookTimeout: 120000,
    pool: 'forks',
  },
});
