// Teaching mode, section 3: why a small range of motion needs the anatomy. The core's study of
// the fusion (analysis/fusion_study.h, worker request "fusionStudy") simulates subjects of a
// virtual knee (the paper's hinge with palpated epicondyles) or a virtual hip (a pelvis and
// Harrington's regression) at each RoM, analyses each with `fused` exactly as a recorded trial,
// and scores the functional part (SARA / SCoRE), the anatomical prediction and the fused answer
// against the known truth. The plot shows each one's median error (and quartiles) against RoM,
// filled in RoM by RoM; the table adds the prior's weight and how often the fused p95 covered
// the true error. Every sentence of "what to notice" is computed from this run's numbers.
//
// DOM state for tests: #teach-fusion[data-state] ('idle' | 'running' | 'done' | 'cancelled' |
// 'error'), data-roms (RoMs finished); each table row tr[data-rom] carries data-functional,
// data-anatomical, data-fused (medians, mm) and data-coverage.
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { el } from '../app/dom.js';
import { fusionNotice } from './fusion-notice.js';
import { defaultOf, rangeOf, checkOption } from '../lib/schema.js';

const PARTS = [
  { key: 'functionalMm', colour: '#d0342c', words: { knee: 'functional (SARA)', hip: 'functional (SCoRE)' } },
  { key: 'anatomicalMm', colour: '#2e8b57', words: { knee: 'anatomical (epicondyle line)', hip: 'anatomical (Harrington 2007)' } },
  { key: 'fusedMm', colour: '#1f5fbf', words: { knee: 'fused', hip: 'fused' } },
];
const JOINT_WORDS = { knee: 'the virtual hinge (a knee: thigh and shank, palpated epicondyles)', hip: 'a virtual hip (pelvis markers and a thigh cluster)' };
const ERROR_WORDS = { knee: 'Eq. 3 error (mm)', hip: 'centre error (mm)' };
// The core's defaults and ranges (analysis/fusion_study.h, through the schema).
const [TRIALS_MIN, TRIALS_MAX] = rangeOf('fusionStudy', 'trials');
const [, ARTEFACT_MAX] = rangeOf('fusionStudy', 'artefactMm');
const fmt = (x) => (!Number.isFinite(x) ? '–' : x >= 100 ? x.toFixed(0) : x >= 10 ? x.toFixed(1) : x.toFixed(2));

function buildSection(root) {
  const help = (text) => el('p', { class: 'teach-help', text });
  return el('section', { id: 'teach-fusion', class: 'teach-card', 'data-state': 'idle', 'data-roms': '0' },
    el('h2', { text: '3. Small motion needs the anatomy: functional, anatomical and fused' }),
    el('p', { class: 'teach-lead', text: 'Functional methods find a joint from its motion; regression equations and palpated landmarks predict it from the anatomy. With a large range of motion the motion wins; with a small one, skin artefact swamps it and the anatomy is closer. jointfit’s fused method weighs the two by their uncertainties. Here simulated subjects, with thigh skin artefact and the literature’s landmark and regression errors, are each analysed as a recorded trial would be, and all three answers are scored against the known truth.' }),
    el('div', { class: 'teach-run' },
      el('label', {}, 'joint ', el('select', { id: 'teach-fusion-joint' },
        el('option', { value: 'knee', text: 'knee: the virtual hinge', selected: true }), el('option', { value: 'hip', text: 'hip: a virtual hip' }))),
      el('label', {}, 'thigh skin artefact ', el('input', { id: 'teach-fusion-artefact', type: 'range', min: '0', max: String(Math.min(ARTEFACT_MAX, 15)), step: '0.5', value: String(defaultOf('fusionStudy', 'artefactMm')) }), ' ',
        el('output', { id: 'teach-fusion-artefact-out', text: `${defaultOf('fusionStudy', 'artefactMm').toFixed(1)} mm` })),
      el('label', {}, 'subjects per RoM ', el('input', { id: 'teach-fusion-trials', type: 'number', min: String(TRIALS_MIN), max: String(TRIALS_MAX), step: '1', value: String(defaultOf('fusionStudy', 'trials')) })),
      el('label', {}, 'seed ', el('input', { id: 'teach-fusion-seed', type: 'number', min: '0', step: '1', value: '1' })),
      el('button', { type: 'button', id: 'teach-fusion-run', class: 'primary', text: 'Run' }),
      el('button', { type: 'button', id: 'teach-fusion-cancel', disabled: true, text: 'Stop' }),
      el('progress', { id: 'teach-fusion-progress', max: '1', value: '0' }),
      el('span', { id: 'teach-fusion-status', class: 'teach-status', role: 'status', text: 'Each RoM takes a second or two per ten subjects.' })),
    help('The artefact is a slow drift of the whole thigh cluster (3-D RMS), as skin sliding over the bone; every marker also has 0.5 mm of noise. Subject k is the same person at every RoM (the same landmarks, the same deviation from the regression), so the curves differ by the motion alone.'),
    el('div', { class: 'teach-fusion-grid' },
      el('figure', { class: 'teach-panel', id: 'teach-fusion-plot' }, el('div', { class: 'teach-plot' }),
        el('div', { class: 'teach-readout', id: 'teach-fusion-readout', text: 'Point at the plot to read the values.' })),
      el('div', {},
        el('div', { id: 'teach-fusion-legend', class: 'teach-legend' }),
        el('table', { id: 'teach-fusion-table', class: 'teach-errors' },
          el('thead', {}, el('tr', {}, el('th', { text: 'RoM' }), el('th', { text: 'functional' }), el('th', { text: 'anatomical' }), el('th', { text: 'fused' }),
            el('th', { text: 'anatomy’s weight', title: 'median share of the prior in the fused answer' }),
            el('th', { text: 'p95 covered', title: 'share of subjects whose fused error was within the fused result’s stated 95th percentile' }))),
          el('tbody')),
        help('Medians over the subjects (the quartiles are drawn thin). The functional part is what jointfit’s SARA or SCoRE gives alone; the anatomical part is the prediction alone; the fused answer is the default method when landmarks are found.'))),
    el('div', { class: 'teach-notice' }, el('h3', { text: 'What to notice' }), el('p', { id: 'teach-fusion-notice', text: 'Run the study to see where the curves cross.' })));
}

export class FusionStudy {
  constructor(wrap, core) {
    this.core = core;
    this.section = buildSection(wrap);
    wrap.append(this.section);
    this.$ = (id) => this.section.querySelector(`#${id}`);
    this.rows = [];
    this.roms = [];
    this.plot = null;
    this.stopping = false;
    this.running = false;
    const artefact = this.$('teach-fusion-artefact');
    artefact.addEventListener('input', () => { this.$('teach-fusion-artefact-out').textContent = `${Number(artefact.value).toFixed(1)} mm`; });
    this.$('teach-fusion-run').addEventListener('click', () => this.run());
    this.$('teach-fusion-cancel').addEventListener('click', () => { this.stopping = true; });
    this.$('teach-fusion-joint').addEventListener('change', () => { if (!this.running) this.reset(this.$('teach-fusion-joint').value, []); });
    this.reset('knee', []);
    this.resizer = new ResizeObserver(() => this.resize());
    this.resizer.observe(this.$('teach-fusion-plot'));
  }

  setState(state, text) {
    this.section.dataset.state = state;
    const s = this.$('teach-fusion-status');
    s.textContent = text;
    s.classList.toggle('error', state === 'error');
  }

  /** A new, empty plot and table for `joint` over `roms` (none yet: the plot waits for them). */
  reset(joint, roms) {
    this.joint = joint;
    this.roms = roms;
    this.rows = [];
    this.section.dataset.roms = '0';
    this.$('teach-fusion-table').querySelector('tbody').replaceChildren();
    this.$('teach-fusion-notice').textContent = 'Run the study to see where the curves cross.';
    const legend = this.$('teach-fusion-legend');
    legend.replaceChildren(...PARTS.map((p) => {
      const line = el('span', { class: 'teach-line' });
      line.style.setProperty('--c', p.colour);
      return el('span', { class: 'teach-legend-item' }, line, ` ${p.words[joint]}`);
    }));
    this.plot?.destroy();
    const box = this.$('teach-fusion-plot').querySelector('.teach-plot');
    const readout = this.$('teach-fusion-readout');
    const xs = roms.length ? roms : [5, 90];
    const empty = () => xs.map(() => null);
    // Per part: the median (wide), then its quartiles (thin, dashed).
    const series = [{ label: 'RoM' }];
    for (const p of PARTS) {
      series.push({ label: p.words[joint], stroke: p.colour, width: 3, points: { show: true, size: 6, fill: p.colour } });
      for (const q of ['p25', 'p75']) series.push({ label: `${p.words[joint]} ${q}`, stroke: p.colour, width: 1, dash: [4, 4], points: { show: false } });
    }
    this.data = [xs.slice(), ...series.slice(1).map(empty)];
    const self = this;
    this.plot = new uPlot({
      width: 520, height: 300,
      legend: { show: false },
      cursor: { drag: { x: false, y: false }, points: { size: 7 } },
      scales: { x: { distr: 3, log: 10, range: [Math.min(...xs) * 0.85, Math.max(...xs) * 1.15] }, y: { distr: 3, log: 10, range: [0.5, 200], auto: false } },
      axes: [
        { label: 'range of motion (°)', labelSize: 18, size: 34, splits: () => xs, filter: (u, s) => s, values: (u, v) => v.map((x) => `${x}°`), grid: { stroke: '#eceff3' }, font: '11px system-ui, sans-serif', labelFont: '12px system-ui, sans-serif' },
        { label: ERROR_WORDS[joint], labelSize: 18, size: 44, splits: () => [1, 2, 5, 10, 20, 50, 100, 200], filter: (u, s) => s, values: (u, v) => v.map(String), grid: { stroke: '#eceff3' }, font: '11px system-ui, sans-serif', labelFont: '12px system-ui, sans-serif' },
      ],
      series,
      hooks: {
        setCursor: [(u) => {
          const i = u.cursor.idx;
          const r = i == null ? null : self.rows.find((x) => x.romDeg === xs[i]);
          readout.textContent = !r ? 'Point at the plot to read the values.'
            : `${r.romDeg}°: ${PARTS.map((p) => `${p.words[joint]} ${fmt(r[p.key].median)} mm`).join(' · ')}`;
        }],
      },
    }, this.data, box);
    this.resize();
  }

  addRow(r) {
    this.rows.push(r);
    const i = this.roms.indexOf(r.romDeg);
    PARTS.forEach((p, k) => {
      this.data[1 + 3 * k][i] = r[p.key].median;
      this.data[2 + 3 * k][i] = r[p.key].p25;
      this.data[3 + 3 * k][i] = r[p.key].p75;
    });
    this.plot.setData(this.data, false);
    this.plot.redraw();
    const cell = (q) => el('td', { text: `${fmt(q.median)} mm`, title: `quartiles ${fmt(q.p25)}–${fmt(q.p75)} mm` });
    const better = Math.min(r.functionalMm.median, r.anatomicalMm.median);
    const tr = el('tr', { 'data-rom': String(r.romDeg), 'data-functional': String(r.functionalMm.median), 'data-anatomical': String(r.anatomicalMm.median),
      'data-fused': String(r.fusedMm.median), 'data-coverage': String(r.coverage) },
      el('td', { text: `${r.romDeg}°` }), cell(r.functionalMm), cell(r.anatomicalMm), cell(r.fusedMm),
      el('td', { text: `${(100 * r.anatomicalWeight).toFixed(0)} %` }),
      el('td', { text: `${(100 * r.coverage).toFixed(0)} %${r.failures ? ` (${r.failures} failed)` : ''}` }));
    tr.children[r.functionalMm.median === better ? 1 : 2].classList.add('best');
    this.$('teach-fusion-table').querySelector('tbody').append(tr);
    this.section.dataset.roms = String(this.rows.length);
    this.$('teach-fusion-notice').textContent = fusionNotice(this.joint, this.rows);
  }

  async run() {
    if (this.running) return;
    const joint = this.$('teach-fusion-joint').value;
    const trials = Number(this.$('teach-fusion-trials').value), seed = Number(this.$('teach-fusion-seed').value);
    const artefactMm = Number(this.$('teach-fusion-artefact').value);
    const bad = checkOption('fusionStudy', 'trials', trials) && `Subjects per RoM must be a whole number from ${TRIALS_MIN} to ${TRIALS_MAX}.`;
    if (bad) { this.setState('error', bad); return; }
    if (checkOption('fusionStudy', 'seed', seed)) { this.setState('error', 'The seed must be a whole number ≥ 0.'); return; }
    const roms = await this.core.call('fusionStudyRoms', { joint });
    if (!roms.ok) { this.setState('error', `Not run: ${roms.error.message} [${roms.error.code}]`); return; }
    this.running = true;
    this.stopping = false;
    this.reset(joint, roms.value);
    this.$('teach-fusion-run').disabled = true;
    this.$('teach-fusion-cancel').disabled = false;
    const progress = this.$('teach-fusion-progress');
    progress.value = 0;
    const t0 = performance.now();
    let outcome = 'done', message = '';
    for (const [k, romDeg] of roms.value.entries()) {
      if (this.stopping) { outcome = 'cancelled'; break; }
      this.setState('running', `${JOINT_WORDS[joint]}: RoM ${romDeg}° (${k + 1} of ${roms.value.length}), ${trials} subjects…`);
      const r = await this.core.call('fusionStudy', { options: { joint, romDeg, trials, artefactMm, seed } });
      if (!r.ok) { outcome = 'error'; message = `${r.error.message} [${r.error.code}]`; break; }
      this.addRow(r.value);
      progress.value = (k + 1) / roms.value.length;
    }
    this.running = false;
    this.$('teach-fusion-run').disabled = false;
    this.$('teach-fusion-cancel').disabled = true;
    const s = ((performance.now() - t0) / 1000).toFixed(1);
    if (outcome === 'done') this.setState('done', `Done: ${roms.value.length} RoMs × ${trials} subjects, thigh artefact ${artefactMm.toFixed(1)} mm, seed ${seed}, in ${s} s.`);
    else if (outcome === 'cancelled') this.setState('cancelled', `Stopped after ${this.rows.length} RoMs (${s} s); the plot keeps them.`);
    else this.setState('error', `The study stopped: ${message}`);
  }

  resize() {
    const box = this.$('teach-fusion-plot').querySelector('.teach-plot');
    const w = Math.max(260, Math.floor(box.clientWidth));
    if (this.plot && w && Math.abs(w - this.plot.width) > 2) this.plot.setSize({ width: w, height: 300 });
  }

  dispose() {
    this.stopping = true;
    this.resizer.disconnect();
    this.plot?.destroy();
    this.plot = null;
  }
}
