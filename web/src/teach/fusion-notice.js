// Teaching mode, section 3 (fusion-study.js): "what to notice", every sentence computed from the
// rows of the run on the page (the core's fusionStudy summaries, one per RoM), so that the
// lesson the page draws is the one its numbers show.

/** The sentences "what to notice" from the rows of one run (each { romDeg, functionalMm, ... }). */
export function fusionNotice(joint, rows) {
  if (!rows.length) return '';
  const f = (r) => r.functionalMm.median, a = (r) => r.anatomicalMm.median, u = (r) => r.fusedMm.median;
  const name = joint === 'hip' ? 'SCoRE' : 'SARA';
  const anatomy = joint === 'hip' ? 'Harrington’s regression' : 'the epicondyle line';
  const out = [];
  const anatomyWins = rows.filter((r) => a(r) < f(r)).map((r) => r.romDeg);
  const functionWins = rows.filter((r) => f(r) <= a(r)).map((r) => r.romDeg);
  if (anatomyWins.length && functionWins.length) {
    const from = Math.min(...functionWins), below = anatomyWins.filter((x) => x < from);
    out.push(below.length ? `In this run ${anatomy} beats ${name} up to ${Math.max(...below)}° and ${name} wins from ${from}°.`
      : `In this run ${name} already wins at ${from}°; ${anatomy} is closer at ${anatomyWins.map((x) => `${x}°`).join(', ')}.`);
  } else if (anatomyWins.length) {
    out.push(`In this run ${anatomy} beats ${name} at every RoM tried: the artefact is large for these motions.`);
  } else {
    out.push(`In this run ${name} beats ${anatomy} at every RoM tried.`);
  }
  const worst = rows.reduce((m, r) => Math.max(m, u(r) / Math.min(f(r), a(r))), 0);
  const best = rows.filter((r) => u(r) < Math.min(f(r), a(r))).length;
  out.push(`The fused answer is within ${worst.toFixed(2)}× of the better of the two at every RoM, and better than both at ${best} of ${rows.length}.`);
  const first = rows[0], last = rows[rows.length - 1];
  out.push(`The anatomy’s share of it falls from ${(100 * first.anatomicalWeight).toFixed(0)} % at ${first.romDeg}° to ${(100 * last.anatomicalWeight).toFixed(0)} % at ${last.romDeg}°: the fusion weighs each part by how uncertain it is, so nobody has to choose.`);
  const scored = rows.reduce((s, r) => s + r.trials - r.failures, 0);
  const covered = rows.reduce((s, r) => s + r.coverage * (r.trials - r.failures), 0);
  if (scored) out.push(`Its stated 95th percentile covered the true error in ${Math.round((100 * covered) / scored)} % of the ${scored} simulated subjects.`);
  return out.join(' ');
}
