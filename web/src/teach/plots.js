// Figs. 3 and 4 of the paper, live: one small log–log plot per scenario × noise condition, RMS
// axis error (Eq. 4, cm) against RoM, one line per axis method (colours of methods.js), filled in
// as the grid's cells finish. The paper's stated numbers (annotations.js) are drawn on the plot
// as black diamonds (a value) and dashed black bars (a bound), with the quote and a check beside.
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { METHODS } from './methods.js';
import { ROMS, PANEL_NOTES, STATE_WORDS } from './annotations.js';
import { el } from '../app/dom.js';
import { VALUE, VALUES } from '../lib/schema.js';

export const Y_RANGE_CM = [0.01, 100];
const NOISE = VALUE.noise;
const NOISE_WORDS = {
  [NOISE.Independent]: 'independent marker noise',
  [NOISE.Collective]: 'collective (skin) noise',
  [NOISE.Combined]: 'combined noise',
};
const fmt = (x) => (x >= 100 ? x.toExponential(1).replace('e+', 'e') : x >= 1 ? x.toFixed(2) : x.toPrecision(2));

/** Draws the paper's marks (points and bounds) onto the plot canvas. */
function drawMarks(u, marks) {
  const ctx = u.ctx, r = uPlot.pxRatio;
  ctx.save();
  ctx.beginPath();
  ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
  ctx.clip();
  ctx.font = `${11 * r}px system-ui, sans-serif`;
  ctx.textBaseline = 'bottom';
  ctx.fillStyle = '#111';
  ctx.strokeStyle = '#111';
  for (const m of marks) {
    const y = u.valToPos(m.cm, 'y', true);
    if (m.type === 'point') {
      const x = u.valToPos(m.rom, 'x', true), s = 6 * r;
      ctx.lineWidth = 1.8 * r;
      ctx.setLineDash([]);
      ctx.beginPath();
      ctx.moveTo(x, y - s); ctx.lineTo(x + s, y); ctx.lineTo(x, y + s); ctx.lineTo(x - s, y); ctx.closePath();
      ctx.stroke();
      const right = m.rom < 60;
      ctx.textAlign = right ? 'left' : 'right';
      ctx.fillText(m.label, x + (right ? 1 : -1) * (s + 3 * r), y - s);
    } else {
      const x0 = u.valToPos(m.from, 'x', true), x1 = u.valToPos(m.to, 'x', true);
      ctx.lineWidth = 1.5 * r;
      ctx.setLineDash([5 * r, 4 * r]);
      ctx.beginPath(); ctx.moveTo(x0, y); ctx.lineTo(x1, y); ctx.stroke();
      ctx.setLineDash([]);
      ctx.textAlign = 'left';
      ctx.fillText(m.label, Math.min(x0 + 3 * r, u.bbox.left + u.bbox.width - 150 * r), y - 3 * r);
    }
  }
  ctx.restore();
}

/** Small up-arrows at the top edge for values above the plotted range (the cylinder fit's metres). */
function drawOffScale(u) {
  const ctx = u.ctx, r = uPlot.pxRatio, top = u.bbox.top;
  ctx.save();
  for (let s = 1; s < u.series.length; s++) {
    if (!u.series[s].show) continue;
    const ys = u.data[s];
    for (let i = 0; i < ys.length; i++) {
      if (ys[i] == null || ys[i] <= Y_RANGE_CM[1]) continue;
      const x = u.valToPos(u.data[0][i], 'x', true) + (s - 5) * 1.2 * r;
      ctx.fillStyle = METHODS[s - 1].colour;
      ctx.beginPath();
      ctx.moveTo(x, top + 1 * r); ctx.lineTo(x + 4 * r, top + 8 * r); ctx.lineTo(x - 4 * r, top + 8 * r); ctx.closePath();
      ctx.fill();
    }
  }
  ctx.restore();
}

export class GridPlots {
  /** Builds the six panels into `container`. */
  constructor(container) {
    this.container = container;
    this.panels = [];
    this.hidden = new Set();
    const figures = [
      { scenario: 'A', title: 'Fig. 3 — scenario A: one segment still, noise on the other' },
      { scenario: 'B', title: 'Fig. 4 — scenario B: both segments noisy, joint moving in space' },
    ];
    for (const fig of figures) {
      const row = el('div', { class: 'teach-fig-row' });
      container.append(el('h3', { class: 'teach-fig-title', text: fig.title }), row);
      for (const noise of VALUES.noise) this.panels.push(this.makePanel(row, fig.scenario, noise));
    }
    this.resizer = new ResizeObserver(() => this.resize());
    this.resizer.observe(container);
  }

  makePanel(row, scenario, noise) {
    const key = `${scenario}|${noise}`;
    const card = el('figure', { class: 'teach-panel', id: `teach-plot-${scenario}-${noise}`, 'data-cells': '0' });
    const head = el('figcaption', {}, el('strong', { text: `${scenario}, ${NOISE_WORDS[noise]}` }));
    const plotBox = el('div', { class: 'teach-plot' });
    const readout = el('div', { class: 'teach-readout', text: 'Point at the plot to read the values.' });
    const offScale = el('div', { class: 'teach-offscale' });
    const notes = el('ul', { class: 'teach-notes' });
    const noteItems = (PANEL_NOTES[key] ?? []).map((n) => {
      const verdict = el('span', { class: 'teach-verdict waiting', text: '…' });
      const measured = el('span', { class: 'teach-measured', text: '' });
      const li = el('li', { class: 'teach-note' }, el('q', { text: n.quote }), ' ', el('span', { class: 'teach-cite', text: '(§3)' }),
        el('div', { class: 'teach-check' }, verdict, ' ', measured));
      notes.append(li);
      return { note: n, verdict, measured, li };
    });
    card.append(head, plotBox, readout, offScale, notes);
    row.append(card);

    const marks = (PANEL_NOTES[key] ?? []).flatMap((n) => n.marks);
    const data = [ROMS.slice(), ...METHODS.map(() => ROMS.map(() => null))];
    const opts = {
      width: 360, height: 230,
      legend: { show: false },
      cursor: { drag: { x: false, y: false }, points: { size: 7 } },
      scales: {
        x: { distr: 3, log: 10, range: [4.2, 105] },
        y: { distr: 3, log: 10, range: Y_RANGE_CM.slice(), auto: false },
      },
      axes: [
        { label: 'RoM (°)', labelSize: 18, size: 34, splits: () => ROMS, filter: (u, splits) => splits, values: (u, v) => v.map((x) => `${x}°`), grid: { stroke: '#eceff3' }, font: '11px system-ui, sans-serif', labelFont: '12px system-ui, sans-serif' },
        { label: 'RMS error (cm)', labelSize: 18, size: 44, splits: () => [0.01, 0.1, 1, 10, 100], values: (u, v) => v.map((x) => String(x)), grid: { stroke: '#eceff3' }, font: '11px system-ui, sans-serif', labelFont: '12px system-ui, sans-serif' },
      ],
      series: [
        { label: 'RoM' },
        ...METHODS.map((m) => ({ label: m.short, stroke: m.colour, width: m.width, dash: m.dash ?? undefined, spanGaps: false, points: { show: true, size: m.id === 'sara' ? 6 : 4, fill: m.colour } })),
      ],
      hooks: {
        draw: [(u) => { drawMarks(u, marks); drawOffScale(u); }],
        setCursor: [(u) => {
          const i = u.cursor.idx;
          if (i == null) { readout.textContent = 'Point at the plot to read the values.'; return; }
          const parts = METHODS.map((m, k) => {
            const v = u.data[k + 1][i];
            return v == null ? null : `${m.short} ${fmt(v)}`;
          }).filter(Boolean);
          readout.textContent = parts.length ? `${ROMS[i]}°: ${parts.join(' · ')} cm` : `${ROMS[i]}°: not computed yet`;
        }],
      },
    };
    const plot = new uPlot(opts, data, plotBox);
    return { key, scenario, noise, card, plot, data, noteItems, offScale, plotBox, cells: 0 };
  }

  resize() {
    for (const p of this.panels) {
      const w = Math.max(240, Math.floor(p.plotBox.clientWidth));
      if (w && Math.abs(w - p.plot.width) > 2) p.plot.setSize({ width: w, height: 230 });
    }
  }

  /** Clears every panel (a new run). */
  reset() {
    for (const p of this.panels) {
      for (let s = 1; s < p.data.length; s++) p.data[s] = ROMS.map(() => null);
      p.cells = 0;
      p.card.dataset.cells = '0';
      p.plot.setData(p.data, false);
      p.plot.redraw();
      p.offScale.textContent = '';
    }
    this.updateNotes({ rms: () => undefined });
  }

  /** One finished cell: its rows (one per method) go into its panel. */
  addCell(rows) {
    if (!rows.length) return;
    const r0 = rows[0];
    const p = this.panels.find((x) => x.scenario === r0.scenario && x.noise === r0.noise);
    const i = ROMS.indexOf(r0.romDeg);
    if (!p || i < 0) return;
    for (const r of rows) {
      const k = METHODS.findIndex((m) => m.id === r.method);
      if (k >= 0) p.data[k + 1][i] = Number.isFinite(r.rmsCm) ? r.rmsCm : null;
    }
    p.cells++;
    p.card.dataset.cells = String(p.cells);
    // resetScales = false keeps the fixed ranges but does not repaint by itself.
    p.plot.setData(p.data, false);
    p.plot.redraw();
    this.updateOffScale(p);
  }

  updateOffScale(p) {
    const over = [];
    METHODS.forEach((m, k) => {
      const vals = p.data[k + 1].map((v, i) => (v != null && v > Y_RANGE_CM[1] ? `${fmt(v)} cm at ${ROMS[i]}°` : null)).filter(Boolean);
      if (vals.length) over.push(`${m.short}: ${vals.join(', ')}`);
    });
    p.offScale.textContent = over.length ? `Above the plot (▲): ${over.join('; ')}.` : '';
  }

  /** Re-checks the paper's statements against the rows so far (ix from indexRows). */
  updateNotes(ix) {
    for (const p of this.panels)
      for (const item of p.noteItems) {
        const c = item.note.check(ix);
        item.verdict.className = `teach-verdict ${c.state}`;
        item.verdict.textContent = STATE_WORDS[c.state];
        item.measured.textContent = c.state === 'waiting' ? c.text : `jointfit: ${c.text}`;
        item.li.dataset.state = c.state;
      }
  }

  /** Shows or hides one method's line in every panel. */
  setVisible(methodId, visible) {
    const k = METHODS.findIndex((m) => m.id === methodId);
    if (k < 0) return;
    for (const p of this.panels) p.plot.setSeries(k + 1, { show: visible });
  }

  destroy() {
    this.resizer.disconnect();
    for (const p of this.panels) p.plot.destroy();
    this.panels = [];
  }
}
