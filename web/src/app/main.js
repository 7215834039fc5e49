// The page: load a trial, choose the two segments, estimate, see and export the result; or a
// session of several trials at once. Every computation runs in the core worker (web/src/worker);
// each panel (./panels) is mounted on the store and the core client and redraws on the store's
// events. This file only wires them together. Errors go to the status line and never replace
// what is already loaded.
import { Store } from './store.js';
import { $ } from './dom.js';
import { status } from './status.js';
import { CoreWorker } from '../worker/client.js';
import { mountLoad } from './panels/load.js';
import { mountSegments } from './panels/segments.js';
import { mountEstimate } from './panels/estimate.js';
import { mountResults } from './panels/results.js';
import { mountExport } from './panels/export.js';
import { mountView } from './panels/view.js';
import { mountSession } from './panels/session.js';

const store = new Store();
const core = new CoreWorker();
// What panels ask of each other; filled in as they mount.
const app = { store, core };

const view = mountView(app);
app.viewer = view.viewer;
const segments = mountSegments(app);
app.toggleMarker = segments.toggleMarker;
app.assignRole = segments.assignRole;
app.estimate = mountEstimate(app).estimate;
mountLoad(app);
mountResults(app);
mountExport(app);
app.openSession = mountSession(app).openSession;

core.call('ping').then((r) => {
  if (r.ok) status('Ready. Drop a trial on the page (or several for a session), choose files, or try the example.');
  else status(`The WebAssembly core failed to load: ${r.error.message} [${r.error.code}]`, 'error');
  // While the user picks a file, the worker warms the core's hot code (web/src/worker/handlers.js).
  if (r.ok) app.warm = core.call('warmUp').then(() => performance.now());
});

// Modes: the teaching mode is built the first time it is opened.
let teaching = null;
document.querySelectorAll('#modes [data-mode]').forEach((b) => b.addEventListener('click', async () => {
  const teach = b.dataset.mode === 'teach';
  document.querySelectorAll('#modes [data-mode]').forEach((x) => x.setAttribute('aria-selected', String(x === b)));
  $('analyse').hidden = teach;
  $('teach').hidden = !teach;
  view.togglePlay(false);
  if (teach && !teaching) {
    teaching = import('../teach/teach.js').then((m) => m.mountTeaching($('teach'), { core }))
      .catch((err) => { teaching = null; status(`Teaching mode failed to start: ${err.message}`, 'error'); });
  }
  if (!teach) view.existing?.resize();
}));

// The end-to-end tests read the store, the viewer and the plots; only when the page is opened with ?test.
if (new URLSearchParams(location.search).has('test')) window.jointfit = { store, get viewer() { return view.viewer(); }, get plots() { return view.plots; }, core, get warm() { return app.warm; } };
