// Panel 3, "Estimate": method, frame range (typed, from two events, or brushed on the angle plot:
// all through store.setRange), bootstrap and expected-error settings, and the call to the core.
import { $, esc, fx, split, parseFrameRange } from '../dom.js';
import { status, progress } from '../status.js';
import { ALL_METHODS, AXIS_METHODS, METHOD_NAMES } from '../../lib/results.js';
import LIMITS from '../../generated/limits.json' with { type: 'json' };
import { defaultOf, valuesOf } from '../../lib/schema.js';

/** " Right knee (side from the labels); axis points to the subject's right, centre by RLFE, RMFE." */
function anatomyNote(x) {
  if (!x) return '';
  const what = [x.side, x.joint].filter(Boolean).join(' ');
  const parts = what ? [`${what[0].toUpperCase()}${what.slice(1)}${x.sideSource ? ` (side from the ${x.sideSource === 'file-name' ? 'file name' : x.sideSource})` : ''}`] : [];
  if (x.directionConvention === 'subject-right') parts.push("axis points to the subject's right");
  else if (x.directionConvention) parts.push(`axis signed by its largest component (${x.directionNote})`);
  if (x.centreLandmarks?.length) parts.push(`centre by ${x.centreLandmarks.join(', ')}`);
  return parts.length ? ` ${parts.join('; ')}.` : '';
}

/** Trials longer than this get their answer before its bootstrap and expected error (the core's
 *  kLongTrialFrames, above which its simulated trials also report their count). */
export const STAGED_FRAMES = LIMITS.longTrialFrames;

export function mountEstimate(app) {
  const { store, core } = app;
  const state = { token: 0 };
  // The choices the core names (schema.json), in its order: the side and the joint after the
  // markup's "automatic", the artefact prior's levels with the core's default selected.
  for (const [id, key] of [['side-choice', 'side'], ['joint-choice', 'joint']]) {
    const select = $(id);
    if (select && select.options.length <= 1) for (const v of valuesOf('analyse', key)) select.append(new Option(v, v));
  }
  const artefact = $('artefact-prior');
  if (artefact && !artefact.options.length) {
    const level = defaultOf('estimate', 'artefactPrior');
    for (const v of valuesOf('estimate', 'artefactPrior')) artefact.append(new Option(v, v, v === level, v === level));
  }

  async function estimate() {
    const rec = store.recording;
    if (!rec) return status('Load a trial first (or try the example).', 'error');
    const reference = split($('reference').value), moving = split($('moving').value);
    const frames = $('frames').value.trim() || undefined;
    // Without the anatomical prior, the fused default gives way to its functional method.
    const prior = $('prior').checked ? undefined : 'none';
    const method = prior && $('method').value === 'fused' ? (store.suggestion?.functionalMethod ?? 'auto') : $('method').value;
    const request = { reference, moving, method, frames, fileName: rec.fileName, bootstrap: Math.max(0, Math.min(2000, Number($('bootstrap').value) || 0)),
      accuracy: Math.max(0, Math.min(1000, Math.round(Number($('accuracy').value) || 0))),
      artefactPrior: $('artefact-prior')?.value || defaultOf('estimate', 'artefactPrior'), perFrame: true };
    // The user's side, joint and landmarks (panel 2), else the core reads them from the labels.
    if (prior) request.prior = prior;
    if ($('side-choice').value) request.side = $('side-choice').value;
    if ($('joint-choice').value) request.joint = $('joint-choice').value;
    const landmarks = split($('landmarks').value);
    if (landmarks.length) request.landmarks = landmarks;
    const token = ++state.token;
    $('run').disabled = true;
    progress($('estimate-progress'), 0, 0);
    status('Estimating…');
    // On a long trial the bootstrap and the expected error take far longer than the answer (about
    // a minute at 100 000 frames): the answer is drawn first, its quality figures marked as being
    // computed, and the whole result replaces it when they are done.
    if (rec.trial.frames > STAGED_FRAMES && (request.bootstrap > 0 || request.accuracy > 0)) {
      const first = await core.call('estimate', { trial: store.coreTrial(), request: { ...request, bootstrap: 0, accuracy: 0 } });
      if (token !== state.token) return;
      if (first.ok) {
        store.setAnalysis(first.value, { ...request, file: rec.fileName, pending: true });
        store.setHighlight(first.value.results.find((x) => x.status === 'ok')?.method ?? null);
        store.setFrame(first.value.atFrame - rec.trial.firstFrame);
        status('Estimating: the answer is drawn; now its bootstrap and expected error…');
      }
    }
    const r = await core.call('estimate', { trial: store.coreTrial(), request }, {
      onProgress: (done, total, stage) => {
        if (token !== state.token) return;
        progress($('estimate-progress'), done, total);
        status(`Estimating: ${METHOD_NAMES[stage] ?? String(stage).replace(/^[\w-]+/, (m) => METHOD_NAMES[m] ?? m)} (${done + 1} of ${total})…`);
      },
    });
    if (token !== state.token) return;
    $('run').disabled = false;
    $('estimate-progress').hidden = true;
    if (!r.ok) {
      // The staged answer, if any, stays shown without the figures that could not be computed.
      if (store.asked?.pending) store.setAnalysis(store.analysis, { ...store.asked, pending: false });
      return status(`${r.error.message} [${r.error.code}]${store.analysis ? ' — the previous result is still shown.' : ''}`, 'error');
    }
    store.setAnalysis(r.value, { ...request, file: rec.fileName });
    store.setHighlight(r.value.results.find((x) => x.status === 'ok')?.method ?? null);
    store.setFrame(r.value.atFrame - rec.trial.firstFrame);
    const ok = r.value.results.filter((x) => x.status === 'ok');
    const failed = r.value.results.length - ok.length;
    status(`Done: ${ok.length} of ${r.value.results.length} methods gave an answer${failed ? ` (${failed} could not: see the table)` : ''}. ` +
      `RoM ${fx(r.value.motion.romDeg, 0)}°, ${r.value.framesUsed} frames used.` + anatomyNote(ok[0]), failed && !ok.length ? 'error' : 'info');
  }

  $('single-methods').innerHTML = ALL_METHODS.map((m) => `<option value="${m}">${esc(METHOD_NAMES[m])}${AXIS_METHODS.includes(m) ? '' : ' (centre)'}</option>`).join('');
  $('run').addEventListener('click', estimate);
  $('method').addEventListener('change', () => { app.methodChosen = true; });
  $('frames').addEventListener('change', () => store.setRange(parseFrameRange($('frames').value)));
  store.on('rangeChanged', () => {
    // Typed text that is not a range stays as typed (the estimate names the mistake).
    if (JSON.stringify(parseFrameRange($('frames').value)) !== JSON.stringify(store.range)) $('frames').value = store.range ? `${store.range[0]}-${store.range[1]}` : '';
  });
  store.on('trialLoaded', () => { $('frames').value = ''; });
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
  return { estimate };
}
