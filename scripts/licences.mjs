// The "About / licences" panel of the built page (vite.config.js): jointfit's own licence and
// the third-party licences of everything the page inlines, generated at build time.
//  - npm packages bundled into the page (three.js, uPlot): their package.json and LICENSE from
//    node_modules.
//  - Compiled into the WebAssembly module: Eigen (MPL-2.0; the build defines EIGEN_MPL2_ONLY, so
//    only its MPL-2.0 parts), and Emscripten's runtime with the libc++/libc++abi and musl libc it
//    links. Their texts come from the system (Debian: /usr/share/common-licenses,
//    /usr/share/emscripten, /usr/include/eigen3) where available, else from the copies committed
//    in licences/.
// The panel is plain HTML (a <details> in the header): offline, no request.
import { existsSync, readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { join } from 'node:path';

const ROOT = fileURLToPath(new URL('..', import.meta.url));

function firstReadable(paths) {
  for (const p of paths) if (p && existsSync(p)) return { path: p, text: readFileSync(p, 'utf8') };
  throw new Error(`licences: none of ${paths.join(', ')} exists`);
}

function npmPackage(name) {
  const dir = join(ROOT, 'node_modules', name);
  const pkg = JSON.parse(readFileSync(join(dir, 'package.json'), 'utf8'));
  const lic = firstReadable(['LICENSE', 'LICENSE.md', 'LICENSE.txt', 'license'].map((f) => join(dir, f)));
  return { name: `${name} ${pkg.version}`, licence: pkg.license, where: 'JavaScript, bundled into the page', text: lic.text.trim() };
}

function eigenVersion() {
  for (const inc of ['/usr/include/eigen3', '/usr/local/include/eigen3']) {
    const p = join(inc, 'Eigen/src/Core/util/Macros.h');
    if (!existsSync(p)) continue;
    const s = readFileSync(p, 'utf8');
    const v = ['WORLD', 'MAJOR', 'MINOR'].map((k) => (new RegExp(`#define EIGEN_${k}_VERSION (\\d+)`).exec(s) || [])[1]);
    if (v.every(Boolean)) return v.join('.');
  }
  return '3';
}

export function licenceEntries() {
  const mpl = firstReadable(['/usr/share/common-licenses/MPL-2.0', join(ROOT, 'licences/MPL-2.0.txt')]);
  const musl = firstReadable(['/usr/share/emscripten/system/lib/libc/musl/COPYRIGHT', join(ROOT, 'licences/musl-COPYRIGHT.txt')]);
  const llvm = firstReadable([join(ROOT, 'licences/Apache-2.0-WITH-LLVM-exception.txt')]);
  const emscripten = firstReadable([join(ROOT, 'licences/emscripten-MIT.txt')]);
  const eigen = eigenVersion();
  return [
    npmPackage('three'),
    npmPackage('uplot'),
    {
      name: `Eigen ${eigen}`, licence: 'MPL-2.0', where: 'C++, compiled into the WebAssembly module (EIGEN_MPL2_ONLY)',
      note: `Copyright (C) 2006-2013 Benoit Jacob, Gael Guennebaud and the Eigen authors. ` +
        `Eigen's source code (Source Code Form under MPL-2.0) is available at https://gitlab.com/libeigen/eigen ` +
        `(release ${eigen}) and, as built here, in Debian's libeigen3-dev package; jointfit does not modify it.`,
      text: mpl.text.trim(),
    },
    {
      name: 'Emscripten runtime', licence: 'MIT', where: 'JavaScript glue and system libraries of the WebAssembly module',
      text: emscripten.text.trim(),
    },
    {
      name: 'libc++ and libc++abi (LLVM)', licence: 'Apache-2.0 WITH LLVM-exception', where: 'C++ standard library, compiled into the WebAssembly module',
      note: 'Copyright (c) the LLVM Project contributors (https://llvm.org, see CREDITS.TXT in libcxx and libcxxabi).',
      text: llvm.text.trim(),
    },
    { name: 'musl libc', licence: 'MIT', where: 'C library, compiled into the WebAssembly module', text: musl.text.trim() },
  ];
}

const esc = (s) => String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;');

export function licencePanelHtml() {
  const own = readFileSync(join(ROOT, 'LICENSE'), 'utf8').trim();
  const items = licenceEntries().map((e) => `
      <details class="licence"><summary>${esc(e.name)} — ${esc(e.licence)} <small>(${esc(e.where)})</small></summary>
        ${e.note ? `<p>${esc(e.note)}</p>` : ''}<pre>${esc(e.text)}</pre></details>`).join('');
  return `<style>#about{font-size:.85rem}#about .about-body{max-height:70vh;overflow:auto;padding:.5rem;background:#fff;color:#222}
    #about pre{white-space:pre-wrap;font-size:.75rem;max-height:20rem;overflow:auto}</style>
  <details id="about">
    <summary>About / licences</summary>
    <div class="about-body">
      <p>jointfit is open-source software under the MIT licence. This page contains third-party
        software, each under its own licence, listed below. Nothing here is fetched: the texts are
        part of the page.</p>
      <details class="licence"><summary>jointfit — MIT</summary><pre>${esc(own)}</pre></details>${items}
    </div>
  </details>`;
}

/** Vite plugin: puts the panel at the end of the page header. */
export function licencePanel() {
  return {
    name: 'jointfit-licence-panel',
    transformIndexHtml(html) {
      if (!html.includes('</header>')) throw new Error('index.html has no </header> for the licence panel');
      return html.replace('</header>', `  ${licencePanelHtml()}\n  </header>`);
    },
  };
}
