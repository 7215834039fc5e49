// House rules of the source, checked with the other suites. Issue 35: no function of the C++
// core (wasm/core) is longer than 200 lines (scripts/function-lengths.py, a brace count).
import { describe, it, expect } from 'vitest';
import { spawnSync } from 'node:child_process';

describe('house rules', () => {
  it('no function in wasm/core is over 200 lines', () => {
    const r = spawnSync('python3', ['scripts/function-lengths.py', 'wasm/core', '--max', '200', '--json'], { encoding: 'utf8' });
    expect(r.error).toBeUndefined();
    const over = JSON.parse(r.stdout);
    expect(over.map((f) => `${f.file}:${f.line} ${f.head} (${f.lines} lines)`)).toEqual([]);
    expect(r.status, r.stderr).toBe(0);
  });
});
