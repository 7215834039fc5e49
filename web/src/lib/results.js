// Plain-JavaScript views of the core's results: the fields `jointfit estimate --json` prints, the
// CSV row, the notebook report, geometry between methods, number formatting. No WebAssembly here:
// the page's main thread, the worker and the command line all import this file.

export const AXIS_METHODS = ['sara', 'att', 'mha', 'mha-unweighted', 'schwartz-mean', 'schwartz-median',
  'schwartz-mode', 'geometric', 'cylinder', 'algebraic'];
export const CENTRE_METHODS = ['score', 'sphere-algebraic', 'sphere-bias-compensated', 'sphere-geometric'];
export const ALL_METHODS = [...AXIS_METHODS, ...CENTRE_METHODS];

/** Human names of the methods, as the survey calls them. */
export const METHOD_NAMES = {
  sara: 'SARA', att: 'ATT', mha: 'mean helical axis', 'mha-unweighted': 'mean helical axis (unweighted)',
  'schwartz-mean': 'Schwartz (mean)', 'schwartz-median': 'Schwartz (median)', 'schwartz-mode': 'Schwartz (mode)',
  geometric: 'geometric axis fit', cylinder: 'cylinder axis fit', algebraic: 'algebraic axis fit',
  score: 'SCoRE', 'sphere-algebraic': 'sphere fit (algebraic)', 'sphere-bias-compensated': 'sphere fit (bias-compensated)',
  'sphere-geometric': 'sphere fit (geometric)',
};

/** One colour per method, the same in the 3D views, legends, tables and plots of both modes. */
export const METHOD_COLOURS = {
  sara: '#d62728', att: '#ff7f0e', mha: '#2ca02c', 'mha-unweighted': '#98df8a', 'schwartz-mean': '#9467bd',
  'schwartz-median': '#c5b0d5', 'schwartz-mode': '#8c564b', geometric: '#17becf', cylinder: '#e377c2', algebraic: '#7f7f7f',
  score: '#393b79', 'sphere-algebraic': '#1f77b4', 'sphere-bias-compensated': '#bcbd22', 'sphere-geometric': '#637939',
};

const vec = (a) => Array.from(a);

/** One method's result with exactly the fields `jointfit estimate --json` prints (one JSON line). */
export function jsonResult(file, r) {
  const o = { file, method: r.method, kind: r.kind, status: r.status, units: 'mm', framesUsed: r.framesUsed, warnings: vec(r.warnings) };
  if (r.jointReading) o.jointReading = { ...r.jointReading };
  if (r.defaultMethodReason) o.defaultMethodReason = r.defaultMethodReason;
  // Side, joint, the axis sign convention and the landmarks of the centre (core: analysis/anatomy.h).
  Object.assign(o, { side: r.side ?? null, sideSource: r.sideSource ?? null, joint: r.joint ?? null });
  if (r.kind === 'axis') Object.assign(o, { directionConvention: r.directionConvention ?? null,
    subjectRightFrom: r.subjectRightFrom ?? null, directionNote: r.directionNote ?? null, centreLandmarks: vec(r.centreLandmarks ?? []) });
  // Markers not rigid with their segment (core: pose/marker_rigidity.h); null angleR2 = no angle.
  const motion = (m) => ({ label: m.label, segment: m.segment, rmsMm: m.rmsMm, expectedRmsMm: m.expectedRmsMm,
    motionMm: m.motionMm, angleR2: Number.isFinite(m.angleR2) ? m.angleR2 : null, relativeTo: vec(m.relativeTo) });
  o.nonRigidMarkers = (r.nonRigidMarkers ?? []).map(motion);
  if (r.droppedMarkers) o.droppedMarkers = r.droppedMarkers.map(motion);
  if (r.status !== 'ok') { o.message = r.message; return o; }
  if (r.axis) o.axis = {
    lab: { point: vec(r.axis.lab.point), direction: vec(r.axis.lab.direction), frame: r.axis.lab.frame },
    reference: { point: vec(r.axis.reference.point), direction: vec(r.axis.reference.direction) },
    moving: { point: vec(r.axis.moving.point), direction: vec(r.axis.moving.direction) },
  };
  if (r.centre) o.centre = { lab: vec(r.centre.lab), frame: r.centre.frame, reference: vec(r.centre.reference), moving: vec(r.centre.moving) };
  Object.assign(o, { singularValues: vec(r.singularValues), residualRmsMm: r.residualRmsMm, romDeg: r.romDeg,
    secondaryRomDeg: r.secondaryRomDeg, axisMismatchDeg: r.axisMismatchDeg, pairsUsed: r.pairsUsed, iterations: r.iterations });
  if (r.bootstrap) o.bootstrap = { ...r.bootstrap };
  if (r.accuracy) o.accuracy = accuracyJson(r.accuracy);
  if (r.fitStarts) o.fitStarts = r.fitStarts.map((f) => ({ ...f }));
  return o;
}

/** The simulated accuracy as plain JSON (typed arrays -> arrays). */
export function accuracyJson(a) {
  const o = { trials: a.trials, failed: a.failed };
  for (const k of ['eq3Mm', 'angleDeg', 'centreMm']) if (a[k]) o[k] = { median: a[k].median, p95: a[k].p95 };
  if (a.noise) o.noise = { independentSdMm: vec(a.noise.independentSdMm), independentPhi: vec(a.noise.independentPhi),
    collectiveSdMm: a.noise.collectiveSdMm, collectivePhi: a.noise.collectivePhi,
    ...(a.noise.rotationSdDeg != null ? { rotationSdDeg: a.noise.rotationSdDeg, rotationPhi: a.noise.rotationPhi } : {}) };
  return o;
}

/** "expected error (100 simulated trials): Eq. 3 p95 4.1 mm (median 1.9), angle p95 1.20° (median 0.55)". */
export function describeAccuracy(a, deg = '°') {
  const f = (x, d) => (Number.isFinite(x) ? x.toFixed(d) : String(x));
  const head = `expected error (${a.trials} simulated trials${a.failed ? `, ${a.failed} failed` : ''}): `;
  return head + (a.eq3Mm ? `Eq. 3 p95 ${f(a.eq3Mm.p95, 1)} mm (median ${f(a.eq3Mm.median, 1)}), angle p95 ${f(a.angleDeg.p95, 2)}${deg} (median ${f(a.angleDeg.median, 2)})`
    : `centre p95 ${f(a.centreMm.p95, 1)} mm (median ${f(a.centreMm.median, 1)})`);
}

export const CSV_HEADER = 'file,method,status,frame,lab_x,lab_y,lab_z,lab_dx,lab_dy,lab_dz,ref_x,ref_y,ref_z,ref_dx,ref_dy,ref_dz,' +
  'mov_x,mov_y,mov_z,mov_dx,mov_dy,mov_dz,rom_deg,frames_used,residual_rms_mm,cone_deg,spread_mm,warnings';

/** The `jointfit estimate --csv` row of a jsonResult. */
export function csvRow(x) {
  const geo = x.axis ? [x.axis.lab.frame, ...x.axis.lab.point, ...x.axis.lab.direction, ...x.axis.reference.point, ...x.axis.reference.direction,
    ...x.axis.moving.point, ...x.axis.moving.direction]
    : x.centre ? [x.centre.frame, ...x.centre.lab, '', '', '', ...x.centre.reference, '', '', '', ...x.centre.moving, '', '', ''] : new Array(19).fill('');
  return [x.file, x.method, x.status, ...geo, x.romDeg ?? '', x.framesUsed, x.residualRmsMm ?? '',
    x.bootstrap?.coneHalfAngleDeg ?? '', x.bootstrap?.pointSpreadMm ?? '', `"${(x.warnings ?? []).join('; ').replace(/"/g, "'")}"`].join(',');
}

// ---- geometry between methods ----------------------------------------------------------------

const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.hypot(a[0], a[1], a[2]);

/** Angle between two axis directions in degrees, sign-free (0..90). */
export function axisAngleDeg(d1, d2) {
  const c = Math.abs(dot(d1, d2)) / (norm(d1) * norm(d2));
  return (Math.acos(Math.min(1, c)) * 180) / Math.PI;
}

/** Shortest distance (mm) between two lines {point, direction}; for parallel lines, their separation. */
export function lineDistanceMm(a, b) {
  const n = cross(a.direction, b.direction);
  const w = sub(b.point, a.point);
  const nn = norm(n);
  if (nn < 1e-9 * norm(a.direction) * norm(b.direction)) {
    const u = a.direction, k = dot(w, u) / dot(u, u);
    return norm(sub(w, [u[0] * k, u[1] * k, u[2] * k]));
  }
  return Math.abs(dot(w, n)) / nn;
}

/** Distance (mm) between what two methods found: lines, points, or a point and a line. */
export function resultDistanceMm(a, b) {
  if (a.axis && b.axis) return lineDistanceMm(a.axis.lab, b.axis.lab);
  const pa = a.centre?.lab, pb = b.centre?.lab;
  if (pa && pb) return norm(sub(pa, pb));
  const p = pa ?? pb, line = a.axis ? a.axis.lab : b.axis?.lab;
  if (!p || !line) return NaN;
  return norm(cross(sub(p, line.point), line.direction)) / norm(line.direction);
}

// ---- words -------------------------------------------------------------------------------------

/**
 * The hinge-or-ball reading of a result in words: the core's own (result.jointReading, the one
 * rule behind every method's warnings and the not-a-hinge status; wasm/core/estimators/
 * joint_reading.h), which compares σ6/σ5 of the SARA system with what a perfect hinge gives with
 * the trial's own noise and angles. '' when the core gave no reading.
 */
export function hingeReading(result) {
  const j = result?.jointReading;
  if (!j?.words) return '';
  return `${j.kind === 'hinge' ? 'Hinge' : j.kind === 'ball' ? 'Ball joint' : 'Unclear'}: ${j.words}.`;
}

/** printf("%.Ng") for finite numbers, "nan"/"inf" like glibc otherwise. */
export function formatG(x, precision = 6) {
  if (Number.isNaN(x)) return 'nan';
  if (!Number.isFinite(x)) return x > 0 ? 'inf' : '-inf';
  if (x === 0) return '0';
  const e = Number(x.toExponential(precision - 1).split('e')[1]);
  if (e < -4 || e >= precision) {
    let [mant, ex] = x.toExponential(precision - 1).split('e');
    if (mant.includes('.')) mant = mant.replace(/0+$/, '').replace(/\.$/, '');
    const n = Number(ex);
    return `${mant}e${n < 0 ? '-' : '+'}${String(Math.abs(n)).padStart(2, '0')}`;
  }
  let s = x.toFixed(Math.max(0, precision - 1 - e));
  if (s.includes('.')) s = s.replace(/0+$/, '').replace(/\.$/, '');
  return s;
}

/** The reproduction CSV, byte for byte as the native program writes it. */
export function reproductionCsv(rows) {
  const g = (x) => formatG(x, 6);
  return 'scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm\n' +
    rows.map((r) => `${r.scenario},${r.noise},${formatG(r.romDeg, 6)},${r.method},${g(r.rmsCm)},${r.trials},${r.failures},${g(r.rmsAllCm)},${g(r.medianCm)}\n`).join('');
}

/** A plain summary of a recording, as `jointfit info` prints it. */
export function describe(recording) {
  const t = recording.trial;
  return {
    file: recording.fileName ?? '',
    format: recording.format,
    markers: t.markers,
    labels: t.labels,
    frames: t.frames,
    firstFrame: t.firstFrame,
    lastFrame: t.firstFrame + t.frames - 1,
    rateHz: t.rateHz,
    units: 'mm',
    sourceUnits: recording.sourceUnits,
    subjects: recording.subjects,
    gaps: Object.fromEntries(t.labels.map((l, i) => [l, recording.gaps?.[i] ?? 0])),
    events: recording.events,
    modelOutputs: recording.modelOutputs,
    notes: recording.notes,
  };
}

/**
 * A short plain-text report for a lab notebook: file, segments, frames, and one line per method.
 * `analysis` is what estimate() returns; `context` { file, reference, moving, frames, when }.
 */
export function textReport(analysis, context) {
  const f = (x, d) => (Number.isFinite(x) ? x.toFixed(d) : '–');
  const v = (a, d) => `(${Array.from(a, (x) => f(x, d)).join(', ')})`;
  const lines = [
    `jointfit report — ${context.when ?? new Date().toISOString()}`,
    `file: ${context.file}`,
    `reference segment: ${context.reference.join(', ')}`,
    `moving segment: ${context.moving.join(', ')}`,
    `frames: ${context.frames ?? 'all'} (${analysis.framesUsed} used); relative rotation range ${f(analysis.motion.romDeg, 1)}°`,
    `lab coordinates in mm at frame ${analysis.atFrame}; directions are unit vectors`,
    '',
  ];
  for (const r of analysis.results) {
    const name = METHOD_NAMES[r.method] ?? r.method;
    if (r.status !== 'ok') { lines.push(`${name}: no answer — ${r.message} [${r.status}]`); continue; }
    let s = r.axis ? `${name}: axis through ${v(r.axis.lab.point, 1)} along ${v(r.axis.lab.direction, 4)}`
      : `${name}: centre ${v(r.centre.lab, 1)}`;
    s += `; RoM ${f(r.romDeg, 1)}°, ${r.framesUsed} frames`;
    if (Number.isFinite(r.residualRmsMm)) s += `, residual ${f(r.residualRmsMm, 2)} mm`;
    if (r.bootstrap) s += r.axis ? `, 95% cone ${f(r.bootstrap.coneHalfAngleDeg, 2)}° / ${f(r.bootstrap.pointSpreadMm, 1)} mm`
      : `, 95% spread ${f(r.bootstrap.pointSpreadMm, 1)} mm`;
    if (r.accuracy) s += `; ${describeAccuracy(r.accuracy)}`;
    lines.push(s);
    if (r.axis) lines.push(`    in the reference frame: ${v(r.axis.reference.point, 1)} along ${v(r.axis.reference.direction, 4)}; in the moving frame: ${v(r.axis.moving.point, 1)} along ${v(r.axis.moving.direction, 4)}`);
    else lines.push(`    in the reference frame: ${v(r.centre.reference, 1)}; in the moving frame: ${v(r.centre.moving, 1)}`);
    for (const w of r.warnings) lines.push(`    warning: ${w}`);
  }
  lines.push('', 'Computed with jointfit (Ehrig et al. 2007 methods), on this computer.');
  return lines.join('\n') + '\n';
}

/** "FIRST-LAST" (file frame numbers) as [first, last], or null when the text is not a range. */
export function parseFrameRange(text) {
  const m = /^\s*(\d+)\s*-\s*(\d+)\s*$/.exec(String(text ?? ''));
  return m ? [Number(m[1]), Number(m[2])] : null;
}
