// The core's option contract for JavaScript: web/src/generated/schema.json, written by
// wasm/tools/native_registry_json.cpp from the core's structs (defaults) and limit constants
// (ranges). Every option of the bound calls (analyse and its estimate options, simulate, the
// grid's reproduce, scoreInDesign, the segment suggestion) with its type, default, range and unit,
// and every enum's values. The CLI's option table, the worker and teaching mode read options here
// and keep no value, default or range of their own; tests/js/schema.test.js holds the hand-written
// files under web/ to that.
import SCHEMA from '../generated/schema.json' with { type: 'json' };

export { SCHEMA };

/** Each enum's values in the core's order, its default (where it has one) first: VALUES.layout. */
export const VALUES = Object.freeze(Object.fromEntries(Object.entries(SCHEMA.enums).map(([k, e]) => [k, Object.freeze([...e.values])])));

/** Each enum's values by constant name: VALUE.layout.Angled is the core's name of Layout::Angled. */
export const VALUE = Object.freeze(Object.fromEntries(Object.entries(SCHEMA.enums).map(([k, e]) => [k, Object.freeze({ ...e.constants })])));

/** The schema's entry for option `key` of `call` ({ type, default, min, max, exclusiveMin, unit, enum }). */
export function optionSpec(call, key) {
  const spec = SCHEMA.calls[call]?.[key];
  if (!spec) throw new Error(`the core's schema has no option ${key} for ${call}`);
  return spec;
}

/** The core's default of option `key` of `call`. */
export const defaultOf = (call, key) => optionSpec(call, key).default;

/** [min, max] of a numeric option (±Infinity where the core sets no bound; exclusiveMin as min). */
export function rangeOf(call, key) {
  const s = optionSpec(call, key);
  return [s.min ?? s.exclusiveMin ?? -Infinity, s.max ?? Infinity];
}

/** The values an enum option takes. */
export const valuesOf = (call, key) => VALUES[optionSpec(call, key).enum];

const describe = (values) => (values.length === 2 ? values.join(' or ') : `${values.slice(0, -1).join(', ')} or ${values.at(-1)}`);

/**
 * Checks `value` for option `key` of `call` against the schema: null when it fits, else the
 * reason as one phrase ("frames must be a whole number from 4 to 1000000, got 2.5").
 */
export function checkOption(call, key, value) {
  const s = optionSpec(call, key);
  const got = typeof value === 'string' ? `"${value}"` : String(value);
  if (s.type === 'enum') {
    const values = VALUES[s.enum];
    return values.includes(value) ? null : `${key} must be ${describe(values)}, got ${got}`;
  }
  if (s.type === 'boolean') return typeof value === 'boolean' ? null : `${key} must be true or false, got ${got}`;
  if (s.type === 'integer' || s.type === 'number') {
    const whole = s.type === 'integer';
    const open = s.exclusiveMin != null, lo = s.min ?? s.exclusiveMin, hi = s.max;
    let range = '';
    if (lo != null && hi != null) range = whole && !open ? ` from ${lo} to ${hi}` : ` in ${open ? '(' : '['}${lo}, ${hi}]`;
    else if (lo != null) range = ` ${open ? '>' : '≥'} ${lo}`;
    else if (hi != null) range = ` ≤ ${hi}`;
    const what = `${key} must be ${whole ? 'a whole number' : 'a number'}${range}`;
    if (typeof value !== 'number' || !Number.isFinite(value) || (whole && !Number.isInteger(value))) return `${what}, got ${got}`;
    if ((s.min != null && value < s.min) || (s.exclusiveMin != null && value <= s.exclusiveMin) || (hi != null && value > hi)) return `${what}, got ${got}`;
    return null;
  }
  return null;
}
