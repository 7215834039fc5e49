// Panel 1, "Load a trial": the file chooser, drop anywhere on the page, the example, and the
// trial summary. A loaded trial goes to the store with the core's segment suggestion.
import { $, esc, fx } from '../dom.js';
import { status, busy, progress } from '../status.js';
import { describe } from '../../lib/results.js';
import exampleCsv from '../../../../public/examples/virtual-knee.csv?raw';

export function mountLoad(app) {
  const { store, core } = app;
  const state = { loadToken: 0 };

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
    const token = ++state.loadToken;
    status(`Reading ${file.name} (${(file.size / 1e6).toFixed(1)} MB)…`);
    let buffer;
    try {
      buffer = await readWithProgress(file);
    } catch (e) {
      $('load-progress').hidden = true;
      return status(`Could not read ${file.name}: ${e.message}` + keptNote(), 'error');
    }
    if (token === state.loadToken) await loadBytes(buffer, file.name, token, file);
  }

  const keptNote = () => (store.recording ? ` — ${store.recording.fileName} is still loaded.` : '');

  async function loadBytes(buffer, name, token = ++state.loadToken, file = null) {
    progress($('load-progress'), 0, 0);
    status(`Decoding ${name}…`);
    busy(true);
    // The original bytes stay with the trial (the worker gets its own copy): the C3D export writes
    // them back unchanged with the virtual markers added. A chosen or dropped file is read again
    // then (rec.file) rather than copied now: a 200 MB copy costs the page most of a second.
    const original = file ? null : buffer.slice(0);
    const r = await core.call('openTrial', { bytes: buffer, fileName: name }, { transfer: true });
    if (token !== state.loadToken) return;
    if (!r.ok) {
      busy(false);
      $('load-progress').hidden = true;
      return status(`Could not read ${name}: ${r.error.message} [${r.error.code}]` + keptNote(), 'error');
    }
    const rec = r.value;
    rec.fileName = name;
    rec.bytes = original;
    rec.file = file;
    status(`Looking for rigid marker clusters in ${name}…`);
    const kept = { handle: rec.trial.handle, frames: rec.trial.frames, markers: rec.trial.markers, labels: rec.trial.labels, firstFrame: rec.trial.firstFrame };
    const s = await core.call('detectSegments', { trial: Number.isInteger(kept.handle) ? kept : rec.trial, options: { fileName: name } });
    busy(false);
    $('load-progress').hidden = true;
    if (token !== state.loadToken) return;
    const none = !s.ok && s.error.code === 'no-suggestion';  // clusters found, but no joint among them
    store.setRecording(rec, s.ok ? s.value : none ? { clusters: s.error.clusters, stillLabels: s.error.stillLabels ?? [] } : null);
    const sug = s.ok ? s.value : null;
    store.setSegments(sug ? sug.referenceLabels : [], sug ? sug.movingLabels : []);
    // The suggestion's landmarks and what it says of the pair; side and joint stay automatic.
    $('landmarks').value = sug?.landmarkLabels?.join(',') ?? '';
    $('segment-warnings').textContent = (sug?.warnings ?? []).join(' ');
    // The default method follows the joint (SCoRE for a hip or ball-like motion, SARA for a knee), unless the user chose one.
    if (sug?.defaultMethod && !app.methodChosen) $('method').value = sug.defaultMethod;
    if (sug) {
      status(`Loaded ${name}. Suggested segments: reference ${sug.referenceLabels.join(', ')}; moving ${sug.movingLabels.join(', ')}. Estimating…`);
      await app.estimate();
    } else {
      status(`Loaded ${name}. ${none ? `No segments suggested (${s.error.message}); ` : ''}choose the reference and moving markers (click them in the list or the view).`, none ? 'info' : 'error');
    }
  }

  function loadExample() {
    const bytes = new TextEncoder().encode(exampleCsv);
    return loadBytes(bytes.buffer, 'virtual-knee.csv (example)');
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

  store.on('trialLoaded', renderSummary);
  $('file').addEventListener('change', (e) => {
    const files = [...e.target.files];
    e.target.value = '';
    if (files.length > 1 && app.openSession) app.openSession(files);
    else if (files[0]) loadFile(files[0]);
  });
  $('example').addEventListener('click', loadExample);
  // Drop anywhere on the page: one file opens it here, several start a session.
  let depth = 0;
  window.addEventListener('dragenter', (e) => { e.preventDefault(); depth++; document.body.classList.add('dragging'); });
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('dragleave', () => { if (--depth <= 0) { depth = 0; document.body.classList.remove('dragging'); } });
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    depth = 0;
    document.body.classList.remove('dragging');
    const files = [...(e.dataTransfer?.files ?? [])];
    if (files.length > 1 && app.openSession) app.openSession(files);
    else if (files[0]) loadFile(files[0]);
  });
  return { loadFile, loadBytes };
}
