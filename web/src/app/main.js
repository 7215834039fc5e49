// The page: load a trial, choose the two segments, estimate, see and export the result.
// Every computation runs in the core worker (web/src/worker); this file only moves state between
// the store, the panels, the 3D viewer and the plots. Errors go to the status line and never
// replace what is already loaded.
import { Store } from './store.js';
import { Plots } from './plots.js';
import { Viewer } from '../viewer/viewer.js';
import { CoreWorker } from '../worker/client.js';
import {
  ALL_METHODS, AXIS_METHODS, METHOD_NAMES, METHOD_COLOURS, jsonResult, csvRow, CSV_HEADER, textReport, axisAngleDeg, lineDistanceMm,
  resultDistanceMm, hingeReading, describe,
} from '../lib/results.js';
import { labAt } from '../lib/placement.js';
import exampleCsv from '../../../public/examples/virtual-knee.csv?raw';

const $ = (id) => document.getElementById(id);
const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
const fx = (x, d = 2) => (Number.isFinite(x) ? x.toFixed(d) : '–');
const v3 = (v, d = 1) => `(${Array.from(v, (x) => fx(x, d)).join(', ')})`;
const split = (s) => s.split(/[,\s;]+/).map((x) => x.trim()).filter(Boolean);

const store = new Store();
const core = new CoreWorker();
const ui = { viewer: null, plots: null, hidden: new Set(), highlight: null, playing: false, token: 0, loadToken: 0 };

function status(text, kind = 'info') {
  $('status').textContent = text;
  $('status').className = kind;
}
function busy(on) { $('busy').hidden = !on; }
function progress(el, done, total) {
  el.hidden = false;
  if (total > 0) { el.max = total; el.value = done; } else el.removeAttribute('value');
}

// ---- loading ------------------------------------------------------------------------------

function readWithProgress(file) {
  return new Promise((resolve, reject) => {
    const r = new FileReader();
    r.onprogress = (e) => progress($('load-progress'), e.loaded, e.lengthComputable ? e.total : 0);
    r.onload = () => resolve(r.result);
    r.onerror = () => reject(r.error ?? new Error('the browser could not read the file'));
    r.readAsArrayBuffer(file);
  });
}

async function loadFile(file) {
  const token = ++ui.loadToken;
  status(`Reading ${file.name} (${(file.size / 1e6).toFixed(1)} MB)…`);
  let buffer;
  try {
    buffer = await readWithProgress(file);
  } catch (e) {
    $('load-progress').hidden = true;
    return status(`Could not read ${file.name}: ${e.message}` + keptNote(), 'error');
  }
  if (token === ui.loadToken) await loadBytes(buffer, file.name, token);
}

const keptNote = () => (store.recording ? ` — ${store.recording.fileName} is still loaded.` : '');

async function loadBytes(buffer, name, token = ++ui.loadToken) {
  progress($('load-progress'), 0, 0);
  status(`Decoding ${name}…`);
  busy(true);
  const r = await core.call('readTrial', { bytes: buffer, fileName: name }, { transfer: true });
  if (token !== ui.loadToken) return;
  if (!r.ok) {
    busy(false);
    $('load-progress').hidden = true;
    return status(`Could not read ${name}: ${r.error.message} [${r.error.code}]` + keptNote(), 'error');
  }
  const rec = r.value;
  rec.fileName = name;
  status(`Looking for rigid marker clusters in ${name}…`);
  const s = await core.call('detectSegments', { trial: rec.trial });
  busy(false);
  $('load-progress').hidden = true;
  if (token !== ui.loadToken) return;
  const none = !s.ok && s.error.code === 'no-suggestion';  // clusters found, but no joint among them
  store.setRecording(rec, s.ok ? s.value : none ? { clusters: s.error.clusters } : null);
  const sug = s.ok ? s.value : null;
  store.setSegments(sug ? sug.referenceLabels : [], sug ? sug.movingLabels : []);
  if (sug) {
    status(`Loaded ${name}. Suggested segments: reference ${sug.referenceLabels.join(', ')}; moving ${sug.movingLabels.join(', ')}. Estimating…`);
    await estimate();
  } else {
    status(`Loaded ${name}. ${none ? `No segments suggested (${s.error.message}); ` : ''}choose the reference and moving markers (click them in the list or the view).`, none ? 'info' : 'error');
  }
}

function loadExample() {
  const bytes = new TextEncoder().encode(exampleCsv);
  return loadBytes(bytes.buffer, 'virtual-knee.csv (example)');
}

// ---- the trial summary and marker list -----------------------------------------------------

function subjectOf(label) {
  const i = label.indexOf(':');
  return i > 0 ? label.slice(0, i) : '';
}

function renderSummary() {
  const rec = store.recording;
  const d = describe(rec);
  const gaps = Object.values(d.gaps).reduce((a, b) => a + b, 0);
  const ev = d.events.length ? d.events.map((e) => `${esc(e.context ? e.context + ' ' : '')}${esc(e.label)} @${e.frame}`).join(', ') : 'none';
  $('summary').innerHTML = `<dl class="facts">
    <dt>file</dt><dd>${esc(d.file)} <span class="muted">(${esc(d.format)})</span></dd>
    <dt>markers</dt><dd>${d.markers}${d.subjects.length ? ` · subjects ${d.subjects.map(esc).join(', ')}` : ''}</dd>
    <dt>frames</dt><dd>${d.firstFrame}–${d.lastFrame} (${d.frames}) at ${fx(d.rateHz, 2)} Hz · ${fx(d.frames / d.rateHz, 1)} s</dd>
    <dt>units</dt><dd>mm${d.sourceUnits && d.sourceUnits !== 'mm' ? ` (converted from ${esc(d.sourceUnits)})` : ''}</dd>
    <dt>gaps</dt><dd>${gaps ? `${gaps} missing samples (per marker in the list below)` : 'none'}</dd>
    <dt>events</dt><dd>${ev}</dd></dl>` +
    d.notes.map((n) => `<p class="note">Note: ${esc(n)}</p>`).join('');
  for (const id of ['event-from', 'event-to']) {
    $(id).innerHTML = '<option value="">–</option>' + d.events.map((e) => `<option value="${e.frame}">${esc(e.context ? e.context + ' ' : '')}${esc(e.label)} @${e.frame}</option>`).join('');
    $(id).disabled = d.events.length === 0;
  }
}

function renderMarkerList() {
  const rec = store.recording;
  if (!rec) { $('marker-list').innerHTML = ''; return; }
  const { labels } = rec.trial;
  const roles = store.segments;
  const groups = new Map();
  labels.forEach((l, i) => {
    const g = subjectOf(l);
    if (!groups.has(g)) groups.set(g, []);
    groups.get(g).push(i);
  });
  const chip = (i) => {
    const l = labels[i];
    const role = roles.reference.includes(l) ? 'reference' : roles.moving.includes(l) ? 'moving' : '';
    const gaps = rec.gaps[i];
    const g = subjectOf(l);
    return `<button type="button" class="marker ${role}" data-m="${i}" title="${esc(l)}: ${gaps ? `${gaps} frames missing` : 'no gaps'}">${esc(g ? l.slice(g.length + 1) : l)}${gaps ? `<small>${gaps}</small>` : ''}</button>`;
  };
  $('marker-list').innerHTML = [...groups.entries()].map(([g, list]) =>
    `<div class="marker-group">${groups.size > 1 || g ? `<div class="group-name">${esc(g || 'no subject prefix')}</div>` : ''}${list.map(chip).join('')}</div>`).join('');
  const sug = store.suggestion;
  $('clusters').innerHTML = sug && sug.clusters.length ? `<div class="clusters-title">Rigid clusters found — use as</div>` + sug.clusters.map((c, i) =>
    `<div class="cluster"><span>${esc(c.labels.join(', '))} <small class="muted">(±${fx(c.rigidityMm, 1)} mm${c.subject ? `, ${esc(c.subject)}` : ''})</small></span>` +
    `<button type="button" data-cluster="${i}" data-role="reference">reference</button><button type="button" data-cluster="${i}" data-role="moving">moving</button></div>`).join('') : '';
}

function toggleMarker(index, shift) {
  const rec = store.recording;
  if (!rec) return;
  const l = rec.trial.labels[index];
  let role = document.querySelector('input[name=assign]:checked').value;
  if (shift) role = role === 'reference' ? 'moving' : 'reference';
  const other = role === 'reference' ? 'moving' : 'reference';
  const seg = { reference: [...store.segments.reference], moving: [...store.segments.moving] };
  if (seg[role].includes(l)) seg[role] = seg[role].filter((x) => x !== l);
  else { seg[role].push(l); seg[other] = seg[other].filter((x) => x !== l); }
  store.setSegments(seg.reference, seg.moving);
  status(`${l} ${seg[role].includes(l) ? `added to the ${role}` : `removed from the ${role}`} segment. Press Estimate when the segments are ready.`);
}

// ---- estimation ---------------------------------------------------------------------------

async function estimate() {
  const rec = store.recording;
  if (!rec) return status('Load a trial first (or try the example).', 'error');
  const reference = split($('reference').value), moving = split($('moving').value);
  const frames = $('frames').value.trim() || undefined;
  const method = $('method').value;
  const request = { reference, moving, method, frames, bootstrap: Math.max(0, Math.min(2000, Number($('bootstrap').value) || 0)),
    accuracy: Math.max(0, Math.min(1000, Math.round(Number($('accuracy').value) || 0))), perFrame: true };
  const token = ++ui.token;
  $('run').disabled = true;
  progress($('estimate-progress'), 0, 0);
  status('Estimating…');
  const r = await core.call('estimate', { trial: rec.trial, request }, {
    onProgress: (done, total, stage) => {
      if (token !== ui.token) return;
      progress($('estimate-progress'), done, total);
      status(`Estimating: ${METHOD_NAMES[stage] ?? String(stage).replace(/^[\w-]+/, (m) => METHOD_NAMES[m] ?? m)} (${done + 1} of ${total})…`);
    },
  });
  if (token !== ui.token) return;
  $('run').disabled = false;
  $('estimate-progress').hidden = true;
  if (!r.ok) return status(`${r.error.message} [${r.error.code}]${store.analysis ? ' — the previous result is still shown.' : ''}`, 'error');
  ui.highlight = r.value.results.find((x) => x.status === 'ok')?.method ?? null;
  store.setAnalysis(r.value, { ...request, file: rec.fileName });
  store.setFrame(r.value.atFrame - rec.trial.firstFrame);
  const ok = r.value.results.filter((x) => x.status === 'ok');
  const failed = r.value.results.length - ok.length;
  status(`Done: ${ok.length} of ${r.value.results.length} methods gave an answer${failed ? ` (${failed} could not: see the table)` : ''}. ` +
    `RoM ${fx(r.value.motion.romDeg, 0)}°, ${r.value.framesUsed} frames used.`, failed && !ok.length ? 'error' : 'info');
}

// ---- results table -------------------------------------------------------------------------

const ACCURACY_WORDING = "simulated from this trial's own motion and noise; skin artefact that follows the joint angle exactly cannot be seen in the data and is not included";

/** The results table's "expected error" cell: 95th percentiles (medians in the tooltip). */
function accuracyCell(x) {
  const a = x.accuracy;
  const text = a.eq3Mm ? `${fx(a.angleDeg.p95, 2)}°, ${fx(a.eq3Mm.p95, 1)} mm` : `${fx(a.centreMm.p95, 1)} mm`;
  const tip = `${a.trials} simulated trials${a.failed ? `, ${a.failed} failed` : ''}; median ` +
    (a.eq3Mm ? `${fx(a.angleDeg.median, 2)}°, ${fx(a.eq3Mm.median, 1)} mm` : `${fx(a.centreMm.median, 1)} mm`) + `. ${ACCURACY_WORDING}`;
  return `<td class="expected-error" title="${esc(tip)}">${text}${a.failed ? ` <small>(${a.failed} failed)</small>` : ''}</td>`;
}

function renderResults() {
  const a = store.analysis;
  const rec = store.recording;
  const has = Boolean(a);
  for (const id of ['export-json', 'export-csv', 'export-report']) $(id).disabled = !has;
  $('export-png').disabled = !rec;
  if (!a) { $('results').innerHTML = '<p class="hint">Load a trial and press Estimate.</p>'; return; }
  const i = store.frame, fileFrame = i + rec.trial.firstFrame;
  const baseline = a.results.find((x) => x.status === 'ok' && x.kind === 'axis') ?? a.results.find((x) => x.status === 'ok');
  const stale = JSON.stringify([store.segments.reference, store.segments.moving]) !== JSON.stringify([store.asked.reference, store.asked.moving]);
  const rows = a.results.map((x) => {
    const colour = METHOD_COLOURS[x.method];
    const name = `<label class="swatch-cell"><input type="checkbox" data-show="${x.method}" ${ui.hidden.has(x.method) ? '' : 'checked'}>` +
      `<span class="swatch" style="background:${colour}"></span>${esc(METHOD_NAMES[x.method] ?? x.method)}</label>`;
    if (x.status !== 'ok') return `<tr data-method="${x.method}" class="failed"><td>${name}</td><td colspan="11" class="bad">could not estimate: ${esc(x.message)} <small>[${esc(x.status)}]</small></td></tr>`;
    const lab = labAt(x, a, i);
    const labCells = !lab ? '<td colspan="2" class="muted">no pose of both segments in this frame</td>'
      : x.axis ? `<td class="lab-point" data-value="${esc(JSON.stringify(lab.point))}">${v3(lab.point)}</td><td class="lab-direction" data-value="${esc(JSON.stringify(lab.direction))}">${v3(lab.direction, 4)}</td>`
        : `<td class="lab-point" data-value="${esc(JSON.stringify(lab.centre))}">${v3(lab.centre)}</td><td class="muted">centre</td>`;
    const local = x.axis ? `<td>${v3(x.axis.reference.point)}<br>${v3(x.axis.reference.direction, 4)}</td><td>${v3(x.axis.moving.point)}<br>${v3(x.axis.moving.direction, 4)}</td>`
      : `<td>${v3(x.centre.reference)}</td><td>${v3(x.centre.moving)}</td>`;
    let vs = '<td class="muted">–</td>';
    if (baseline && baseline !== x) {
      const ang = x.axis && baseline.axis ? `${fx(axisAngleDeg(x.axis.reference.direction, baseline.axis.reference.direction), 1)}°, ` : '';
      const dist = x.axis && baseline.axis ? lineDistanceMm(x.axis.reference, baseline.axis.reference)
        : resultDistanceMm(x.axis ? { axis: { lab: x.axis.reference } } : { centre: { lab: x.centre.reference } },
          baseline.axis ? { axis: { lab: baseline.axis.reference } } : { centre: { lab: baseline.centre.reference } });
      vs = `<td>${ang}${fx(dist, 1)} mm</td>`;
    } else if (baseline === x) vs = '<td class="muted">baseline</td>';
    const sv = x.singularValues?.length === 6 ? `<td title="${esc(hingeReading(x))}">${fx(x.singularValues[5] / x.singularValues[4], 3)}</td>` : '<td class="muted">–</td>';
    const bs = x.bootstrap ? `<td>${x.axis ? `${fx(x.bootstrap.coneHalfAngleDeg, 2)}°, ` : ''}${fx(x.bootstrap.pointSpreadMm, 1)} mm${x.bootstrap.failed ? ` <small>(${x.bootstrap.failed} failed)</small>` : ''}</td>` : '<td class="muted">–</td>';
    const acc = x.accuracy ? accuracyCell(x) : '<td class="muted">–</td>';
    const warnings = x.warnings.length ? `<tr class="warn-row" data-warnings-of="${x.method}"><td></td><td colspan="11">⚠ ${x.warnings.map(esc).join('<br>⚠ ')}</td></tr>` : '';
    return `<tr data-method="${x.method}" class="${x.method === ui.highlight ? 'highlight' : ''}${warnings ? ' has-warnings' : ''}"><td>${name}</td>${labCells}${local}${vs}<td>${fx(x.romDeg, 1)}°</td><td>${x.framesUsed}</td>` +
      `<td>${fx(x.residualRmsMm, 2)}</td>${sv}${bs}${acc}</tr>${warnings}`;
  });
  // Markers not rigid with their segment (core: pose/marker_rigidity.h): named, with a button
  // that drops them and re-estimates when each segment keeps >= 3 markers.
  const nonRigid = a.nonRigidMarkers ?? [];
  const keeps = (m) => (store.asked[m.segment]?.length ?? 0) - nonRigid.filter((n) => n.segment === m.segment).length >= 3;
  const droppable = nonRigid.filter(keeps).map((m) => m.label);
  const nonRigidBox = !nonRigid.length || stale ? '' : `<p class="warn-box" id="non-rigid">⚠ ${nonRigid.map((m) =>
    `${esc(m.label)} is not rigid with the ${m.segment} segment: it moves ${fx(m.rmsMm, 1)} mm RMS relative to ${esc(m.relativeTo.join(', '))}`).join('; ')}. ` +
    (droppable.length ? `<button type="button" id="drop-non-rigid" data-labels="${esc(JSON.stringify(droppable))}">drop ${esc(droppable.join(', '))} and re-estimate</button>`
      : 'Dropping them would leave a segment with fewer than 3 markers: add markers that are rigid with it.') + '</p>';
  const jointRead = a.results.find((x) => x.jointReading);  // the core's one reading, the same on every result
  const motionNote = a.motion.romDeg < 20 ? `<p class="warn-box">The joint rotated only ${fx(a.motion.romDeg, 0)}° between the segments. The paper (Ehrig et al. 2007) shows errors of several centimetres for most methods below about 20°; SARA and ATT are the most robust, but check the bootstrap cone.</p>` : '';
  $('results').innerHTML = `${stale ? '<p class="warn-box">The segments changed since this estimate; press Estimate to update.</p>' : ''}${nonRigidBox}${motionNote}
    <div class="table-wrap"><table id="results-table">
    <thead><tr><th rowspan="2">method</th><th colspan="2">lab, at frame <span id="results-frame">${fileFrame}</span> (mm)</th><th rowspan="2">in the reference segment</th><th rowspan="2">in the moving segment</th>
      <th rowspan="2">vs ${baseline ? esc(METHOD_NAMES[baseline.method] ?? baseline.method) : '–'}</th><th rowspan="2">RoM</th><th rowspan="2">frames</th><th rowspan="2">residual (mm)</th>
      <th rowspan="2" title="smallest over second-smallest singular value (SARA/ATT): small = a hinge">σ6/σ5</th><th rowspan="2" title="resampling blocks of frames: the precision of this answer">95% bootstrap</th><th rowspan="2" title="${esc(ACCURACY_WORDING)}">expected error (95%)</th></tr>
      <tr><th>point near the joint</th><th>direction</th></tr></thead>
    <tbody>${rows.join('')}</tbody></table></div>
    ${jointRead ? `<p class="reading"><b>Hinge or ball?</b> ${esc(hingeReading(jointRead))}</p>` : ''}
    ${a.results.some((x) => x.accuracy) ? `<p class="hint" id="accuracy-note"><b>Expected error</b>: ${esc(ACCURACY_WORDING)}. The median and the 95th percentile of the error (Eq. 3 distance at ±10 mm about the joint, and the angle; for centres the distance) over the simulated trials; the bootstrap beside it is the precision only.</p>` : ''}
    <p class="hint">Points and directions in the segments' own frames do not change with the frame; the lab columns follow the frame shown. Click a row to show its bootstrap cone; untick to hide a method in the view.</p>`;
}

function updateResultsFrame() {
  const a = store.analysis;
  if (!a || !$('results-table')) return;
  const i = store.frame;
  $('results-frame').textContent = String(i + store.recording.trial.firstFrame);
  for (const x of a.results) {
    if (x.status !== 'ok') continue;
    const row = document.querySelector(`#results-table tr[data-method="${x.method}"]`);
    const lab = labAt(x, a, i);
    const p = row?.querySelector('.lab-point'), d = row?.querySelector('.lab-direction');
    if (!lab || !p) { renderResults(); return; }
    const point = x.axis ? lab.point : lab.centre;
    p.textContent = v3(point); p.dataset.value = JSON.stringify(point);
    if (d && x.axis) { d.textContent = v3(lab.direction, 4); d.dataset.value = JSON.stringify(lab.direction); }
  }
}

// ---- the 3D view, legend, plots -------------------------------------------------------------

function indices(labels) {
  const all = store.recording.trial.labels;
  return labels.map((l) => all.indexOf(l)).filter((i) => i >= 0);
}

/** The 3D view, made on first use. */
function viewer() {
  if (ui.viewer) return ui.viewer;
  ui.viewer = new Viewer($('viewer'));
  ui.viewer.onMarkerClick = (m, e) => toggleMarker(m, e.shiftKey);
  ui.viewer.onMarkerHover = (m) => {
    if (m < 0 || !store.recording) { $('viewer').title = ''; return; }
    const l = store.recording.trial.labels[m];
    $('viewer').title = `${l} — click to add to / remove from the ${document.querySelector('input[name=assign]:checked').value} segment`;
  };
  return ui.viewer;
}

function drawMethods() {
  const a = store.analysis;
  if (!ui.viewer) return;
  if (!a) { ui.viewer.setMethods([]); ui.viewer.setPoses(null, null); $('legend').innerHTML = ''; return; }
  ui.viewer.setPoses(a.poses.reference.transforms, a.poses.moving.transforms);
  const shown = a.results.filter((x) => x.status === 'ok' && !ui.hidden.has(x.method));
  ui.viewer.setMethods(shown.map((x) => ({
    method: x.method, colour: METHOD_COLOURS[x.method],
    axis: x.axis ? { point: Array.from(x.axis.reference.point), direction: Array.from(x.axis.reference.direction) } : null,
    centre: x.centre ? Array.from(x.centre.reference) : null,
    cone: x.bootstrap?.coneHalfAngleDeg, spreadMm: x.bootstrap?.pointSpreadMm,
  })), ui.highlight);
  $('legend').innerHTML = shown.map((x) => `<div><span class="swatch" style="background:${METHOD_COLOURS[x.method]}"></span>${esc(METHOD_NAMES[x.method])}${x.method === ui.highlight && x.bootstrap ? ' <small>(cone: 95% bootstrap)</small>' : ''}</div>`).join('') +
    '<div class="legend-seg"><span class="dot ref"></span>reference <span class="dot mov"></span>moving <span class="dot none"></span>other markers</div>';
}

function showFrame() {
  const rec = store.recording;
  if (!rec) return;
  const i = store.frame;
  $('frame-slider').value = String(i);
  const f = i + rec.trial.firstFrame;
  $('frame-readout').textContent = `frame ${f} · ${fx(i / rec.trial.rateHz, 2)} s`;
  ui.viewer?.setFrame(i);
  ui.plots?.setFrame(f);
  updateResultsFrame();
}

function showPlots() {
  const a = store.analysis;
  if (!a || !a.motion.angleDeg) { ui.plots.empty(); return; }
  const rec = store.recording;
  const frames = Array.from({ length: rec.trial.frames }, (_, i) => i + rec.trial.firstFrame);
  ui.plots.show(frames, a.motion.angleDeg, { reference: a.poses.reference.rmsResidualMm, moving: a.poses.moving.rmsResidualMm });
  ui.plots.setFrame(store.frame + rec.trial.firstFrame);
  ui.plots.setRange(store.range);
}

// ---- playback -----------------------------------------------------------------------------

function togglePlay(force) {
  if (!store.recording) return;
  ui.playing = force ?? !ui.playing;
  $('play').textContent = ui.playing ? '❚❚' : '▶';
  if (!ui.playing) return;
  let last = performance.now(), acc = store.frame;
  const step = (now) => {
    if (!ui.playing || !store.recording) return;
    const t = store.recording.trial;
    acc += ((now - last) / 1000) * t.rateHz * Number($('speed').value);
    last = now;
    if (acc >= t.frames) acc = 0;
    store.setFrame(Math.floor(acc));
    requestAnimationFrame(step);
  };
  requestAnimationFrame(step);
}

// ---- exports ------------------------------------------------------------------------------

function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
const stem = () => (store.recording?.fileName ?? 'trial').replace(/\s*\(example\)$/, '').replace(/\.[^.]+$/, '');
const jsonRows = () => store.analysis.results.map((x) => jsonResult(store.recording.fileName, x));

function exportJson() {
  download(`${stem()}-jointfit.json`, new Blob([JSON.stringify(jsonRows(), null, 1) + '\n'], { type: 'application/json' }));
  status('Saved the results as JSON (the fields of `jointfit estimate --json`).');
}
function exportCsv() {
  download(`${stem()}-jointfit.csv`, new Blob([[CSV_HEADER, ...jsonRows().map(csvRow)].join('\n') + '\n'], { type: 'text/csv' }));
  status('Saved the results as CSV (the columns of `jointfit estimate --csv`).');
}
function exportPng() {
  const url = viewer().toPNG();
  const bin = atob(url.split(',')[1]);
  const bytes = Uint8Array.from(bin, (c) => c.charCodeAt(0));
  download(`${stem()}-view.png`, new Blob([bytes], { type: 'image/png' }));
  status('Saved a PNG of the 3D view.');
}
async function exportReport() {
  const a = store.analysis;
  const text = textReport(a, { file: store.recording.fileName, reference: store.asked.reference, moving: store.asked.moving, frames: store.asked.frames });
  $('report').hidden = false;
  $('report').textContent = text;
  let copied = false;
  try { await navigator.clipboard.writeText(text); copied = true; } catch { /* no clipboard on this page: the text is shown below */ }
  download(`${stem()}-report.txt`, new Blob([text], { type: 'text/plain' }));
  status(copied ? 'Report copied to the clipboard and saved as a text file.' : 'Report saved as a text file and shown below the table.');
}

// ---- wiring -------------------------------------------------------------------------------

store.on('trialLoaded', () => {
  const rec = store.recording;
  togglePlay(false);
  renderSummary();
  viewer().setTrial(rec.trial, $('up-axis').value, rec.format);
  showUp();
  $('frame-slider').max = String(rec.trial.frames - 1);
  $('frames').value = '';
  $('report').hidden = true;
  ui.plots.empty();
  drawMethods();
  renderResults();
  showFrame();
});
function showUp() {
  if (ui.viewer?.up) $('up-axis').options[0].text = `auto (${ui.viewer.up.replace('-', '−').toUpperCase()})`;
}

store.on('segmentsChanged', () => {
  $('reference').value = store.segments.reference.join(',');
  $('moving').value = store.segments.moving.join(',');
  renderMarkerList();
  if (store.recording) { ui.viewer.setRoles(indices(store.segments.reference), indices(store.segments.moving)); showUp(); }
  if (store.analysis) renderResults();
});
store.on('rangeChanged', () => {
  $('frames').value = store.range ? `${store.range[0]}-${store.range[1]}` : '';
  ui.plots.setRange(store.range);
});
store.on('resultReady', () => { $('report').hidden = true; drawMethods(); renderResults(); showPlots(); });
store.on('frameChanged', showFrame);

function init() {
  // The core starts loading in its worker first; the 3D view (WebGL context, three.js scene) is
  // made after the first paint, or at once if a trial arrives before then.
  core.call('ping').then((r) => {
    if (r.ok) status('Ready. Drop a trial on the page, choose a file, or try the example.');
    else status(`The WebAssembly core failed to load: ${r.error.message} [${r.error.code}]`, 'error');
  });
  requestAnimationFrame(() => setTimeout(viewer, 0));
  ui.plots = new Plots($('plot-angle'), $('plot-residual'), {
    onFrame: (f) => store.setFrame(f - store.recording.trial.firstFrame),
    onRange: (r) => { store.setRange(r); status(`Frames ${r[0]}–${r[1]} chosen; press Estimate to use only them.`); },
  });
  $('single-methods').innerHTML = ALL_METHODS.map((m) => `<option value="${m}">${esc(METHOD_NAMES[m])}${AXIS_METHODS.includes(m) ? '' : ' (centre)'}</option>`).join('');

  $('file').addEventListener('change', (e) => { const f = e.target.files[0]; e.target.value = ''; if (f) loadFile(f); });
  $('example').addEventListener('click', loadExample);
  $('run').addEventListener('click', estimate);
  $('swap').addEventListener('click', () => store.setSegments(store.segments.moving, store.segments.reference));
  for (const id of ['reference', 'moving']) $(id).addEventListener('change', () => store.setSegments(split($('reference').value), split($('moving').value)));
  $('frames').addEventListener('change', () => {
    const m = /^\s*(\d+)\s*-\s*(\d+)\s*$/.exec($('frames').value);
    store.range = m ? [Number(m[1]), Number(m[2])] : null;
    ui.plots.setRange(store.range);
  });
  const fromEvents = () => {
    const a = $('event-from').value, b = $('event-to').value;
    if (a === '' || b === '') return;
    const r = [Math.min(+a, +b), Math.max(+a, +b)];
    if (r[0] === r[1]) return status('Choose two different events.', 'error');
    store.setRange(r);
    status(`Frames ${r[0]}–${r[1]} (between the events) chosen; press Estimate.`);
  };
  $('event-from').addEventListener('change', fromEvents);
  $('event-to').addEventListener('change', fromEvents);
  $('marker-list').addEventListener('click', (e) => {
    const b = e.target.closest('[data-m]');
    if (b) toggleMarker(Number(b.dataset.m), e.shiftKey);
  });
  $('clusters').addEventListener('click', (e) => {
    const b = e.target.closest('[data-cluster]');
    if (!b || !store.suggestion) return;
    const labels = store.suggestion.clusters[Number(b.dataset.cluster)].labels;
    const seg = { ...store.segments };
    const other = b.dataset.role === 'reference' ? 'moving' : 'reference';
    seg[b.dataset.role] = labels;
    seg[other] = seg[other].filter((l) => !labels.includes(l));
    store.setSegments(seg.reference, seg.moving);
  });
  $('results').addEventListener('click', (e) => {
    const b = e.target.closest('#drop-non-rigid');
    if (!b) return;
    const labels = JSON.parse(b.dataset.labels);
    store.setSegments(store.segments.reference.filter((l) => !labels.includes(l)), store.segments.moving.filter((l) => !labels.includes(l)));
    status(`Dropped ${labels.join(', ')} from the segments; re-estimating…`);
    estimate();
  });
  $('results').addEventListener('change', (e) => {
    const m = e.target.dataset?.show;
    if (!m) return;
    if (e.target.checked) ui.hidden.delete(m); else ui.hidden.add(m);
    drawMethods();
  });
  $('results').addEventListener('click', (e) => {
    const row = e.target.closest('tr[data-method]');
    if (!row || e.target.matches('input') || row.classList.contains('failed')) return;
    ui.highlight = row.dataset.method;
    document.querySelectorAll('#results-table tr.highlight').forEach((r) => r.classList.remove('highlight'));
    row.classList.add('highlight');
    drawMethods();
  });
  $('frame-slider').addEventListener('input', (e) => store.setFrame(Number(e.target.value)));
  $('play').addEventListener('click', () => togglePlay());
  $('up-axis').addEventListener('change', () => viewer().setUp($('up-axis').value));
  $('show-labels').addEventListener('change', (e) => viewer().setLabelsVisible(e.target.checked));
  $('show-others').addEventListener('change', (e) => viewer().setOthersVisible(e.target.checked));
  document.querySelectorAll('#viewer-tools [data-view]').forEach((b) => b.addEventListener('click', () => viewer().view(b.dataset.view)));
  $('export-json').addEventListener('click', exportJson);
  $('export-csv').addEventListener('click', exportCsv);
  $('export-png').addEventListener('click', exportPng);
  $('export-report').addEventListener('click', exportReport);
  window.addEventListener('keydown', (e) => {
    if (e.target.closest('input, select, textarea, button') || $('analyse').hidden) return;
    if (e.key === ' ') { e.preventDefault(); togglePlay(); }
    if (e.key === 'ArrowRight') store.setFrame(store.frame + 1);
    if (e.key === 'ArrowLeft') store.setFrame(store.frame - 1);
  });
  // Drop anywhere on the page.
  let depth = 0;
  window.addEventListener('dragenter', (e) => { e.preventDefault(); depth++; document.body.classList.add('dragging'); });
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('dragleave', () => { if (--depth <= 0) { depth = 0; document.body.classList.remove('dragging'); } });
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    depth = 0;
    document.body.classList.remove('dragging');
    const file = e.dataTransfer?.files?.[0];
    if (file) loadFile(file);
  });
  // Modes: the teaching mode is built the first time it is opened.
  let teaching = null;
  document.querySelectorAll('#modes [data-mode]').forEach((b) => b.addEventListener('click', async () => {
    const teach = b.dataset.mode === 'teach';
    document.querySelectorAll('#modes [data-mode]').forEach((x) => x.setAttribute('aria-selected', String(x === b)));
    $('analyse').hidden = teach;
    $('teach').hidden = !teach;
    togglePlay(false);
    if (teach && !teaching) {
      teaching = import('../teach/teach.js').then((m) => m.mountTeaching($('teach'), { core }))
        .catch((err) => { teaching = null; status(`Teaching mode failed to start: ${err.message}`, 'error'); });
    }
    if (!teach) ui.viewer?.resize();
  }));
}

init();
// For the end-to-end tests and the curious: the store and the viewer.
window.jointfit = { store, get viewer() { return viewer(); }, core };
