// A session: several trials of one subject at once (e.g. the four functional trials of both hips
// and knees, and a static trial). Each functional trial is recognised (joint and side), given its
// suggested segments and the joint's default method, and estimated; the results form one table,
// one row per joint, and go as virtual markers into the static trial. The same code serves the
// CLI (`jointfit session`, calling the library) and the page (calling the worker): `api` is
// { readTrial(bytes, name), detectSegments(trial), estimate(trial, request),
//   writeVirtualMarkers(bytes, name, joints, format), identityFromFileName(name), virtualLabels(query),
//   checkHipCentres(bytes, name, right, left) (optional) }, each returning { ok, value | error }.
import { describeAccuracy } from './results.js';

/** A static (anatomical, standing) trial by its name. */
export const isStaticName = (name) => /static|anatomical|posture|standing|neutral/i.test(String(name ?? ''));

/**
 * The joint and side of a trial: the result's (after the segment suggestion names them), else
 * the suggestion's, else the file name's (`byName`: the core's reading of it, the library's
 * identityFromFileName value, or null); `source` says which.
 */
export function trialIdentity(byName, result, suggestion) {
  byName = byName ?? {};
  const pick = (k) => (result?.[k] ? [result[k], 'result'] : suggestion?.[k] ? [suggestion[k], 'suggestion'] : byName[k] ? [byName[k], 'file name'] : [null, null]);
  const [side, sideSource] = pick('side');
  const [joint, jointSource] = pick('joint');
  return { side, joint, sideSource, jointSource };
}

/**
 * The method for a trial when none is asked for: the core's suggestion names it (defaultMethod:
 * 'fused' for a hip or knee whose landmarks are found, else the functional one; with prior 'none'
 * its functionalMethod); without a suggestion, 'auto' lets the library's estimate ask the core
 * after one cheap SARA pass.
 */
export function suggestedMethod(suggestion, prior = 'anatomical') {
  return (prior === 'none' ? suggestion?.functionalMethod : suggestion?.defaultMethod) ?? 'auto';
}

/**
 * One joint for writeVirtualMarkers from an estimate's result and its poses. `onto`: place it into
 * another trial by fitting the segments' shapes there (labels + shape) instead of using these poses.
 */
export function virtualJoint(result, poses, trialLabels, identity, { labels, movingCopy = false, onto = false } = {}) {
  const seg = (p) => (onto ? { labels: Array.from(p.markers, (i) => trialLabels[i]), shape: Array.from(p.shape) } : { transforms: p.transforms });
  const j = { side: identity.side ?? '', joint: identity.joint ?? '', movingCopy, referencePoses: seg(poses.reference) };
  if (movingCopy) j.movingPoses = seg(poses.moving);
  if (labels?.length) j.labels = labels;
  if (result.axis) Object.assign(j, { kind: 'axis', reference: { point: Array.from(result.axis.reference.point), direction: Array.from(result.axis.reference.direction) },
    moving: { point: Array.from(result.axis.moving.point), direction: Array.from(result.axis.moving.direction) } });
  else Object.assign(j, { kind: 'centre', reference: Array.from(result.centre.reference), moving: Array.from(result.centre.moving) });
  return j;
}

const fmt = (x, d) => (Number.isFinite(x) ? Number(x.toFixed(d)) : null);

/** The session table's row for one trial: the result in the parent (reference) segment. */
export function sessionRow(trial) {
  const r = trial.result;
  const row = { file: trial.file, side: trial.identity?.side ?? null, joint: trial.identity?.joint ?? null, method: r?.method ?? trial.method ?? null,
    status: r ? r.status : 'failed', reference: trial.request?.reference ?? [], moving: trial.request?.moving ?? [], kind: r?.kind ?? null };
  row.quality = r?.quality ? { verdict: r.quality.verdict, reasons: Array.from(r.quality.reasons ?? []), advice: r.quality.advice ?? '' }
    : { verdict: 'poor', reasons: [trial.error ?? 'no result'], advice: 'check the trial and its segments' };
  if (!r || r.status !== 'ok') { row.message = trial.error ?? r?.message ?? ''; row.warnings = r ? Array.from(r.warnings ?? []) : []; return row; }
  if (r.axis) { row.point = Array.from(r.axis.reference.point, (x) => fmt(x, 3)); row.direction = Array.from(r.axis.reference.direction, (x) => fmt(x, 6)); }
  else row.point = Array.from(r.centre.reference, (x) => fmt(x, 3));
  row.romDeg = fmt(r.romDeg, 2);
  row.residualRmsMm = fmt(r.residualRmsMm, 3);
  row.expectedError = r.accuracy ? describeAccuracy(r.accuracy) : null;
  if (r.accuracy) row.accuracy = { ...(r.accuracy.eq3Mm ? { eq3P95Mm: r.accuracy.eq3Mm.p95, angleP95Deg: r.accuracy.angleDeg.p95 } : { centreP95Mm: r.accuracy.centreMm.p95 }) };
  row.warnings = Array.from(r.warnings ?? []);
  if (r.fusion) row.fusion = { functionalMethod: r.fusion.functionalMethod, prior: r.fusion.prior, priorSource: r.fusion.priorSource,
    functionalWeight: fmt(r.fusion.functionalWeight, 3), anatomicalWeight: fmt(r.fusion.anatomicalWeight, 3), agree: r.fusion.agree };
  row.virtualMarkers = trial.virtualLabels ?? [];
  return row;
}

export const SESSION_CSV_HEADER = 'side,joint,file,method,kind,status,point_x,point_y,point_z,direction_x,direction_y,direction_z,rom_deg,residual_rms_mm,expected_error,verdict,verdict_reasons,virtual_markers,warnings';
const q = (s) => (/[",\n]/.test(s) ? `"${String(s).replace(/"/g, '""')}"` : String(s));
/** One CSV line of a session row (point and direction in the reference segment, mm). */
export function sessionCsvRow(row) {
  const v = (a, i) => (a && a[i] != null ? String(a[i]) : '');
  return [row.side ?? '', row.joint ?? '', q(row.file), row.method ?? '', row.kind ?? '', row.status, v(row.point, 0), v(row.point, 1), v(row.point, 2),
    v(row.direction, 0), v(row.direction, 1), v(row.direction, 2), row.romDeg ?? '', row.residualRmsMm ?? '', q(row.expectedError ?? ''),
    row.quality?.verdict ?? '', q((row.quality?.reasons ?? []).join('; ')),
    q((row.virtualMarkers ?? []).join(' ')), q([...(row.warnings ?? []), ...(row.message ? [row.message] : [])].join('; '))].join(',');
}

/** "left hip: poor — expected error 45 mm, residual 39 mm: the moving segment may not be one bone; ...". */
export function verdictLine(who, row) {
  const qv = row.quality;
  if (!qv) return `${who}: no verdict`;
  const a = row.accuracy;
  const err = a ? `expected error ${Math.round(a.eq3P95Mm ?? a.centreP95Mm)} mm` : 'expected error not computed';
  return `${who}: ${qv.verdict} — ${err}, residual ${Math.round(row.residualRmsMm)} mm: ${qv.advice}` +
    (qv.verdict !== 'good' && qv.reasons.length ? ` (${qv.reasons.slice(a ? 1 : 0).join('; ') || qv.reasons[0]})` : '');
}

/** The session report: one paragraph per joint. */
export function sessionReport(session) {
  const lines = [`jointfit session: ${session.trials.length} functional trial(s)${session.static ? `, static trial ${session.static.file}` : ''}`, ''];
  for (const row of session.rows) {
    const who = `${row.side ?? 'side unknown'} ${row.joint ?? 'joint unknown'}`;
    if (row.status !== 'ok') { lines.push(`${who} (${row.file}): ${row.method ?? '-'} failed: ${row.message}`); continue; }
    lines.push(verdictLine(who, row));
    const where = row.direction ? `axis through (${row.point.join(', ')}) mm, direction (${row.direction.join(', ')})` : `centre (${row.point.join(', ')}) mm`;
    lines.push(`${who} (${row.file}): ${row.method}, ${where} in the reference segment (${row.reference.join(', ')}); RoM ${row.romDeg} deg, residual ${row.residualRmsMm} mm` +
      (row.expectedError ? `; ${row.expectedError}` : '') + (row.virtualMarkers.length ? `; virtual markers ${row.virtualMarkers.join(', ')}` : ''));
    for (const w of row.warnings) lines.push(`  warning: ${w}`);
  }
  const hips = session.static?.hips;
  if (hips && !hips.error) {
    lines.push('', `hip centres in the static trial's pelvis frame: ${hips.rightLabel} and ${hips.leftLabel} ${hips.mirrorMm.toFixed(1)} mm from mirror images; ` +
      `${hips.rightFromPredictionMm.toFixed(1)} and ${hips.leftFromPredictionMm.toFixed(1)} mm from the Harrington et al. 2007 prediction`);
    for (const w of hips.warnings) lines.push(`  warning: ${w}`);
  } else if (hips?.error) lines.push('', `hip centres not compared: ${hips.error}`);
  if (session.static?.error) lines.push('', `static trial: ${session.static.error}`);
  else if (session.static?.labels) lines.push('', `static trial ${session.static.file}: ${session.static.labels.length} virtual markers written` +
    (session.static.missing ? ` (${session.static.missing} of ${session.static.labels.length * session.static.frames} samples without a pose, written missing)` : ''));
  return lines.join('\n') + '\n';
}

/**
 * Runs a session. files: [{ name, bytes (Uint8Array, kept intact) }]; options: { static (name of
 * the static trial; default: the one whose name says static/anatomical/posture), method (all
 * trials), bootstrap, accuracy, artefactPrior, labels (per "side joint" key, e.g. { 'right knee': [...] }),
 * movingCopy, prior ('anatomical' (default) | 'none': no fused default), overrides ({ [file name]: { reference, moving, landmarks } }: the user's segments
 * and landmarks of a trial, instead of the suggested ones), onProgress(done, total, text) }.
 * Returns { trials, rows, static }.
 */
export async function runSession(api, files, options = {}) {
  const progress = options.onProgress ?? (() => {});
  const staticName = options.static ?? files.find((f) => isStaticName(f.name))?.name ?? null;
  const functional = files.filter((f) => f.name !== staticName);
  const staticFile = staticName ? files.find((f) => f.name === staticName) : null;
  const trials = [];
  const total = functional.length + (staticName ? 1 : 0);
  for (let i = 0; i < functional.length; i++) {
    const f = functional[i];
    progress(i, total, `${f.name}: reading`);
    const t = { file: f.name, bytes: f.bytes };
    trials.push(t);
    const named = await api.identityFromFileName(f.name);
    const byName = named.ok ? named.value : null;
    const rec = await api.readTrial(f.bytes.slice(0), f.name);
    if (!rec.ok) { t.error = `${rec.error.message} [${rec.error.code}]`; t.identity = trialIdentity(byName); continue; }
    t.recording = rec.value;
    progress(i, total, `${f.name}: finding the segments`);
    const s = await api.detectSegments(rec.value.trial, { fileName: f.name });
    const sug = s.ok ? s.value : null;
    const own = options.overrides?.[f.name] ?? {};  // the user's corrections of this trial
    t.suggestion = sug;
    t.identity = trialIdentity(byName, null, sug);
    if (!sug && !own.reference) { t.error = s.error.code === 'no-suggestion' ? `no segments suggested: ${s.error.message}` : `${s.error.message} [${s.error.code}]`; continue; }
    t.method = options.method ?? (own.reference ? 'auto' : suggestedMethod(sug, options.prior));
    t.request = { reference: own.reference ?? sug.referenceLabels, moving: own.moving ?? sug.movingLabels, method: t.method, fileName: f.name, perFrame: true,
      bootstrap: options.bootstrap ?? 0, accuracy: options.accuracy ?? 0, ...(own.landmarks ? { landmarks: own.landmarks } : {}),
      ...(options.prior ? { prior: options.prior } : {}),
      ...(options.artefactPrior ? { artefactPrior: options.artefactPrior } : {}) };
    t.corrected = Boolean(own.reference || own.landmarks);
    // The fused answer takes its prior from the static trial's landmarks (this trial's own when
    // the static trial has none).
    if (t.method === 'fused' && staticFile) t.request.priorTrial = { bytes: staticFile.bytes.slice(0), fileName: staticFile.name };
    progress(i, total, `${f.name}: estimating (${t.method})`);
    const r = await api.estimate(rec.value.trial, t.request);
    if (!r.ok) { t.error = `${r.error.message} [${r.error.code}]`; continue; }
    t.analysis = r.value;
    t.result = r.value.results.find((x) => x.status === 'ok') ?? r.value.results[0];
    t.identity = trialIdentity(byName, t.result, sug);
  }
  // Virtual-marker labels: the defaults (RKJC, ...) unless given; a second trial of the same joint
  // gets its file's position as a suffix so that no label repeats.
  const seen = new Map();
  for (const t of trials) {
    if (t.result?.status !== 'ok') continue;
    const key = `${t.identity.side ?? ''} ${t.identity.joint ?? ''}`.trim();
    const n = (seen.get(key) ?? 0) + 1;
    seen.set(key, n);
    const given = options.labels?.[key];
    t.virtualOptions = { labels: given, movingCopy: Boolean(options.movingCopy) };
    // The core's labels (given ones checked there); given labels it refuses go on to
    // writeVirtualMarkers, which names the problem.
    const names = await api.virtualLabels({ kind: t.result.axis ? 'axis' : 'centre', side: t.identity.side, joint: t.identity.joint,
      ...(given?.length ? { labels: given } : {}), movingCopy: Boolean(options.movingCopy) });
    t.virtualLabels = names.ok ? Array.from(names.value, (l) => (n > 1 ? `${l}_${n}` : l)) : given ?? [];
    t.virtualOptions.labels = t.virtualLabels.slice(0, t.result.axis ? 3 : 1);
  }
  const rows = trials.map(sessionRow);
  let stat = null;
  if (staticName) {
    const f = files.find((x) => x.name === staticName);
    progress(functional.length, total, `${staticName}: writing the virtual markers`);
    stat = { file: staticName };
    const joints = trials.filter((t) => t.result?.status === 'ok')
      .map((t) => virtualJoint(t.result, t.analysis.poses, t.recording.trial.labels, t.identity, { ...t.virtualOptions, onto: true }));
    if (!joints.length) stat.error = 'no joint was estimated, so there is nothing to place on it';
    else {
      const w = await api.writeVirtualMarkers(f.bytes.slice(0), staticName, joints, /\.c3d$/i.test(staticName) ? 'c3d' : 'trc');
      if (!w.ok) stat.error = `${w.error.message} [${w.error.code}]`;
      else Object.assign(stat, { bytes: w.value.bytes, labels: Array.from(w.value.labels), frames: w.value.frames,
        missing: Array.from(w.value.missingFrames).reduce((a, b) => a + b, 0), format: /\.c3d$/i.test(staticName) ? 'c3d' : 'trc' });
    }
    // Both hips: their centres in the static trial's pelvis frame, mirrored against each other and
    // against the Harrington et al. 2007 prediction (analysis/prior.h).
    const hipLabel = (side) => trials.find((t) => t.result?.status === 'ok' && !t.result.axis && t.identity.side === side && t.identity.joint === 'hip')?.virtualLabels?.[0];
    const [rh, lh] = [hipLabel('right'), hipLabel('left')];
    if (stat.bytes && rh && lh && api.checkHipCentres) {
      const c = await api.checkHipCentres(stat.bytes.slice(0), staticName, rh, lh);
      if (c.ok) {
        stat.hips = { rightLabel: rh, leftLabel: lh, ...c.value, right: Array.from(c.value.right), left: Array.from(c.value.left),
          predictedRight: Array.from(c.value.predictedRight), predictedLeft: Array.from(c.value.predictedLeft) };
        stat.hips.warnings = hipWarnings(c.value, rh, lh);
      } else stat.hips = { error: c.error.message, warnings: [] };
    }
  }
  progress(total, total, 'done');
  return { trials, rows, static: stat };
}

/** Limits of the session's hip check: mirror images within 10 mm, each hip within 15 mm of the
 *  regression (its 3-D error against imaging is about 10-15 mm RMS in adults). */
export const HIP_MIRROR_LIMIT_MM = 10;
export const HIP_PREDICTION_LIMIT_MM = 15;

/** The session's warnings on its two hip centres (checkHipCentres' value). */
export function hipWarnings(c, rightLabel = 'RHJC', leftLabel = 'LHJC') {
  const w = [];
  if (c.mirrorMm > HIP_MIRROR_LIMIT_MM)
    w.push(`${rightLabel} and ${leftLabel} are ${c.mirrorMm.toFixed(1)} mm from mirror images of each other in the pelvis frame (more than ${HIP_MIRROR_LIMIT_MM} mm): check the segments of the hip trials`);
  for (const [label, d] of [[rightLabel, c.rightFromPredictionMm], [leftLabel, c.leftFromPredictionMm]])
    if (d > HIP_PREDICTION_LIMIT_MM)
      w.push(`${label} is ${d.toFixed(1)} mm from the Harrington et al. 2007 prediction (more than ${HIP_PREDICTION_LIMIT_MM} mm): check that trial's segments and the pelvis markers`);
  return w;
}
