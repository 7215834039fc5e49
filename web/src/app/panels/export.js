// The exports of one trial: JSON and CSV (the fields of `jointfit estimate --json / --csv`), a PNG
// of the view, the text report, and the trial with the result as virtual markers (the original
// C3D written back unchanged plus the markers, or TRC), like `jointfit export`.
import { $, download } from '../dom.js';
import { status } from '../status.js';
import { jsonResult, csvRow, CSV_HEADER, textReport } from '../../lib/results.js';
import { trialIdentity, virtualJoint } from '../../lib/session.js';

export function mountExport(app) {
  const { store, core } = app;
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
    const url = app.viewer().toPNG();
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

  /** The highlighted result (else the first that succeeded) as virtual markers in this trial. */
  async function exportVirtual(format) {
    const a = store.analysis, rec = store.recording;
    const x = a.results.find((r) => r.method === store.highlight && r.status === 'ok') ?? a.results.find((r) => r.status === 'ok');
    if (!x) return status('No method gave an answer: nothing to write as virtual markers.', 'error');
    let original = rec.bytes ? rec.bytes.slice(0) : null;
    if (!original && rec.file) original = await rec.file.arrayBuffer().catch(() => null);  // load.js: the file, read again
    if (!original) return status('The original file bytes are not available; load the file again.', 'error');
    const named = await core.call('identityFromFileName', { fileName: rec.fileName });
    const identity = trialIdentity(named.ok ? named.value : null, x, store.suggestion);
    const joint = virtualJoint(x, a.poses, rec.trial.labels, identity, { movingCopy: $('moving-copy')?.checked });
    const r = await core.call('writeVirtualMarkers', { bytes: original, fileName: rec.fileName, joints: [joint], format });
    if (!r.ok) return status(`Could not write the virtual markers: ${r.error.message} [${r.error.code}]`, 'error');
    const missing = Array.from(r.value.missingFrames).reduce((s, n) => Math.max(s, n), 0);
    download(`${stem()}-virtual.${format}`, new Blob([r.value.bytes], { type: 'application/octet-stream' }));
    status(`Saved ${stem()}-virtual.${format}: the trial with ${r.value.labels.join(', ')} (${x.method}` +
      `${identity.side ? `, ${identity.side}` : ', side unknown'})${missing ? `; ${missing} frames without a reference pose are marked missing` : ''}.`);
  }

  const enable = () => {
    const has = Boolean(store.analysis);
    for (const id of ['export-json', 'export-csv', 'export-report']) $(id).disabled = !has;
    const ok = has && store.analysis.results.some((r) => r.status === 'ok');
    $('export-c3d').disabled = !ok || store.recording?.format !== 'c3d';
    $('export-trc').disabled = !ok;
    $('export-png').disabled = !store.recording;
  };
  store.on('trialLoaded', () => { $('report').hidden = true; enable(); });
  store.on('resultReady', () => { $('report').hidden = true; enable(); });
  $('export-json').addEventListener('click', exportJson);
  $('export-csv').addEventListener('click', exportCsv);
  $('export-png').addEventListener('click', exportPng);
  $('export-report').addEventListener('click', exportReport);
  $('export-c3d').addEventListener('click', () => exportVirtual('c3d'));
  $('export-trc').addEventListener('click', () => exportVirtual('trc'));
}
