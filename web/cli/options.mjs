// The command line's options: one table per command, and one strict parser for all of them.
//
// To add an option, add one line to its command's table:
//   { name: 'drop-non-rigid', kind: 'flag' }
//   { name: 'accuracy', kind: 'int', min: 1 }
//   { name: 'fit-start', kind: 'enum', values: ENUMS.fitStart }
//   { name: 'planes-mm', kind: 'number', ...range('reproduce', 'planeOffsetMm') }
// Kinds: flag (no value), int, number (finite decimal), string, enum (one of `values`). An int or a
// number may have min, max and exclusiveMin; range(call, key) takes them from the core's schema
// (web/src/generated/schema.json), so that the CLI refuses what the core would.
// `repeat: true`: the option may be given several times; its value is then an array.
// `--name value` and `--name=value` are both accepted. Anything the table does not list, a
// missing value, a malformed number or a value outside an enum is a UsageError: one line that
// names the option (with the nearest valid option for a misspelt name, else the command's
// options); the CLI exits 2.
import { ALL_METHODS } from '../src/lib/results.js';
// Every option value the core takes as a string, written by the core (scripts/build.sh runs
// jointfit_native_registry_json enums): no list of them is kept here.
import ENUMS from '../src/generated/enums.json' with { type: 'json' };
import { optionSpec } from '../src/lib/schema.js';

/** The core's bounds of option `key` of `call` (schema.json) as an option's min, max, exclusiveMin. */
function range(call, key) {
  const { min, max, exclusiveMin } = optionSpec(call, key);
  return Object.fromEntries(Object.entries({ min, max, exclusiveMin }).filter(([, v]) => v != null));
}

const COMMON = [{ name: 'help', kind: 'flag' }];
/** The joints the core names (analysis/anatomy.h jointName). */
export const JOINTS = ENUMS.joint;

export const OPTIONS = {
  info: [
    { name: 'json', kind: 'flag' },
  ],
  estimate: [
    { name: 'reference', kind: 'string' },
    { name: 'moving', kind: 'string' },
    { name: 'method', kind: 'enum', values: [...ALL_METHODS, 'all', 'axes', 'centres'] },
    { name: 'frames', kind: 'string' },
    { name: 'at-frame', kind: 'int' },
    { name: 'bootstrap', kind: 'int', min: 0 },
    { name: 'bootstrap-mode', kind: 'enum', values: ENUMS.bootstrapMode },
    { name: 'accuracy', kind: 'int', min: 0 },
    { name: 'artefact-prior', kind: 'enum', values: ENUMS.artefactPrior },
    { name: 'drop-non-rigid', kind: 'flag' },
    { name: 'fit-start', kind: 'enum', values: ENUMS.fitStart },
    { name: 'schwartz-origin', kind: 'enum', values: ENUMS.schwartzOrigin },
    { name: 'json', kind: 'flag' },
    { name: 'csv', kind: 'flag' },
    { name: 'side', kind: 'enum', values: ENUMS.side },
    { name: 'joint', kind: 'enum', values: JOINTS },
    { name: 'landmarks', kind: 'string' },
    { name: 'prior', kind: 'enum', values: ENUMS.prior },
  ],
  segments: [
    { name: 'json', kind: 'flag' },
    { name: 'side', kind: 'enum', values: ENUMS.side },
    { name: 'joint', kind: 'enum', values: JOINTS },
  ],
  convert: [
    { name: 'to', kind: 'enum', values: ['csv', 'trc'] },
    { name: 'out', kind: 'string' },
  ],
  export: [
    { name: 'reference', kind: 'string' },
    { name: 'moving', kind: 'string' },
    { name: 'method', kind: 'enum', values: ALL_METHODS },
    { name: 'frames', kind: 'string' },
    { name: 'out', kind: 'string' },
    { name: 'to', kind: 'enum', values: ['c3d', 'trc'] },
    { name: 'onto', kind: 'string' },
    { name: 'labels', kind: 'string' },
    { name: 'side', kind: 'enum', values: ENUMS.side },
    { name: 'joint', kind: 'enum', values: JOINTS },
    { name: 'landmarks', kind: 'string' },
    { name: 'prior', kind: 'enum', values: ENUMS.prior },
    { name: 'moving-copy', kind: 'flag' },
    { name: 'drop-non-rigid', kind: 'flag' },
  ],
  session: [
    { name: 'static', kind: 'string' },
    { name: 'out', kind: 'string' },
    { name: 'method', kind: 'enum', values: ALL_METHODS },
    { name: 'accuracy', kind: 'int', min: 0 },
    { name: 'artefact-prior', kind: 'enum', values: ENUMS.artefactPrior },
    { name: 'moving-copy', kind: 'flag' },
    { name: 'json', kind: 'flag' },
    { name: 'prior', kind: 'enum', values: ENUMS.prior },
    // Per-trial corrections, each repeatable: FILE:REF=A,B,C:MOV=D,E,F and FILE:A,B.
    { name: 'segments', kind: 'string', repeat: true },
    { name: 'landmarks', kind: 'string', repeat: true },
  ],
  reproduce: [
    { name: 'trials', kind: 'int', ...range('reproduce', 'trials') },
    { name: 'seed', kind: 'int', ...range('reproduce', 'seed') },
    { name: 'out', kind: 'string' },
    { name: 'fit-start', kind: 'enum', values: ENUMS.fitStart },
    { name: 'schwartz-origin', kind: 'enum', values: ENUMS.schwartzOrigin },
    { name: 'layout', kind: 'enum', values: ENUMS.layout },
    { name: 'angle-law', kind: 'enum', values: ENUMS.angleLaw },
    { name: 'planes-mm', kind: 'number', ...range('reproduce', 'planeOffsetMm') },
    { name: 'global-rotation', kind: 'number', ...range('reproduce', 'globalRotationDeg') },
    { name: 'global-translation', kind: 'number', ...range('reproduce', 'globalTranslationMm') },
    { name: 'sensitivity', kind: 'flag' },
  ],
};

/** Positional arguments (FILEs) each command takes: [min, max]. */
export const POSITIONAL = { info: [1, Infinity], estimate: [1, Infinity], segments: [1, 1], convert: [1, 1], export: [1, 1], session: [1, Infinity], reproduce: [0, 0] };

export class UsageError extends Error {}

const KIND_TEXT = { int: 'an integer', number: 'a number', string: 'a value', enum: 'a value' };

/** Levenshtein distance, for "did you mean". */
function distance(a, b) {
  let prev = Array.from({ length: b.length + 1 }, (_, j) => j);
  for (let i = 1; i <= a.length; i++) {
    const cur = [i];
    for (let j = 1; j <= b.length; j++)
      cur[j] = Math.min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] === b[j - 1] ? 0 : 1));
    prev = cur;
  }
  return prev[b.length];
}

/** The command's option nearest to `name` ("--bootstrap" for "bootstrp"). */
export function nearestOption(command, name) {
  let best = null, bestD = Infinity;
  for (const o of [...OPTIONS[command], ...COMMON]) {
    const d = distance(name, o.name);
    if (d < bestD) { best = o.name; bestD = d; }
  }
  return { option: `--${best}`, distance: bestD };
}

/** "did you mean --X?" for a near miss (a typo: at most a third of the letters wrong, or 2),
 *  else the command's options. */
function suggestion(command, name) {
  const { option, distance: d } = nearestOption(command, name);
  if (d <= Math.max(2, Math.floor(name.length / 3))) return `did you mean ${option}?`;
  return `options of ${command}: ${[...OPTIONS[command], ...COMMON].map((o) => `--${o.name}`).join(' ')}`;
}

function checkRange(where, spec, n, value) {
  if (spec.min != null && n < spec.min) throw new UsageError(`${where} must be at least ${spec.min}, got ${value}`);
  if (spec.exclusiveMin != null && n <= spec.exclusiveMin) throw new UsageError(`${where} must be more than ${spec.exclusiveMin}, got ${value}`);
  if (spec.max != null && n > spec.max) throw new UsageError(`${where} must be at most ${spec.max}, got ${value}`);
  return n;
}

function checkValue(command, spec, value) {
  const where = `${command} --${spec.name}`;
  if (spec.kind === 'int') {
    if (!/^[+-]?\d+$/.test(value)) throw new UsageError(`${where} needs an integer, got "${value}"`);
    return checkRange(where, spec, Number(value), value);
  }
  if (spec.kind === 'number') {
    if (!/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(value) || !Number.isFinite(Number(value)))
      throw new UsageError(`${where} needs a number, got "${value}"`);
    return checkRange(where, spec, Number(value), value);
  }
  if (spec.kind === 'enum') {
    if (!spec.values.includes(value)) throw new UsageError(`${where} must be one of ${spec.values.join('|')}, got "${value}"`);
    return value;
  }
  if (value === '') throw new UsageError(`${where} needs a value, got ""`);
  return value;
}

const looksLikeOption = (a) => /^--?[A-Za-z]/.test(a);

/**
 * Parses `argv` (the arguments after the command) against the command's table.
 * Returns { files, opts } with opts keyed by option name (flags true, ints and numbers as
 * Numbers, the rest as strings). Throws UsageError.
 */
export function parseOptions(command, argv) {
  const table = OPTIONS[command];
  if (!table) throw new UsageError(`unknown command "${command}" (one of ${Object.keys(OPTIONS).join(', ')})`);
  const specs = new Map([...table, ...COMMON].map((o) => [o.name, o]));
  const files = [], opts = {};
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '-h') { opts.help = true; continue; }
    if (!looksLikeOption(a)) { files.push(a); continue; }
    if (!a.startsWith('--')) throw new UsageError(`unknown option ${a} for ${command}; ${suggestion(command, a.slice(1))}`);
    const eq = a.indexOf('=');
    const name = eq > 0 ? a.slice(2, eq) : a.slice(2);
    const spec = specs.get(name);
    if (!spec) throw new UsageError(`unknown option --${name} for ${command}; ${suggestion(command, name)}`);
    if (spec.kind === 'flag') {
      if (eq > 0) throw new UsageError(`${command} --${name} takes no value, got "${a.slice(eq + 1)}"`);
      opts[name] = true;
      continue;
    }
    let value;
    if (eq > 0) value = a.slice(eq + 1);
    else if (i + 1 < argv.length && !looksLikeOption(argv[i + 1])) value = argv[++i];
    else throw new UsageError(`${command} --${name} needs ${KIND_TEXT[spec.kind]}${spec.kind === 'enum' ? ` (${spec.values.join('|')})` : ''}`);
    const v = checkValue(command, spec, value);
    if (spec.repeat) (opts[name] ??= []).push(v);
    else opts[name] = v;
  }
  const [lo, hi] = POSITIONAL[command];
  if (!opts.help) {
    if (files.length > hi)
      throw new UsageError(hi === 0 ? `${command} takes no FILE, got "${files[0]}"` : `${command} takes ${hi} FILE, got ${files.length}: ${files.join(' ')}`);
    if (files.length < lo) throw new UsageError(`${command} needs ${lo === 1 && hi === 1 ? 'one FILE' : 'at least one FILE'}`);
  }
  return { files, opts };
}

/**
 * session's per-trial corrections: --segments FILE:REF=A,B,C:MOV=D,E,F and --landmarks FILE:A,B
 * (each repeatable) as { [file name]: { reference, moving, landmarks } }. FILE is matched by its
 * base name. Throws UsageError on a malformed value.
 */
export function parseTrialOverrides(segments = [], landmarks = []) {
  const out = {};
  const list = (x) => x.split(',').map((v) => v.trim()).filter(Boolean);
  const base = (f) => f.replace(/^.*[\\/]/, '');
  for (const s of segments) {
    const m = /^(.+?):REF=([^:]+):MOV=([^:]+)$/i.exec(s);
    if (!m || list(m[2]).length < 3 || list(m[3]).length < 3)
      throw new UsageError(`session --segments needs FILE:REF=A,B,C:MOV=D,E,F (>= 3 markers each), got "${s}"`);
    Object.assign((out[base(m[1])] ??= {}), { reference: list(m[2]), moving: list(m[3]) });
  }
  for (const s of landmarks) {
    const m = /^(.+):([^:]+)$/.exec(s);
    if (!m || list(m[2]).length < 1 || list(m[2]).length > 2) throw new UsageError(`session --landmarks needs FILE:A[,B], got "${s}"`);
    (out[base(m[1])] ??= {}).landmarks = list(m[2]);
  }
  return out;
}
