// The built page carries the licences of what it inlines (scripts/licences.mjs puts an
// "About / licences" panel in its header). Checks the pages scripts/build-app.sh wrote (npm test
// builds them before Vitest; skipped when there is no build, like tests/e2e/app.test.js).
import { describe, it, expect } from 'vitest';
import { existsSync, readFileSync } from 'node:fs';
import { resolve } from 'node:path';

const copyrightLine = (licenceFile) => readFileSync(licenceFile, 'utf8').split('\n').find((l) => /^Copyright/.test(l)).trim();
const escapeHtml = (s) => s.replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;');

for (const [name, file] of [['dist/jointfit.html (single file)', 'dist/jointfit.html'], ['dist/app/index.html (served)', 'dist/app/index.html']]) {
  describe.skipIf(!existsSync(resolve(file)))(`${name} licences`, () => {
    const html = existsSync(resolve(file)) ? readFileSync(resolve(file), 'utf8') : '';
    const header = html.slice(html.indexOf('<header>'), html.indexOf('</header>'));

    it('has an About / licences panel in the header', () => {
      expect(header).toMatch(/<details id="about">\s*<summary>About \/ licences<\/summary>/);
    });

    it("carries three.js's and uPlot's copyright lines and jointfit's own", () => {
      const three = copyrightLine('node_modules/three/LICENSE');
      const uplot = copyrightLine('node_modules/uplot/LICENSE');
      expect(three).toMatch(/three\.js authors/);
      expect(uplot).toMatch(/Leon Sorokin/);
      expect(header).toContain(escapeHtml(three));
      expect(header).toContain(escapeHtml(uplot));
      expect(header).toContain('Copyright (c) 2026 the jointfit authors');
    });

    it("names Eigen's MPL-2.0 with its text and where its source is, and the toolchain's licences", () => {
      expect(header).toMatch(/Eigen [\d.]+ — MPL-2\.0/);
      expect(header).toContain('Mozilla Public License Version 2.0');
      expect(header).toContain('https://gitlab.com/libeigen/eigen');
      expect(header).toMatch(/Emscripten runtime — MIT/);
      expect(header).toMatch(/libc\+\+ and libc\+\+abi \(LLVM\) — Apache-2\.0 WITH LLVM-exception/);
      expect(header).toContain('LLVM Exceptions to the Apache 2.0 License');
      expect(header).toMatch(/musl libc — MIT/);
      expect(header).toContain('Rich Felker');
    });
  });
}
