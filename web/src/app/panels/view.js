// The stage: the 3D view (made on first use), its legend, the two time plots, playback and the
// frame scrubber. Frame and range changes go through the store; this panel redraws on its events.
import { $, esc, fx } from '../dom.js';
import { status } from '../status.js';
import { Plots } from '../plots.js';
import { Viewer } from '../../viewer/viewer.js';
import { METHOD_NAMES, METHOD_COLOURS } from '../../lib/results.js';
import { placedByLandmarks } from '../../lib/placement.js';

export function mountView(app) {
  const { store } = app;
  const ui = { viewer: null, plots: null, playing: false };

  function indices(labels) {
    const all = store.recording.trial.labels;
    return labels.map((l) => all.indexOf(l)).filter((i) => i >= 0);
  }

  /** The 3D view, made on first use. */
  function viewer() {
    if (ui.viewer) return ui.viewer;
    ui.viewer = new Viewer($('viewer'));
    ui.viewer.onMarkerClick = (m, e) => app.toggleMarker(m, e.shiftKey);
    ui.viewer.onMarkerHover = (m) => {
      if (m < 0 || !store.recording) { $('viewer').title = ''; return; }
      const l = store.recording.trial.labels[m];
      $('viewer').title = `${l} — click to add to / remove from the ${app.assignRole()} segment`;
    };
    return ui.viewer;
  }

  function drawMethods() {
    const a = store.analysis;
    if (!ui.viewer) return;
    if (!a) { ui.viewer.setMethods([]); ui.viewer.setPoses(null, null); $('legend').innerHTML = ''; return; }
    ui.viewer.setPoses(a.poses.reference.transforms, a.poses.moving.transforms);
    const shown = a.results.filter((x) => x.status === 'ok' && !store.hidden.has(x.method));
    ui.viewer.setMethods(shown.map((x) => ({
      method: x.method, colour: METHOD_COLOURS[x.method],
      axis: x.axis ? { point: Array.from(x.axis.reference.point), direction: Array.from(x.axis.reference.direction), fixed: placedByLandmarks(x) } : null,
      centre: x.centre ? Array.from(x.centre.reference) : null,
      cone: x.bootstrap?.coneHalfAngleDeg, spreadMm: x.bootstrap?.pointSpreadMm,
    })), store.highlight);
    $('legend').innerHTML = shown.map((x) => `<div><span class="swatch" style="background:${METHOD_COLOURS[x.method]}"></span>${esc(METHOD_NAMES[x.method])}${x.method === store.highlight && x.bootstrap ? ' <small>(cone: 95% bootstrap)</small>' : ''}</div>`).join('') +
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

  function showUp() {
    if (ui.viewer?.up) $('up-axis').options[0].text = `auto (${ui.viewer.up.replace('-', '−').toUpperCase()})`;
  }

  ui.plots = new Plots($('plot-angle'), $('plot-residual'), {
    onFrame: (f) => store.setFrame(f - store.recording.trial.firstFrame),
    onRange: (r) => { store.setRange(r); status(`Frames ${r[0]}–${r[1]} chosen; press Estimate to use only them.`); },
  });
  store.on('trialLoaded', () => {
    const rec = store.recording;
    togglePlay(false);
    viewer().setTrial(rec.trial, $('up-axis').value, rec.format);
    showUp();
    $('frame-slider').max = String(rec.trial.frames - 1);
    ui.plots.empty();
    drawMethods();
    showFrame();
  });
  store.on('segmentsChanged', () => {
    if (store.recording) { ui.viewer.setRoles(indices(store.segments.reference), indices(store.segments.moving)); showUp(); }
  });
  store.on('rangeChanged', () => ui.plots.setRange(store.range));
  store.on('resultReady', () => { drawMethods(); showPlots(); });
  store.on('highlightChanged', drawMethods);
  store.on('methodsShownChanged', drawMethods);
  store.on('frameChanged', showFrame);

  $('frame-slider').addEventListener('input', (e) => store.setFrame(Number(e.target.value)));
  $('play').addEventListener('click', () => togglePlay());
  $('up-axis').addEventListener('change', () => viewer().setUp($('up-axis').value));
  $('show-labels').addEventListener('change', (e) => viewer().setLabelsVisible(e.target.checked));
  $('show-others').addEventListener('change', (e) => viewer().setOthersVisible(e.target.checked));
  document.querySelectorAll('#viewer-tools [data-view]').forEach((b) => b.addEventListener('click', () => viewer().view(b.dataset.view)));
  window.addEventListener('keydown', (e) => {
    if (e.target.closest('input, select, textarea, button') || $('analyse').hidden) return;
    if (e.key === ' ') { e.preventDefault(); togglePlay(); }
    if (e.key === 'ArrowRight') store.setFrame(store.frame + 1);
    if (e.key === 'ArrowLeft') store.setFrame(store.frame - 1);
  });
  // The 3D view (WebGL context, three.js scene) is made after the first paint, or at once if a
  // trial arrives before then.
  requestAnimationFrame(() => setTimeout(viewer, 0));
  return { viewer, togglePlay, get existing() { return ui.viewer; }, get plots() { return ui.plots; } };
}
