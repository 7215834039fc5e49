// The two time plots under the view (uPlot): the relative rotation angle between the segments and
// the per-frame residual of both segment fits. Both show the current frame as a line and the
// chosen frame range as a band; dragging across the angle plot chooses the range (the timeline
// brush), clicking either plot moves to that frame.
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';

function bandAndCursor(getState) {
  return {
    hooks: {
      draw: [(u) => {
        const { frame, range } = getState();
        const ctx = u.ctx, top = u.bbox.top, h = u.bbox.height;
        ctx.save();
        if (range) {
          const x0 = u.valToPos(range[0], 'x', true), x1 = u.valToPos(range[1], 'x', true);
          ctx.fillStyle = 'rgba(47, 111, 214, 0.10)';
          ctx.fillRect(Math.min(x0, x1), top, Math.abs(x1 - x0), h);
        }
        if (Number.isFinite(frame)) {
          const x = u.valToPos(frame, 'x', true);
          ctx.strokeStyle = '#d23c3c';
          ctx.lineWidth = 1.5 * devicePixelRatio;
          ctx.beginPath(); ctx.moveTo(x, top); ctx.lineTo(x, top + h); ctx.stroke();
        }
        ctx.restore();
      }],
    },
  };
}

/**
 * Width of a y axis that fits its longest tick label: tick length + gap + the label's measured
 * width (a fixed width cuts long labels). The plots are 170 px high so that a 127° angle range
 * gets ticks every 50° at uPlot's 24 px spacing; at 130 px the only tick that fitted was "0".
 */
export function fitTickLabels(u, values, axisIdx, cycleNum) {
  const axis = u.axes[axisIdx];
  if (cycleNum > 1) return axis._size;
  let size = (axis.ticks?.size ?? 10) + (axis.gap ?? 5) + 2;
  const longest = (values ?? []).reduce((a, v) => (String(v).length > a.length ? String(v) : a), '');
  if (longest) {
    u.ctx.font = Array.isArray(axis.font) ? axis.font[0] : axis.font;
    size += u.ctx.measureText(longest).width / devicePixelRatio;
  }
  return Math.max(30, Math.ceil(size));
}

export class Plots {
  /** @param onFrame(fileFrame) on click; onRange([first, last]) on a drag over the angle plot */
  constructor(angleEl, residualEl, { onFrame, onRange }) {
    this.els = [angleEl, residualEl];
    this.state = { frame: NaN, range: null };
    this.onFrame = onFrame;
    this.onRange = onRange;
    this.plots = [];
    this.empty();
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(angleEl.parentElement.parentElement);
  }

  size(el) { return { width: Math.max(200, el.parentElement.clientWidth - 8), height: 170 }; }

  destroy() { for (const p of this.plots) p.destroy(); this.plots = []; }

  empty() {
    this.destroy();
    for (const el of this.els) el.innerHTML = '<p class="hint plot-empty">Appears after an estimate.</p>';
  }

  /**
   * frames: file frame numbers; angle: relative rotation (deg) per frame; residual: { reference,
   * moving } rms mm per frame (NaN where no pose).
   */
  show(frames, angle, residual) {
    this.destroy();
    for (const el of this.els) el.replaceChildren();
    const x = Float64Array.from(frames);
    const state = () => this.state;
    const common = (el, extra) => ({
      ...this.size(el),
      legend: { show: false },
      cursor: { drag: { x: true, y: false, setScale: false }, points: { show: false } },
      scales: { x: { time: false } },
      plugins: [bandAndCursor(state)],
      axes: [{ label: 'frame', size: 36, labelSize: 14, font: '11px system-ui', labelFont: '11px system-ui' },
        { size: fitTickLabels, font: '11px system-ui', space: 24 }],
      ...extra,
    });
    const clickToFrame = (u) => {
      u.over.addEventListener('click', () => {
        const idx = u.cursor.idx;
        if (idx != null && u.select.width < 3) this.onFrame(x[idx]);
      });
    };
    const angleOpts = common(this.els[0], {
      series: [{ label: 'frame' }, { label: 'angle (°)', stroke: '#3b3f46', width: 1.5, value: (u, v) => (v == null ? '–' : v.toFixed(1)) }],
      hooks: {
        ready: [clickToFrame],
        setSelect: [(u) => {
          if (u.select.width < 3) return;
          const a = Math.round(u.posToVal(u.select.left, 'x')), b = Math.round(u.posToVal(u.select.left + u.select.width, 'x'));
          u.setSelect({ left: 0, width: 0, top: 0, height: 0 }, false);
          this.onRange([Math.max(x[0], a), Math.min(x[x.length - 1], b)]);
        }],
      },
    });
    const nanToNull = (a) => Array.from(a, (v) => (Number.isFinite(v) ? v : null));
    this.plots.push(new uPlot(angleOpts, [x, nanToNull(angle)], this.els[0]));
    const resOpts = common(this.els[1], {
      cursor: { drag: { x: false, y: false }, points: { show: false } },
      series: [{ label: 'frame' },
        { label: 'reference (mm)', stroke: '#2f6fd6', width: 1.2, value: (u, v) => (v == null ? '–' : v.toFixed(2)) },
        { label: 'moving (mm)', stroke: '#e07b00', width: 1.2, value: (u, v) => (v == null ? '–' : v.toFixed(2)) }],
      hooks: { ready: [clickToFrame] },
    });
    this.plots.push(new uPlot(resOpts, [x, nanToNull(residual.reference), nanToNull(residual.moving)], this.els[1]));
  }

  setFrame(fileFrame) { this.state.frame = fileFrame; this.redraw(); }
  setRange(range) { this.state.range = range; this.redraw(); }
  redraw() { for (const p of this.plots) p.redraw(false, false); }
  resize() { this.plots.forEach((p, i) => p.setSize(this.size(this.els[i]))); }
}
