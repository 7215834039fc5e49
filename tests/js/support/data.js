// Where the JavaScript tests find real files (the same rule as tests/native/test_data.h):
//  - the bundled corpus, tests/data/ (always there);
//  - the extended corpus, $JOINTFIT_DATA or else ../shared/data (optional).
// A test that needs a file in neither is skipped, visibly: use
//   itWithData('c3d/right_hip.c3d')('reads it', (path) => { ... })
// or dataFile(rel) (a path, or null) with it.skipIf. scripts/test.sh names the skipped tests.
import { existsSync, readdirSync, statSync } from 'node:fs';
import { resolve } from 'node:path';
import { it } from 'vitest';

export const BUNDLED_DIR = resolve('tests/data');
export const EXTENDED_DIR = (() => {
  const dir = resolve(process.env.JOINTFIT_DATA || '../shared/data');
  return existsSync(dir) && statSync(dir).isDirectory() ? dir : null;
})();

const isFile = (p) => existsSync(p) && statSync(p).isFile();

/** Absolute path of `rel` ("c3d/right_knee.c3d"): bundled copy first, then the extended corpus; null if neither. */
export function dataFile(rel) {
  const b = resolve(BUNDLED_DIR, rel);
  if (isFile(b)) return b;
  if (EXTENDED_DIR && isFile(resolve(EXTENDED_DIR, rel))) return resolve(EXTENDED_DIR, rel);
  return null;
}

/** Like dataFile, but throws: for files the bundled corpus must have. */
export function bundledFile(rel) {
  const b = resolve(BUNDLED_DIR, rel);
  if (!isFile(b)) throw new Error(`tests/data/${rel} is missing from the bundled corpus`);
  return b;
}

/** it(...) that runs with the files' paths as arguments, or is skipped (titled "… (needs the extended corpus: …)") when one is absent. */
export function itWithData(...rels) {
  const paths = rels.map(dataFile);
  const missing = rels.filter((_, i) => !paths[i]);
  return (name, fn, timeout) =>
    missing.length
      ? it.skip(`${name} (needs the extended corpus: ${missing.join(', ')})`, () => {})
      : it(name, () => fn(...paths), timeout);
}

/** Relative paths ("c3d/Eb015pi.c3d") of the files in `subdir` of the bundled corpus and, when present, the extended one (union, sorted). */
export function listData(subdir) {
  const names = new Set();
  for (const root of [BUNDLED_DIR, EXTENDED_DIR]) {
    if (!root || !existsSync(resolve(root, subdir))) continue;
    for (const n of readdirSync(resolve(root, subdir))) if (!n.startsWith('.') && isFile(resolve(root, subdir, n))) names.add(`${subdir}/${n}`);
  }
  return [...names].sort();
}
