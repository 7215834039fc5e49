// Panel 4, "Results": one row per method (lab point and direction at the frame shown, both local
// frames, comparison with the first axis, quality figures), the non-rigid marker box, and the
// hinge-or-ball reading. Row clicks and ticks change the store's highlight and hidden methods.
import { $, esc, fx, v3 } from '../dom.js';
import { status } from '../status.js';
import { labAt } from '../../lib/placement.js';
import { METHOD_NAMES, METHOD_COLOURS, axisAngleDeg, lineDistanceMm, resultDistanceMm, hingeReading, describeFusion } from '../../lib/results.js';

export const ACCURACY_WORDING = "simulated from this trial's own motion and noise, plus skin artefact that follows the joint angle, which the data cannot show: a literature prior scaled from the artefact the trial shows (its level is set beside the number of simulated trials)";

/** The verdict as a coloured word, its reasons in the tooltip and below it (core: analysis.h resultQuality). */
export function verdictCell(q) {
  if (!q) return '<td class="muted">–</td>';
  const reasons = Array.from(q.reasons ?? []);
  return `<td class="verdict verdict-${esc(q.verdict)}" title="${esc([...reasons, q.advice].filter(Boolean).join('\n'))}"><b>${esc(q.verdict)}</b>` +
    (q.verdict !== 'good' && q.advice ? `<br><small>${esc(q.advice)}</small>` : '') + '</td>';
}

export function mountResults(app) {
  const { store } = app;


  /** The results table's "expected error" cell: 95th percentiles (medians in the tooltip). */
  function accuracyCell(x) {
    const a = x.accuracy;
    const text = a.eq3Mm ? `${fx(a.angleDeg.p95, 2)}°, ${fx(a.eq3Mm.p95, 1)} mm` : `${fx(a.centreMm.p95, 1)} mm`;
    const prior = a.artefactPrior && a.artefactPrior !== 'none' && (a.priorEq3Mm || a.priorCentreMm)
      ? `; from artefact the data cannot show (literature prior, ${a.artefactPrior}): ${fx((a.priorEq3Mm ?? a.priorCentreMm).p95, 1)} mm` : '';
    const tip = `${a.trials} simulated trials${a.failed ? `, ${a.failed} failed` : ''}; median ` +
      (a.eq3Mm ? `${fx(a.angleDeg.median, 2)}°, ${fx(a.eq3Mm.median, 1)} mm` : `${fx(a.centreMm.median, 1)} mm`) + `${prior}. ${ACCURACY_WORDING}`;
    return `<td class="expected-error" title="${esc(tip)}">${text}${a.failed ? ` <small>(${a.failed} failed)</small>` : ''}</td>`;
  }

  function renderResults() {
    const a = store.analysis;
    const rec = store.recording;
    if (!a) { $('results').innerHTML = '<p class="hint">Load a trial and press Estimate.</p>'; return; }
    const i = store.frame, fileFrame = i + rec.trial.firstFrame;
    const baseline = a.results.find((x) => x.status === 'ok' && x.kind === 'axis') ?? a.results.find((x) => x.status === 'ok');
    const stale = JSON.stringify([store.segments.reference, store.segments.moving]) !== JSON.stringify([store.asked.reference, store.asked.moving]);
    const rows = a.results.map((x) => {
      const colour = METHOD_COLOURS[x.method];
      const name = `<label class="swatch-cell"><input type="checkbox" data-show="${x.method}" ${store.hidden.has(x.method) ? '' : 'checked'}>` +
        `<span class="swatch" style="background:${colour}"></span>${esc(METHOD_NAMES[x.method] ?? x.method)}</label>`;
      if (x.status !== 'ok') return `<tr data-method="${x.method}" class="failed"><td>${name}</td><td colspan="12" class="bad">could not estimate: ${esc(x.message)} <small>[${esc(x.status)}]</small></td></tr>`;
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
      // A staged answer (a long trial, estimate.js): its bootstrap and expected error are still running.
      const pending = (n) => (store.asked?.pending && n > 0 ? '<td class="muted pending">computing…</td>' : '<td class="muted">–</td>');
      const bs = x.bootstrap ? `<td>${x.axis ? `${fx(x.bootstrap.coneHalfAngleDeg, 2)}°, ` : ''}${fx(x.bootstrap.pointSpreadMm, 1)} mm${x.bootstrap.failed ? ` <small>(${x.bootstrap.failed} failed)</small>` : ''}</td>` : pending(store.asked?.bootstrap);
      const acc = x.accuracy ? accuracyCell(x) : pending(store.asked?.accuracy);
      const warnings = x.warnings.length ? `<tr class="warn-row" data-warnings-of="${x.method}"><td></td><td colspan="12">⚠ ${x.warnings.map(esc).join('<br>⚠ ')}</td></tr>` : '';
      // The fused method: its functional and anatomical parts and their weights.
      const parts = x.fusion ? `<tr class="fusion-row" data-fusion-of="${x.method}"><td></td><td colspan="12">${esc(describeFusion(x.fusion))}</td></tr>` : '';
      return `<tr data-method="${x.method}" class="${x.method === store.highlight ? 'highlight' : ''}${warnings ? ' has-warnings' : ''}"><td>${name}</td>${labCells}${local}${vs}<td>${fx(x.romDeg, 1)}°</td><td>${x.framesUsed}</td>` +
        `<td>${fx(x.residualRmsMm, 2)}</td>${sv}${bs}${acc}${verdictCell(x.quality)}</tr>${parts}${warnings}`;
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
        <th rowspan="2" title="smallest over second-smallest singular value (SARA/ATT): small = a hinge">σ6/σ5</th><th rowspan="2" title="resampling blocks of frames: the precision of this answer">95% bootstrap</th><th rowspan="2" title="${esc(ACCURACY_WORDING)}">expected error (95%)</th><th rowspan="2" title="good: expected error up to 10 mm and 5°; fair: up to 20 mm and 10°; poor beyond, or a blocking finding (the reasons are in the tooltip)">verdict</th></tr>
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

  store.on('trialLoaded', renderResults);
  store.on('resultReady', renderResults);
  store.on('segmentsChanged', () => { if (store.analysis) renderResults(); });
  store.on('frameChanged', updateResultsFrame);
  store.on('highlightChanged', () => {
    document.querySelectorAll('#results-table tr[data-method]').forEach((r) => r.classList.toggle('highlight', r.dataset.method === store.highlight));
  });
  $('results').addEventListener('click', (e) => {
    const b = e.target.closest('#drop-non-rigid');
    if (!b) return;
    const labels = JSON.parse(b.dataset.labels);
    store.setSegments(store.segments.reference.filter((l) => !labels.includes(l)), store.segments.moving.filter((l) => !labels.includes(l)));
    status(`Dropped ${labels.join(', ')} from the segments; re-estimating…`);
    app.estimate();
  });
  $('results').addEventListener('change', (e) => {
    const m = e.target.dataset?.show;
    if (m) store.setMethodShown(m, e.target.checked);
  });
  $('results').addEventListener('click', (e) => {
    const row = e.target.closest('tr[data-method]');
    if (!row || e.target.matches('input') || row.classList.contains('failed')) return;
    store.setHighlight(row.dataset.method);
  });
}
