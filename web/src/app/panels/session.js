// The session view: several files dropped or chosen together (e.g. the four functional trials of
// both hips and knees and a static trial). Each trial is recognised, given its suggested segments
// and its joint's default method, and estimated in the core worker (lib/session.js, the same code
// as `jointfit session`); one table, one row per joint, one report, one export (JSON, CSV, and the
// static trial with every joint's virtual markers). "open" shows a trial in the single-trial view.
import { $, esc, download, split } from '../dom.js';
import { status, busy, progress } from '../status.js';
import { METHOD_NAMES } from '../../lib/results.js';
import { runSession, sessionReport, sessionCsvRow, SESSION_CSV_HEADER } from '../../lib/session.js';
import { verdictCell } from './results.js';
import { defaultOf } from '../../lib/schema.js';

const v = (a, d) => (a ? `(${a.map((x) => (x == null ? '–' : x.toFixed(d))).join(', ')})` : '–');

export function mountSession(app) {
  const { store, core } = app;
  // The library's calls, answered by the worker.
  const api = {
    readTrial: (bytes, fileName) => core.call('readTrial', { bytes: bytes.buffer, fileName }, { transfer: true }),
    detectSegments: (trial, options) => core.call('detectSegments', { trial, options }),
    estimate: (trial, request) => core.call('estimate', { trial, request }),
    writeVirtualMarkers: (bytes, fileName, joints, format) => core.call('writeVirtualMarkers', { bytes, fileName, joints, format }),
    identityFromFileName: (fileName) => core.call('identityFromFileName', { fileName }),
    virtualLabels: (query) => core.call('virtualLabels', { query }),
    checkHipCentres: (bytes, fileName, right, left) => core.call('checkHipCentres', { bytes, fileName, right, left }),
  };

  const readBytes = (file) => file.arrayBuffer().then((b) => new Uint8Array(b));

  // The session's files (kept to re-estimate with the user's corrections) and those corrections:
  // { [file name]: { reference, moving, landmarks } } (lib/session.js runSession's overrides).
  const state = { inputs: null, overrides: {} };

  async function openSession(fileList) {
    const files = [...fileList];
    status(`Session: reading ${files.length} files…`);
    busy(true);
    let inputs;
    try {
      inputs = await Promise.all(files.map(async (f) => ({ name: f.name, bytes: await readBytes(f) })));
    } catch (e) {
      busy(false);
      return status(`Session: could not read the files: ${e.message}`, 'error');
    }
    state.inputs = inputs;
    state.overrides = {};
    return run();
  }

  async function run() {
    const inputs = state.inputs;
    const t0 = performance.now();
    busy(true);
    store.setSession({ files: inputs.map((f) => f.name), result: null, running: true });
    const accuracy = Math.max(0, Math.min(1000, Math.round(Number($('accuracy').value) || 0)));
    const result = await runSession(api, inputs, {
      accuracy, artefactPrior: $('artefact-prior')?.value || defaultOf('estimate', 'artefactPrior'), bootstrap: 0, movingCopy: $('moving-copy')?.checked, overrides: state.overrides,
      onProgress: (done, total, text) => { progress($('session-progress'), done, total); status(`Session: ${text} (${Math.min(done + 1, total)} of ${total})…`); },
    });
    busy(false);
    $('session-progress').hidden = true;
    result.seconds = (performance.now() - t0) / 1000;
    store.setSession({ files: inputs.map((f) => f.name), result, running: false });
    const ok = result.rows.filter((r) => r.status === 'ok').length;
    const hipWarnings = result.static?.hips?.warnings ?? [];
    status(`Session: ${ok} of ${result.rows.length} joints estimated in ${result.seconds.toFixed(1)} s` +
      (result.static ? (result.static.error ? `; static trial: ${result.static.error}` : `; ${result.static.labels.length} virtual markers placed on ${result.static.file}`) : '; no static trial among the files') +
      (hipWarnings.length ? `; ${hipWarnings.join('; ')}` : '') + '.',
    ok && !hipWarnings.length ? 'info' : 'error');
    // The session's table and its downloads, at the top of the window.
    $('session-panel').scrollIntoView({ block: 'start' });
  }

  /** Re-estimates the session with the segments and landmarks typed into row `i`. */
  function reestimate(i) {
    const file = store.session.result.rows[i].file;
    const get = (k) => split($(`session-${k}-${i}`)?.value ?? '');
    const reference = get('ref'), moving = get('mov'), landmarks = get('lm');
    if (reference.length < 3 || moving.length < 3) return status(`${file}: each segment needs at least 3 markers`, 'error');
    state.overrides[file] = { reference, moving, ...(landmarks.length ? { landmarks } : {}) };
    status(`Session: re-estimating with the segments given for ${file}…`);
    return run();
  }

  function render() {
    const s = store.session;
    $('session-panel').hidden = !s;
    if (!s) return;
    const r = s.result;
    for (const id of ['session-json', 'session-csv', 'session-report']) $(id).disabled = !r;
    $('session-static').disabled = !r?.static?.bytes;
    if (!r) { $('session').innerHTML = `<p class="hint">Estimating ${s.files.map(esc).join(', ')}…</p>`; return; }
    // Each trial's segments and landmarks, editable, and a button to re-estimate with them.
    const edit = (row, i) => {
      const lm = r.trials[i].request?.landmarks ?? [];
      return `<details class="session-edit"><summary>change the segments</summary>` +
        `<label>reference <input id="session-ref-${i}" value="${esc(row.reference.join(','))}" spellcheck="false"></label> ` +
        `<label>moving <input id="session-mov-${i}" value="${esc(row.moving.join(','))}" spellcheck="false"></label> ` +
        `<label>landmarks <input id="session-lm-${i}" value="${esc(lm.join(','))}" size="10" spellcheck="false"></label> ` +
        `<button type="button" data-reestimate="${i}">re-estimate</button></details>`;
    };
    const rows = r.rows.map((row, i) => {
      const open = r.trials[i].recording ? `<button type="button" data-open="${i}">open</button>` : '';
      const who = `<td>${esc(row.side ?? '–')}</td><td>${esc(row.joint ?? '–')}</td><td>${esc(row.file)}</td>`;
      if (row.status !== 'ok') return `<tr class="failed" data-file="${esc(row.file)}" data-side="${esc(row.side ?? '')}" data-joint="${esc(row.joint ?? '')}">${who}<td>${esc(METHOD_NAMES[row.method] ?? row.method ?? '–')}</td><td colspan="4" class="bad">${esc(row.message)}${r.trials[i].recording ? edit(row, i) : ''}</td><td>${open}</td></tr>`;
      const where = row.direction ? `axis ${v(row.point, 1)} mm, direction ${v(row.direction, 4)}` : `centre ${v(row.point, 1)} mm`;
      const warn = row.warnings.length ? `⚠ ${row.warnings.map(esc).join('<br>⚠ ')}` : '';
      return `<tr data-file="${esc(row.file)}" data-side="${esc(row.side ?? '')}" data-joint="${esc(row.joint ?? '')}">${who}<td>${esc(METHOD_NAMES[row.method] ?? row.method)}</td>` +
        `<td class="session-result">${where}<br><small>in ${esc(row.reference.join(', '))}</small>${edit(row, i)}</td><td>${esc(row.expectedError ?? '–')}</td>${verdictCell(row.quality)}<td class="warn-cell">${warn}</td><td>${open}</td></tr>`;
    });
    const st = r.static;
    $('session').innerHTML = `<div class="table-wrap"><table id="session-table"><thead><tr><th>side</th><th>joint</th><th>file</th><th>method</th>` +
      `<th>result in the parent (reference) segment</th><th>expected error</th><th>verdict</th><th>warnings</th><th></th></tr></thead><tbody>${rows.join('')}</tbody></table></div>` +
      `<p class="hint" id="session-static-note">${st ? (st.error ? `Static trial ${esc(st.file)}: ${esc(st.error)}` : `Static trial ${esc(st.file)}: ${st.labels.map(esc).join(', ')} placed from its own reference-segment poses${st.missing ? ` (${st.missing} samples without a pose, written missing)` : ''}.`)
        : 'No static trial among the files (its name should say static, anatomical or posture).'} ${r.seconds ? `Session took ${r.seconds.toFixed(1)} s.` : ''}</p>` +
      (st?.hips && !st.hips.error ? `<p class="hint" id="session-hips">Hip centres in the static trial's pelvis frame: ${esc(st.hips.rightLabel)} and ${esc(st.hips.leftLabel)} ` +
        `${st.hips.mirrorMm.toFixed(1)} mm from mirror images, ${st.hips.rightFromPredictionMm.toFixed(1)} and ${st.hips.leftFromPredictionMm.toFixed(1)} mm from the Harrington et al. 2007 prediction.` +
        `${st.hips.warnings.map((w) => `<br><span class="bad">⚠ ${esc(w)}</span>`).join('')}</p>` : '');
  }

  /** Shows one trial of the session in the single-trial view, with its estimate. */
  function openTrial(i) {
    const t = store.session.result.trials[i];
    const rec = t.recording;
    rec.bytes = t.bytes;
    store.setRecording(rec, t.suggestion);
    if (t.request) store.setSegments(t.request.reference, t.request.moving);
    if (t.analysis) {
      $('method').value = t.request.method;
      store.setAnalysis(t.analysis, { ...t.request, file: t.file });
      store.setHighlight(t.result?.method ?? null);
      store.setFrame(t.analysis.atFrame - rec.trial.firstFrame);
    }
    status(`${t.file} from the session, shown in the single-trial view.`);
    $('stage').scrollIntoView({ block: 'start' });
  }

  const stem = () => 'jointfit-session';
  store.on('sessionChanged', render);
  $('session').addEventListener('click', (e) => {
    const b = e.target.closest('[data-open]');
    if (b) openTrial(Number(b.dataset.open));
    const again = e.target.closest('[data-reestimate]');
    if (again) reestimate(Number(again.dataset.reestimate));
  });
  $('session-json').addEventListener('click', () => {
    const r = store.session.result;
    download(`${stem()}.json`, new Blob([JSON.stringify({ rows: r.rows, static: r.static ? { file: r.static.file, labels: r.static.labels ?? [], error: r.static.error } : null }, null, 1) + '\n'], { type: 'application/json' }));
  });
  $('session-csv').addEventListener('click', () => {
    download(`${stem()}.csv`, new Blob([[SESSION_CSV_HEADER, ...store.session.result.rows.map(sessionCsvRow)].join('\n') + '\n'], { type: 'text/csv' }));
  });
  $('session-report').addEventListener('click', () => {
    const text = sessionReport(store.session.result);
    $('session-report-text').hidden = false;
    $('session-report-text').textContent = text;
    download(`${stem()}-report.txt`, new Blob([text], { type: 'text/plain' }));
  });
  $('session-static').addEventListener('click', () => {
    const st = store.session.result.static;
    download(st.file.replace(/\.[^.]+$/, '') + `-virtual.${st.format}`, new Blob([st.bytes], { type: 'application/octet-stream' }));
    status(`Saved the static trial with ${st.labels.join(', ')}.`);
  });
  $('session-close').addEventListener('click', () => store.setSession(null));
  return { openSession };
}
