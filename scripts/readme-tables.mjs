#!/usr/bin/env node
// Rewrites README.md's generated methods table from the core's method registry.
// The table goes between the <!-- methods:begin --> and <!-- methods:end --> markers. It is built
// from web/src/generated/methods.json, which native_registry_json writes from
// wasm/core/estimators/method_registry.cpp. Nothing else in the file changes.
//   node scripts/readme-tables.mjs [--check] [README.md]
// --check writes nothing. It exits 1 when the block differs from the registry.
import { readFileSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = join(dirname(fileURLToPath(import.meta.url)), '..');
const args = process.argv.slice(2);
const check = args.includes('--check');
const readme = args.find((a) => !a.startsWith('--')) ?? join(root, 'README.md');
const methods = JSON.parse(readFileSync(join(root, 'web/src/generated/methods.json'), 'utf8'));

// docs/methods.md's section for each family of the registry.
const FAMILY = {
  transformation: '[transformation, §2](docs/methods.md#2-transformation-techniques)',
  fit: '[fitting, §3](docs/methods.md#3-fitting-techniques)',
};

function methodsTable() {
  const rows = methods.map((m) => {
    const input = m.needsMarkers ? 'moving markers in the reference frame' : "both segments' poses";
    return `| \`${m.id}\` | ${m.name} | ${m.kind} | ${FAMILY[m.family] ?? m.family} | ${input} |`;
  });
  return ['| `--method` | name | finds | family | works on |', '|---|---|---|---|---|', ...rows].join('\n');
}

function replaceBlock(text, name, body) {
  const begin = `<!-- ${name}:begin -->`, end = `<!-- ${name}:end -->`;
  const i = text.indexOf(begin), j = text.indexOf(end);
  if (i < 0 || j < i) throw new Error(`${readme}: no ${begin} ... ${end} block`);
  return `${text.slice(0, i + begin.length)}\n${body}\n${text.slice(j)}`;
}

const before = readFileSync(readme, 'utf8');
const after = replaceBlock(before, 'methods', methodsTable());
if (check) {
  if (after !== before) {
    console.error(`${readme}: the methods table is not the registry's; run node scripts/readme-tables.mjs`);
    process.exit(1);
  }
} else if (after !== before) {
  writeFileSync(readme, after);
  console.log(`${readme}: methods table rewritten (${methods.length} methods)`);
}
