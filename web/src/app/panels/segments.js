// Panel 2, "Segments": the reference and moving marker lists, the marker chips grouped by subject,
// the rigid clusters the core found, and click-to-assign (also from the 3D view).
import { $, esc, fx, split } from '../dom.js';
import { status } from '../status.js';

export function mountSegments(app) {
  const { store } = app;

  function subjectOf(label) {
    const i = label.indexOf(':');
    return i > 0 ? label.slice(0, i) : '';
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

  store.on('trialLoaded', renderMarkerList);
  store.on('segmentsChanged', () => {
    $('reference').value = store.segments.reference.join(',');
    $('moving').value = store.segments.moving.join(',');
    renderMarkerList();
  });
  $('swap').addEventListener('click', () => store.setSegments(store.segments.moving, store.segments.reference));
  for (const id of ['reference', 'moving']) $(id).addEventListener('change', () => store.setSegments(split($('reference').value), split($('moving').value)));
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
  return { toggleMarker, assignRole: () => document.querySelector('input[name=assign]:checked').value };
}
