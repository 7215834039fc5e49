// Teaching mode: jointfit becomes the paper's virtual hinge joint (Ehrig et al. 2007, §2.1–§3).
//   1. One trial, live — controls for the simulation, every axis method's estimate drawn against
//      the true axis in a 3D view with its Eq. 3 error (the page's core worker, request liveTrial).
//   2. The experiment — the paper's grid on a pool of workers, Figs. 3 and 4 filling in as cells
//      finish, the paper's §3 statements beside the curves, and the CSV of `jointfit reproduce`.
//   3. Small motion needs the anatomy — functional, anatomical and fused error against RoM on the
//      virtual hinge and a virtual hip (fusion-study.js, the core's analysis/fusion_study.h).
//
// For tests and scripts the DOM carries the state: #teach-live[data-state] ('computing' | 'ready'
// | 'error') with data-seq (answers drawn so far); #teach-grid[data-state] ('idle' | 'running' |
// 'done' | 'cancelled' | 'error') with data-elapsed-ms and data-trials/data-seed of the finished
// run; the CSV text is the value of <textarea id="teach-csv">.
//
// No WebAssembly on this side (the page bundle stays small): the workers hold the module.
import { CoreWorker, spawnCoreWorker } from '../worker/client.js';
import { METHODS } from './methods.js';
import { GridRunner } from '../worker/grid-runner.js';
import { GridPlots } from './plots.js';
import { LiveView } from './live-view.js';
import { FusionStudy } from './fusion-study.js';
import { indexRows, HEADLINE, STATE_WORDS } from './annotations.js';
import { el, download } from '../app/dom.js';
import { VALUE, VALUES, defaultOf } from '../lib/schema.js';
import { LIVE_LIMITS, PLANES_LIMITS_MM } from '../worker/live-trial.js';
import './teach.css';

const DEBOUNCE_MS = 150;
const PROGRESS_MS = 250;  // the experiment's progress line, at most this often
const BIAS_TRIALS = 16;  // further trials for the live view's mean SARA axis
const PAPER = 'Ehrig et al. 2007, J Biomech 40:2150–2157';
const FRAMES = LIVE_LIMITS.frames;  // the live trial's frames: from the core's least to its long trial

/** mm → the friendliest unit, 3 significant digits. */
export function formatMm(mm) {
  if (!Number.isFinite(mm)) return '–';
  const a = Math.abs(mm);
  if (a < 10) return `${mm.toPrecision(3)} mm`;
  if (a < 1000) return `${(mm / 10).toPrecision(3)} cm`;
  if (a < 1e5) return `${(mm / 1000).toPrecision(3)} m`;
  return `${(mm / 1000).toExponential(1).replace('e+', 'e')} m`;
}
const formatS = (s) => (s < 60 ? `${s.toFixed(1)} s` : `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`);

/** The open choices at `jointfit reproduce`'s defaults (README §"The paper's experiment"). */
export const DEFAULT_CHOICES = Object.fromEntries(['layout', 'angleLaw', 'planeOffsetMm', 'fitStart'].map((k) => [k, defaultOf('reproduce', k)]));
// The words for each of the core's values (schema.json's enums, keyed by their constant names).
const { layout: LAYOUT, angleLaw: LAW, fitStart: START, noise: NOISE } = VALUE;
const CHOICE_WORDS = {
  layout: { [LAYOUT.Opposite]: 'clusters on opposite sides', [LAYOUT.Angled]: 'clusters at 90°' },
  angleLaw: { [LAW.Symmetric]: 'angles in ±RoM', [LAW.OneSided]: 'angles in [0, RoM]' },
  fitStart: { [START.Best]: 'fits from two starts', [START.Algebraic]: 'fits from the algebraic start', [START.Sara]: 'fits from the SARA start' },
};
/** The controls' option texts; a value without one is shown as the core spells it. */
const CHOICE_LABELS = {
  layout: { [LAYOUT.Opposite]: 'opposite sides (knee)', [LAYOUT.Angled]: 'at 90°' },
  angleLaw: { [LAW.Symmetric]: '±RoM', [LAW.OneSided]: '0 to RoM' },
  fitStart: { [START.Best]: 'best of two', [START.Sara]: 'SARA' },
  noise: { [NOISE.Independent]: 'independent (each marker)', [NOISE.Collective]: 'collective (whole cluster)', [NOISE.Combined]: 'combined (both)' },
};
/** A select of the enum's values in the core's order, `value` selected. */
const enumSelect = (id, name, value) => el('select', { id }, ...VALUES[name].map((v) => el('option', { value: v, text: CHOICE_LABELS[name][v] ?? v, selected: v === value })));
/** "clusters at 90°, angles in [0, RoM], Eq. 3 planes ±80 mm, fits from two starts" */
export function describeChoices(c) {
  return `${CHOICE_WORDS.layout[c.layout]}, ${CHOICE_WORDS.angleLaw[c.angleLaw]}, Eq. 3 planes ±${c.planeOffsetMm} mm, ${CHOICE_WORDS.fitStart[c.fitStart]}`;
}

const PRESETS = [
  { label: 'Skin artefact, small RoM', hint: 'A, collective noise, 5°', set: { scenario: 'A', noise: NOISE.Collective, romDeg: 5, noiseSdMm: 1 },
    notice: 'SARA, ATT and the mean helical axis stay within about 2 mm of the true axis; the cylinder and algebraic fits miss it by centimetres or more.' },
  { label: 'Marker noise, small RoM', hint: 'A, independent noise, 5°', set: { scenario: 'A', noise: NOISE.Independent, romDeg: 5, noiseSdMm: 1 },
    notice: 'Every method now errs by centimetres: 5° of arc with 1 mm of noise on each marker pins the axis down poorly. The geometric fit does best here (paper: “maximum RMS error of 1.16 cm”).' },
  { label: 'Both segments moving', hint: 'B, combined noise, 10°', set: { scenario: 'B', noise: NOISE.Combined, romDeg: 10, noiseSdMm: 1 },
    notice: 'With noise on both segments the fits break down (errors of metres), SARA and ATT stay within a centimetre or so: they use both segments’ poses at once.' },
  { label: 'Large RoM', hint: 'A, independent noise, 90°', set: { scenario: 'A', noise: NOISE.Independent, romDeg: 90, noiseSdMm: 1 },
    notice: 'With 90° of motion nearly every method lands within 1 mm of the true axis (paper: “within an RMS error of 0.1 cm”).' },
  { label: 'Where the clusters sit (B)', hint: 'B, independent noise, 5°, clusters at 90°', set: { scenario: 'B', noise: NOISE.Independent, romDeg: 5, noiseSdMm: 1, layout: LAYOUT.Angled },
    notice: 'The black arrow is the bias: the mean SARA axis over further trials is pulled toward each noisy cluster (errors in variables). In scenario A only the shank is noisy and the axis shifts toward it. In B the thigh’s noise pulls it toward the thigh too. With the clusters on opposite sides (the default, like a knee) the two pulls point opposite ways and partly cancel, so B looks easier than A; with the clusters at 90° they do not cancel and B is as hard as A. Switch the layout and scenario and watch the arrow.' },
  { label: 'Where the Eq. 3 planes are', hint: 'A, independent noise, 45°, planes ±80 mm', set: { scenario: 'A', noise: NOISE.Independent, romDeg: 45, noiseSdMm: 1, planeOffsetMm: 80 },
    notice: 'Eq. 3 measures the axis where it pierces two planes; the further apart they are, the more a tilted axis counts. The cylinder fit’s axis is placed well but tilted more than the geometric fit’s. With the paper’s planes ±1 cm from the joint the two fits score alike from 30° up; with planes ±8 cm away (what the paper’s remark “6 cm ≈ 37°” implies) the cylinder fit scores several times worse — so the paper’s verdict “far less accurate throughout” depends on where the planes are.' },
];
for (const p of PRESETS) p.set = { ...DEFAULT_CHOICES, ...p.set };

/** What the student should look for with these settings (the trial is random: "typically"). */
export function noticeFor(o) {
  const preset = PRESETS.find((p) => Object.entries(p.set).every(([k, v]) => o[k] === v));
  if (preset) return preset.notice;
  if (o.noiseSdMm === 0) return 'Without noise every method finds the true axis exactly (errors of round-off size): the methods differ only in how they cope with noise.';
  if (o.romDeg >= 45) return `With ±${o.romDeg}° of motion the arcs are long, and nearly every method lands within a millimetre or two of the true axis.`;
  if (o.romDeg >= 20) return 'Between 20° and 45° most methods are within a few millimetres. Lower the RoM and watch the fitting methods fall behind first.';
  if (o.noise === NOISE.Collective) return `Collective (skin) noise at ±${o.romDeg}°: SARA, ATT and the mean helical axis typically stay within a few millimetres; the fitting methods, the cylinder and algebraic fits above all, are centimetres or more off.`;
  if (o.scenario === 'B') return 'Both segments noisy at a small RoM: the fitting methods typically break down (errors of many centimetres or metres); SARA and ATT, which use both segments’ poses, hold up best.';
  return 'Marker noise at a small RoM: every method errs by millimetres to centimetres; a new draw shows how much one trial varies. The geometric fit is typically the best here.';
}

/** The open choices as form controls, ids prefix-layout, prefix-angle-law, prefix-planes, prefix-fit-start. */
function buildChoices(prefix, help) {
  return el('fieldset', { class: 'teach-choices' }, el('legend', { text: 'Choices the paper leaves open' }),
    el('label', {}, 'clusters ', enumSelect(`${prefix}-layout`, 'layout', DEFAULT_CHOICES.layout)),
    el('label', {}, 'angles ', enumSelect(`${prefix}-angle-law`, 'angleLaw', DEFAULT_CHOICES.angleLaw)),
    el('label', {}, 'Eq. 3 planes ±', el('input', { id: `${prefix}-planes`, type: 'number', min: String(PLANES_LIMITS_MM[0]), max: String(PLANES_LIMITS_MM[1]), step: '1', value: String(DEFAULT_CHOICES.planeOffsetMm) }), ' mm'),
    el('label', {}, 'fit start ', enumSelect(`${prefix}-fit-start`, 'fitStart', DEFAULT_CHOICES.fitStart)),
    help);
}

/** Reads the choices built by buildChoices(prefix): { choices } or { error }. */
function readChoices(root, prefix) {
  const $ = (id) => root.querySelector(`#${prefix}-${id}`);
  const planes = Number($('planes').value);
  if (!Number.isFinite(planes) || planes < PLANES_LIMITS_MM[0] || planes > PLANES_LIMITS_MM[1]) return { error: `the Eq. 3 planes must be ${PLANES_LIMITS_MM[0]} to ${PLANES_LIMITS_MM[1]} mm from the joint` };
  return { choices: { layout: $('layout').value, angleLaw: $('angle-law').value, planeOffsetMm: planes, fitStart: $('fit-start').value } };
}

function buildLive(root) {
  const num = (id, attrs) => el('input', { id, type: 'number', ...attrs });
  const help = (text) => el('p', { class: 'teach-help', text });
  const controls = el('form', { id: 'teach-controls', class: 'teach-controls', autocomplete: 'off' },
    el('fieldset', {}, el('legend', { text: 'Scenario' }),
      el('label', { class: 'teach-radio' }, el('input', { type: 'radio', name: 'teach-scenario', value: 'A', id: 'teach-scenario-A', checked: true }), ' A — one segment still'),
      el('label', { class: 'teach-radio' }, el('input', { type: 'radio', name: 'teach-scenario', value: 'B', id: 'teach-scenario-B' }), ' B — both moving'),
      help('A: the thigh stands still and only the shank’s markers are noisy. B: both marker sets are noisy and the whole joint jumps up to ±100 mm in space every frame (drawn here in the thigh’s frame, which removes that jump).')),
    el('fieldset', {}, el('legend', { text: 'Noise' }),
      el('label', {}, 'type ', enumSelect('teach-noise', 'noise', NOISE.Collective)),
      el('label', {}, 'size ', el('input', { id: 'teach-sd', type: 'range', min: '0', max: '5', step: '0.1', value: '1' }), ' ', el('output', { id: 'teach-sd-out', text: '1.0 mm' })),
      help('Independent: every marker wobbles on its own (tracking error). Collective: all four markers of a segment shift together, as skin sliding over the bone does. The size is the SD per coordinate; the paper uses 1 mm.')),
    el('fieldset', {}, el('legend', { text: 'Motion' }),
      el('label', {}, 'RoM ', el('input', { id: 'teach-rom', type: 'range', min: '1', max: '120', step: '1', value: '5', list: 'teach-rom-ticks' }), ' ', el('output', { id: 'teach-rom-out', text: '±5°' })),
      el('datalist', { id: 'teach-rom-ticks' }, ...[5, 10, 20, 30, 45, 90].map((v) => el('option', { value: String(v) }))),
      el('label', {}, 'frames ', num('teach-frames', { min: String(FRAMES[0]), max: String(FRAMES[1]), step: '1', value: String(defaultOf('simulate', 'frames')) })),
      help('Each frame the shank is turned to an angle drawn at random in ±RoM about the true axis. The paper’s grid uses 5, 10, 20, 30, 45 and 90°, 200 frames per trial.')),
    el('fieldset', {}, el('legend', { text: 'Random draw' }),
      el('label', {}, 'seed ', num('teach-seed', { min: '0', step: '1', value: '1' })), ' ',
      el('button', { type: 'button', id: 'teach-reseed', title: 'a new random trial with the same settings', text: 'new draw' }),
      help('The same seed gives the same trial on every computer. A new draw shows how much one trial varies; the experiment below averages 1000 of them.')),
    buildChoices('teach', help('Clusters: where the shank’s markers sit relative to the thigh’s (150 mm and 100 mm from the axis). Angles: drawn in ±RoM or in [0, RoM] — the second spans half the arc. Planes: where Eq. 3 measures the axis. Fit start: where the geometric and cylinder fits begin.')),
    el('fieldset', {}, el('legend', { text: 'Bias' }),
      el('label', {}, el('input', { type: 'checkbox', id: 'teach-bias', checked: true }), ' draw the mean SARA axis of ', el('output', { text: String(BIAS_TRIALS) }), ' more trials'),
      help('One trial scatters; the mean over many shows the systematic shift of the axis toward the noisy cluster(s) — the black arrow at the joint.')),
  );
  const view = el('div', { class: 'teach-view-col' },
    el('div', { class: 'teach-view-tools' },
      el('label', {}, el('input', { type: 'checkbox', id: 'teach-animate', checked: true }), ' sweep through the frames'),
      el('label', {}, 'axis offsets drawn ', el('select', { id: 'teach-exaggerate' },
        el('option', { value: '1', text: 'true size', selected: true }), el('option', { value: '10', text: '10× larger' }), el('option', { value: '100', text: '100× larger' }))),
      el('button', { type: 'button', id: 'teach-reset-view', text: 'reset view' })),
    el('div', { id: 'teach-view', class: 'teach-view' }),
    el('div', { class: 'teach-view-key' },
      el('span', { class: 'k-true', text: '━ true axis' }), el('span', { class: 'k-ref', text: '● thigh markers' }),
      el('span', { class: 'k-mov', text: '● shank markers' }), el('span', { text: 'faint dots: the markers in every frame; coloured rods: the estimated axes; drag to turn, wheel to zoom' })));
  const table = el('table', { id: 'teach-errors', class: 'teach-errors' },
    el('thead', {}, el('tr', {}, el('th', { text: 'method' }), el('th', { text: 'Eq. 3 error' }), el('th', { text: 'tilt' }), el('th', { class: 'bar', title: 'log scale: 0.01 mm to 10 m, a tick every factor of ten', text: 'log bar 0.01 mm–10 m' }))),
    el('tbody'));
  const side = el('div', { class: 'teach-side' }, table,
    el('p', { class: 'teach-help', text: 'Eq. 3 error: where each estimated axis pierces the two planes either side of the joint centre (1 cm in the paper; see the choices), the RMS distance from the true axis there (paper Fig. 2). Tilt: its angle to the true axis. Untick a method to hide it.' }),
    el('p', { id: 'teach-live-status', class: 'teach-status', role: 'status', text: 'Simulating…' }),
    el('p', { id: 'teach-bias-status', class: 'teach-help' }));
  const presets = el('div', { class: 'teach-presets' }, el('strong', { text: 'Try: ' }),
    ...PRESETS.map((p, i) => el('button', { type: 'button', 'data-preset': String(i), title: p.hint, text: p.label })));
  const notice = el('div', { class: 'teach-notice' },
    el('h3', { text: 'What to notice' }),
    el('p', { id: 'teach-notice-text', text: PRESETS[0].notice }),
    el('p', { class: 'teach-why', text: 'Why: the fitting methods (geometric, cylinder, algebraic fit) fit a circle to each marker’s path separately, and a short arc whose markers all drift together says little about where its centre is. The transformation methods (SARA, ATT, mean helical axis, Schwartz) first find each segment’s pose from all four markers at once; a shift shared by the whole cluster leaves the pose’s rotation exact, so the axis survives the skin artefact.' }),
    presets);
  const section = el('section', { id: 'teach-live', class: 'teach-card', 'data-state': 'computing', 'data-seq': '0' },
    el('h2', { text: '1. One trial, live: the virtual hinge joint' }),
    el('p', { class: 'teach-lead', text: `Two segments with four markers each turn about a known axis (${PAPER}, §2.1). Noise stands in for marker error and skin artefact. Every method estimates the axis from the noisy markers; the view shows how far each lands from the true one.` }),
    el('div', { class: 'teach-live-grid' }, controls, view, side),
    notice);
  root.append(section);
  return section;
}

function buildGrid(root) {
  const section = el('section', { id: 'teach-grid', class: 'teach-card', 'data-state': 'idle' },
    el('h2', { text: '2. The experiment: the paper’s Figs. 3 and 4' }),
    el('p', { class: 'teach-lead', text: 'The paper repeats the trial 1000 times for every combination of scenario (A, B), noise type and RoM (5–90°), 200 frames, 1 mm noise, and reports each method’s RMS error over the trials (Eq. 4). Run it here on all processor cores; each curve is one method, and each point appears as its cell finishes. The same seed and trial count give exactly the numbers of `npm run reproduce`.' }),
    el('div', { class: 'teach-run' },
      el('label', {}, 'trials per cell ', el('input', { id: 'teach-trials', type: 'number', min: '1', max: '5000', step: '1', value: '100', list: 'teach-trial-choices' })),
      el('datalist', { id: 'teach-trial-choices' }, ...[10, 100, 1000].map((v) => el('option', { value: String(v) }))),
      el('label', {}, 'seed ', el('input', { id: 'teach-grid-seed', type: 'number', min: '0', step: '1', value: '1' })),
      buildChoices('teach-grid', null),
      el('button', { type: 'button', id: 'teach-run', class: 'primary', text: 'Run the experiment' }),
      el('button', { type: 'button', id: 'teach-cancel', disabled: true, text: 'Cancel' }),
      el('button', { type: 'button', id: 'teach-export', disabled: true, text: 'Export CSV' }),
      el('progress', { id: 'teach-progress', max: '1', value: '0' }),
      el('span', { id: 'teach-grid-status', class: 'teach-status', role: 'status', text: '100 trials take a few seconds per cell on two cores; the paper used 1000.' })),
    el('div', { id: 'teach-legend', class: 'teach-legend' }),
    el('p', { class: 'teach-help', html: 'Solid lines: transformation methods; dashed: fitting methods (SARA wide, ATT short-dashed on top of it). <b>◇</b> and <b>black dashed bars</b>: numbers the paper states in §3, quoted under each plot with a check of this run against them. Both axes are logarithmic.' }),
    el('blockquote', { id: 'teach-headline', class: 'teach-headline' },
      el('q', { text: HEADLINE.quote }), ' ', el('span', { class: 'teach-cite', text: `(${HEADLINE.where})` }), ' ',
      el('span', { class: 'teach-verdict waiting', text: STATE_WORDS.waiting }), ' ', el('span', { class: 'teach-measured' })),
    el('div', { id: 'teach-figs', class: 'teach-figs' }),
    el('details', { class: 'teach-table' }, el('summary', { text: 'The table (CSV: scenario, noise, rom_deg, method, rms_cm, n_trials, failures, rms_all_cm, median_cm)' }),
      el('textarea', { id: 'teach-csv', readonly: true, rows: '12', spellcheck: 'false', placeholder: 'Run the experiment to fill the table.' })));
  root.append(section);
  return section;
}

/** Legend rows shared by the error table and the plot legend. */
function swatch(m) {
  const s = el('span', { class: `teach-swatch ${m.group}` });
  s.style.setProperty('--c', m.colour);
  return s;
}

export function mountTeaching(root, { core } = {}) {
  if (root.teaching) return root.teaching;
  root.classList.add('teach-root');
  let disposed = false;
  let runner = null;  // the experiment's pool of workers (section 2), started once the first live trial is drawn
  const ownCore = !core;
  core = core ?? new CoreWorker();
  const $ = (id) => root.querySelector(`#${id}`);
  const wrap = el('div', { class: 'teach-wrap' });
  root.append(wrap);
  wrap.append(el('p', { class: 'teach-intro', text: 'Why does SARA survive skin-marker artefact when the fits do not? Change the simulated trial below and watch, then run the paper’s whole experiment.' }));
  const live = buildLive(wrap);
  const grid = buildGrid(wrap);
  const fusion = new FusionStudy(wrap, core);

  // ---- 1. the live trial ---------------------------------------------------------------------
  const view = new LiveView($('teach-view'));
  const tbody = $('teach-errors').querySelector('tbody');
  const rows = new Map();
  for (const group of ['transformation', 'fitting']) {
    tbody.append(el('tr', { class: 'teach-group' }, el('td', { colspan: '4', text: group === 'fitting' ? 'fitting methods' : 'transformation methods' })));
    for (const m of METHODS.filter((x) => x.group === group)) {
      const box = el('input', { type: 'checkbox', checked: true, 'data-method': m.id, title: `show ${m.name}` });
      box.addEventListener('change', () => view.setVisible(m.id, box.checked));
      const err = el('td', { class: 'err', text: '…' }), tilt = el('td', { class: 'tilt', text: '' });
      const bar = el('span', { class: 'teach-bar' });
      bar.style.setProperty('--c', m.colour);
      const tr = el('tr', { 'data-method': m.id }, el('td', { class: 'name' }, el('label', {}, box, swatch(m), ` ${m.short}`)), err, tilt,
        el('td', { class: 'bar' }, el('span', { class: 'teach-bar-track' }, bar)));
      tr.title = m.name;
      tbody.append(tr);
      rows.set(m.id, { tr, err, tilt, bar });
    }
  }

  const liveStatus = $('teach-live-status');
  const readOptions = () => {
    const frames = Number($('teach-frames').value), seed = Number($('teach-seed').value);
    const o = {
      scenario: root.querySelector('input[name="teach-scenario"]:checked').value,
      noise: $('teach-noise').value,
      romDeg: Number($('teach-rom').value),
      noiseSdMm: Number($('teach-sd').value),
      frames, seed,
    };
    const c = readChoices(root, 'teach');
    if (c.error) return { error: c.error };
    Object.assign(o, c.choices, { biasTrials: $('teach-bias').checked ? BIAS_TRIALS : 0 });
    if (!Number.isInteger(frames) || frames < FRAMES[0] || frames > FRAMES[1]) return { error: `frames must be a whole number from ${FRAMES[0]} to ${FRAMES[1]}` };
    if (!Number.isInteger(seed) || seed < 0) return { error: 'the seed must be a whole number ≥ 0' };
    return { options: o };
  };
  const showOutputs = () => {
    $('teach-sd-out').textContent = `${Number($('teach-sd').value).toFixed(1)} mm`;
    $('teach-rom-out').textContent = `±${$('teach-rom').value}°`;
  };

  // Only the latest request's answer is drawn: while one is computing, further changes wait and
  // then send once; an answer that arrives after the controls moved is dropped.
  let seq = 0, drawn = 0, inFlight = false, again = false, timer = 0;
  let lastLive = null; // the last answer drawn, to redraw at another scale without recomputing
  const setLive = (state, text) => { live.dataset.state = state; liveStatus.textContent = text; liveStatus.classList.toggle('error', state === 'error'); };
  function draw(v) {
    lastLive = v;
    view.setTrial(v);
    view.setPlanes(v.options.planeOffsetMm);
    view.setEstimates(v.methods);
    view.setBias(v.bias);
    const off = view.offView();
    const finite = v.methods.filter((m) => Number.isFinite(m.eq3Mm)).map((m) => m.eq3Mm);
    const bestMm = finite.length ? Math.min(...finite) : NaN;
    for (const m of v.methods) {
      const r = rows.get(m.method);
      if (!r) continue;
      const ok = Number.isFinite(m.eq3Mm);
      r.tr.classList.toggle('failed', !ok);
      r.tr.classList.toggle('best', ok && m.eq3Mm === bestMm);
      r.err.textContent = ok ? formatMm(m.eq3Mm) : `failed: ${m.message || m.status}`;
      if (ok && off.has(m.method)) r.err.append(el('small', { text: 'off the view' }));
      r.err.title = ok ? `${m.eq3Mm} mm${m.warnings.length ? `\n${m.warnings.join('\n')}` : ''}` : `${m.status}: ${m.message}`;
      r.tilt.textContent = ok ? `${m.angleErrorDeg < 0.1 ? m.angleErrorDeg.toFixed(3) : m.angleErrorDeg.toPrecision(2)}°` : '';
      const frac = ok ? Math.max(0.02, Math.min(1, (Math.log10(Math.max(m.eq3Mm, 1e-3)) + 2) / 6)) : 0;
      r.bar.style.width = `${(100 * frac).toFixed(1)}%`;
    }
    const o = v.options;
    $('teach-notice-text').textContent = noticeFor(o);
    root.querySelectorAll('[data-preset]').forEach((b) => b.classList.toggle('active', PRESETS[Number(b.dataset.preset)].notice === noticeFor(o)));
    const span = o.angleLaw === LAW.OneSided ? `[0, ${o.romDeg}°]` : `±${o.romDeg}°`;
    const b = v.bias;
    const biasText = b ? ` Mean SARA axis of ${b.trials - b.failed} more trials: ${formatMm(b.towardMovingMm)} toward the shank (SD ${formatMm(b.towardMovingSdMm)}), ${formatMm(b.towardReferenceMm)} toward the thigh.` : '';
    setLive('ready', `Scenario ${o.scenario}, ${o.noise} noise ${o.noiseSdMm.toFixed(1)} mm, angles in ${span} (measured range ${v.romDeg.toFixed(1)}°), ${v.frames} frames, seed ${o.seed}; ${describeChoices(o)} — computed in ${Math.round(v.elapsedMs)} ms.`);
    $('teach-bias-status').textContent = biasText.trim();
    drawn++;
    live.dataset.seq = String(drawn);
  }
  async function send() {
    if (inFlight) { again = true; return; }
    const read = readOptions();
    if (read.error) { setLive('error', `Not simulated: ${read.error}.`); return; }
    inFlight = true;
    const mine = ++seq;
    setLive('computing', 'Simulating and estimating…');
    const r = await core.call('liveTrial', { options: read.options });
    inFlight = false;
    if (again) { again = false; send(); return; } // the controls moved meanwhile: this answer is stale
    if (mine !== seq || disposed) return;
    // The worker is shared with the analysis tab; if it was stopped there, simply ask again.
    if (!r.ok && r.error.code === 'cancelled') { schedule(); return; }
    if (!r.ok) { setLive('error', `Failed: ${r.error.message} [${r.error.code}]`); return; }
    draw(r.value);
    // Once the first trial is drawn, the experiment's workers start and warm up meanwhile.
    warmGrid();
  }
  const schedule = () => { showOutputs(); clearTimeout(timer); timer = setTimeout(send, DEBOUNCE_MS); };
  $('teach-controls').addEventListener('input', schedule);
  $('teach-controls').addEventListener('change', schedule);
  $('teach-controls').addEventListener('submit', (e) => e.preventDefault());
  $('teach-reseed').addEventListener('click', () => { $('teach-seed').value = String(Number($('teach-seed').value || 0) + 1); schedule(); });
  $('teach-animate').addEventListener('change', (e) => view.setAnimate(e.target.checked));
  $('teach-exaggerate').addEventListener('change', (e) => {
    view.setExaggeration(Number(e.target.value));
    if (live.dataset.state === 'ready' && lastLive) draw(lastLive);
  });
  $('teach-reset-view').addEventListener('click', () => view.resetCamera());
  root.querySelectorAll('[data-preset]').forEach((b) => b.addEventListener('click', () => {
    const p = PRESETS[Number(b.dataset.preset)];
    root.querySelector(`#teach-scenario-${p.set.scenario}`).checked = true;
    $('teach-noise').value = p.set.noise;
    $('teach-rom').value = String(p.set.romDeg);
    $('teach-sd').value = String(p.set.noiseSdMm);
    $('teach-layout').value = p.set.layout;
    $('teach-angle-law').value = p.set.angleLaw;
    $('teach-planes').value = String(p.set.planeOffsetMm);
    $('teach-fit-start').value = p.set.fitStart;
    schedule();
  }));
  showOutputs();
  send();

  // ---- 2. the experiment ---------------------------------------------------------------------
  const legend = $('teach-legend');
  for (const m of METHODS) {
    const box = el('input', { type: 'checkbox', checked: true, 'data-method': m.id });
    box.addEventListener('change', () => plots.setVisible(m.id, box.checked));
    const line = el('span', { class: `teach-line ${m.group}${m.id === 'att' ? ' att' : ''}` });
    line.style.setProperty('--c', m.colour);
    legend.append(el('label', { class: 'teach-legend-item', title: m.name }, box, line, ` ${m.short}`));
  }
  const plots = new GridPlots($('teach-figs'));
  const headline = $('teach-headline');
  const gridStatus = $('teach-grid-status'), progress = $('teach-progress');
  const csvBox = $('teach-csv');
  let csv = '', csvName = '';
  function gridRunner() { return (runner = runner ?? new GridRunner({ spawn: spawnCoreWorker })); }
  function warmGrid() { if (!disposed && !runner?.running) gridRunner().warm(); }
  const setGrid = (state, text) => { grid.dataset.state = state; gridStatus.textContent = text; gridStatus.classList.toggle('error', state === 'error'); };
  const updateHeadline = (ix) => {
    const c = HEADLINE.check(ix);
    const [verdict, measured] = [headline.querySelector('.teach-verdict'), headline.querySelector('.teach-measured')];
    verdict.className = `teach-verdict ${c.state}`;
    verdict.textContent = STATE_WORDS[c.state];
    measured.textContent = c.state === 'waiting' ? c.text : `jointfit: ${c.text}`;
  };

  $('teach-run').addEventListener('click', async () => {
    const trials = Number($('teach-trials').value), seed = Number($('teach-grid-seed').value);
    if (!Number.isInteger(trials) || trials < 1 || trials > 5000) { setGrid('error', 'Trials per cell must be a whole number from 1 to 5000.'); return; }
    if (!Number.isInteger(seed) || seed < 0) { setGrid('error', 'The seed must be a whole number ≥ 0.'); return; }
    const chosen = readChoices(root, 'teach-grid');
    if (chosen.error) { setGrid('error', `Not run: ${chosen.error}.`); return; }
    const choices = chosen.choices;
    gridRunner();
    plots.reset();
    csv = ''; csvBox.value = '';
    $('teach-export').disabled = true;
    $('teach-run').disabled = true;
    $('teach-cancel').disabled = false;
    delete grid.dataset.elapsedMs;
    const all = [];
    const t0 = performance.now();
    // The page repaints at most every PROGRESS_MS: each repaint costs the main thread time that
    // the workers, on the same cores, would otherwise have. The callbacks below only record;
    // paint() draws the cells finished since the last one and the latest progress.
    const pendingCells = [];
    let latest = null, lastPaint = -Infinity, paintTimer = 0;
    const paint = () => {
      clearTimeout(paintTimer);
      paintTimer = 0;
      lastPaint = performance.now();
      if (disposed) return;
      if (pendingCells.length) {
        for (const cellRows of pendingCells.splice(0)) plots.addCell(cellRows);
        const ix = indexRows(all);
        plots.updateNotes(ix);
        updateHeadline(ix);
      }
      if (latest) {
        const { done, total, cells } = latest;
        progress.value = done / total;
        const s = (lastPaint - t0) / 1000;
        const left = done > 0 ? (s * (total - done)) / done : NaN;
        setGrid('running', `${cells} of 36 cells, ${done.toLocaleString('en')} of ${total.toLocaleString('en')} trials, ${formatS(s)}${done < total && Number.isFinite(left) ? `, about ${formatS(left)} left` : ''} on ${runner.size} workers`);
        latest = null;
      }
    };
    const schedule = () => {
      if (!paintTimer) paintTimer = setTimeout(paint, Math.max(0, PROGRESS_MS - (performance.now() - lastPaint)));
    };
    progress.value = 0;
    setGrid('running', `Starting ${runner.size} workers…`);
    // The 3D sweep pauses meanwhile, so every core goes to the experiment.
    view.setAnimate(false);
    // The verdicts under each plot are the checks of annotations.js on this run's rows, so they
    // are recomputed for whichever variant was chosen.
    const r = await runner.run({ trials, seed, ...choices }, {
      onCell: (c, cellRows) => {
        all.push(...cellRows);
        pendingCells.push(cellRows);
        schedule();
      },
      onProgress: (done, total, cells) => {
        latest = { done, total, cells };
        schedule();
      },
    });
    paint();  // what is left, before the run's time is taken
    const elapsed = performance.now() - t0;
    view.setAnimate($('teach-animate').checked);
    $('teach-run').disabled = false;
    $('teach-cancel').disabled = true;
    if (disposed) return;
    // The CSV is the core's (simulation/reproduction.h), byte for byte the native program's.
    const text = r.ok ? await core.call('reproductionCsv', { rows: r.value }) : null;
    if (disposed) return;
    if (text && !text.ok) {
      setGrid('error', `The experiment's CSV could not be written: ${text.error.message} [${text.error.code}]`);
    } else if (r.ok) {
      csv = text.value;
      const variant = Object.entries(DEFAULT_CHOICES).every(([k, d]) => choices[k] === d) ? ''
        : `-${choices.layout}-${choices.angleLaw}-${choices.fitStart}-planes${choices.planeOffsetMm}`;
      csvName = `reproduction-n${trials}-seed${seed}${variant}.csv`;
      csvBox.value = csv;
      $('teach-export').disabled = false;
      progress.value = 1;
      grid.dataset.elapsedMs = String(Math.round(elapsed));
      grid.dataset.trials = String(trials);
      grid.dataset.seed = String(seed);
      grid.dataset.variant = `${choices.layout}/${choices.angleLaw}/${choices.fitStart}/${choices.planeOffsetMm}`;
      setGrid('done', `Done: 36 cells × ${trials.toLocaleString('en')} trials in ${formatS(elapsed / 1000)} on ${runner.size} workers (seed ${seed}; ${describeChoices(choices)}).`);
    } else if (r.error.code === 'cancelled') {
      warmGrid();  // (cancelling replaced the workers)
      setGrid('cancelled', `Cancelled after ${formatS(elapsed / 1000)}; the plots keep the cells that finished. Export needs a complete run.`);
    } else {
      setGrid('error', `The experiment stopped: ${r.error.message} [${r.error.code}]`);
    }
  });
  $('teach-cancel').addEventListener('click', () => runner?.cancel());
  $('teach-export').addEventListener('click', () => {
    if (!csv) return;
    download(csvName, new Blob([csv], { type: 'text/csv' }));
  });

  const api = {
    dispose() {
      disposed = true;
      clearTimeout(timer);
      runner?.dispose();
      if (ownCore) core.dispose();
      view.dispose();
      plots.destroy();
      fusion.dispose();
      wrap.remove();
      delete root.teaching;
    },
  };
  root.teaching = api;
  return api;
}
