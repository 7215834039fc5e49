#!/usr/bin/env node
// Writes the synthetic fuzz seeds that stand in for excerpts of files the project may not
// redistribute (GPL or no licence stated; tests/data/SOURCES.md). Each reproduces one file's
// quirk with made-up numbers:
//   c3d/synth_qualisys_params.c3d   parameter-section bytes 0-1 = 0 (Qualisys), first frame 705,
//                                   POINT:LONG_FRAMES float, EVENT:TIMES as (minutes, seconds)
//                                   pairs without contexts
//   c3d/synth_fp_type3.c3d          2 frames from frame 1166, POINT:LONG_FRAMES float, 16 analog
//                                   channels at 4x the point rate, one TYPE-3 force plate
//   text/synth_qtm.tsv              QTM TSV header (NO_OF_FRAMES ... TRAJECTORY_TYPES, a "Mixed"
//                                   trajectory, trailing tab on the column row), CRLF
//   text/synth_qtm_unlabeled.tsv    the same with unlabeled "New 00xx" markers and a TIME_STAMP
//   text/synth_mac3d.csv            Motion Analysis (MAC3D) CSV header: Frame number / First
//                                   frame / Point frequency / Analog frequency, Time column, CRLF
//   text/synth_trc_rates.trc        tab TRC whose DataRate (1000) disagrees with CameraRate (200)
//                                   and the Time column (0.005 s), Windows path in the header, CRLF
// Deterministic: running it again rewrites the same bytes.
//   node scripts/make-fuzz-seeds.mjs [out-dir]     (default tests/fuzz/corpus)
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';

const out = process.argv[2] ?? 'tests/fuzz/corpus';

// ---- C3D (Intel, float storage) ------------------------------------------------------------
// Parameter records as in the C3D User Guide ch. 3: int8 name length, int8 group id (negative
// for a group), name, int16 offset to the next record, then for a parameter int8 type
// (-1 char, 1 byte, 2 int16, 4 float), int8 dimension count, uint8 dimensions, data; then a
// uint8 description length and the description.
function param(groupId, name, type, dims, values) {
  const size = Math.abs(type);
  const count = dims.reduce((a, b) => a * b, 1);
  const data = new Uint8Array(count * size);
  const dv = new DataView(data.buffer);
  if (type === -1) {
    const [w] = dims;
    const strs = Array.isArray(values) ? values : [values];
    strs.forEach((s, i) => { for (let k = 0; k < w; k++) data[i * w + k] = k < s.length ? s.charCodeAt(k) : 32; });
  } else {
    values.forEach((v, i) => {
      if (type === 1) data[i] = v;
      else if (type === 2) dv.setInt16(2 * i, v, true);
      else dv.setFloat32(4 * i, v, true);
    });
  }
  return { groupId, name, body: [type & 0xff, dims.length, ...dims, ...data, 0] };
}
const group = (id, name) => ({ groupId: -id, name, body: [0] });

function c3d({ points, labels, frames, firstFrame, rate, analogChannels = 0, analogPerFrame = 0, records, zeroKey = false }) {
  const recs = [];
  for (const r of records) {
    const name = [...r.name].map((c) => c.charCodeAt(0));
    recs.push({ head: [name.length, r.groupId & 0xff, ...name], body: r.body });
  }
  const section = [];
  recs.forEach((r, i) => {
    section.push(...r.head);
    const next = i === recs.length - 1 ? 0 : 2 + r.body.length;
    section.push(next & 0xff, (next >> 8) & 0xff, ...r.body);
  });
  const paramBlocks = Math.ceil((4 + section.length) / 512);
  const dataStart = 2 + paramBlocks;  // 1-based block number
  const frameWords = points * 4 + analogPerFrame * analogChannels;
  const bytes = new Uint8Array((dataStart - 1) * 512 + frames * frameWords * 4);
  const dv = new DataView(bytes.buffer);
  // header (words are 1-based in the guide)
  bytes[0] = 2; bytes[1] = 0x50;
  dv.setUint16(2, points, true);
  dv.setUint16(4, analogPerFrame * analogChannels, true);
  dv.setUint16(6, firstFrame, true);
  dv.setUint16(8, firstFrame + frames - 1, true);
  dv.setUint16(10, 10, true);
  dv.setFloat32(12, -0.1, true);  // negative scale: float data
  dv.setUint16(16, dataStart, true);
  dv.setUint16(18, analogPerFrame, true);
  dv.setFloat32(20, rate, true);
  // parameter section
  const p = 512;
  bytes[p] = zeroKey ? 0 : 1; bytes[p + 1] = zeroKey ? 0 : 0x50; bytes[p + 2] = paramBlocks; bytes[p + 3] = 84;
  bytes.set(section, p + 4);
  // data: a marker triangle turning slowly, residual word 0 (valid, no camera mask)
  let o = (dataStart - 1) * 512;
  for (let f = 0; f < frames; f++) {
    for (let m = 0; m < points; m++) {
      const a = 0.05 * f + (2 * Math.PI * m) / points;
      for (const v of [100 * Math.cos(a) + 10 * m, 100 * Math.sin(a), 900 + 5 * m, m === points - 1 && f === 1 ? -1 : 0]) {
        dv.setFloat32(o, v, true); o += 4;
      }
    }
    for (let k = 0; k < analogPerFrame * analogChannels; k++) { dv.setFloat32(o, ((f * 31 + k * 7) % 200) - 100, true); o += 4; }
  }
  void labels;
  return bytes;
}

function pointGroup(labels, frames, rate, extra = []) {
  return [
    group(1, 'POINT'),
    param(1, 'USED', 2, [], [labels.length]),
    param(1, 'SCALE', 4, [], [-0.1]),
    param(1, 'RATE', 4, [], [rate]),
    param(1, 'FRAMES', 2, [], [frames]),
    param(1, 'LABELS', -1, [8, labels.length], labels),
    param(1, 'UNITS', -1, [2], 'mm'),
    ...extra,
  ];
}

const seeds = {};

{
  // Qualisys: zero key bytes, LONG_FRAMES float, events as (minutes, seconds), no contexts
  const labels = ['LASI', 'RASI', 'LPSI', 'RPSI', 'LKNE'];
  const frames = 6, first = 705, rate = 200;
  seeds['c3d/synth_qualisys_params.c3d'] = c3d({
    points: labels.length, labels, frames, firstFrame: first, rate, zeroKey: true,
    records: [
      ...pointGroup(labels, frames, rate, [param(1, 'LONG_FRAMES', 4, [], [frames])]),
      group(2, 'ANALOG'),
      param(2, 'USED', 2, [], [0]),
      param(2, 'RATE', 4, [], [rate]),
      group(3, 'EVENT'),
      param(3, 'USED', 2, [], [2]),
      param(3, 'TIMES', 4, [2, 2], [0, 3.525, 0, 3.54]),
      param(3, 'LABELS', -1, [3, 2], ['LHS', 'RTO']),
      group(4, 'MANUFACTURER'),
      param(4, 'COMPANY', -1, [8], 'Qualisys'),
    ],
  });
}
{
  // FP_Type3-like: 2 frames from 1166, LONG_FRAMES float, 16 analog at 4 samples a frame, TYPE 3
  const labels = ['A1', 'A2', 'A3', 'A4'];
  const frames = 2, first = 1166, rate = 250;
  const ch = Array.from({ length: 16 }, (_, i) => `Ch${String(i + 1).padStart(2, '0')}`);
  seeds['c3d/synth_fp_type3.c3d'] = c3d({
    points: labels.length, labels, frames, firstFrame: first, rate, analogChannels: 16, analogPerFrame: 4,
    records: [
      ...pointGroup(labels, frames, rate, [param(1, 'LONG_FRAMES', 4, [], [frames])]),
      group(2, 'ANALOG'),
      param(2, 'USED', 2, [], [16]),
      param(2, 'RATE', 4, [], [1000]),
      param(2, 'LABELS', -1, [4, 16], ch),
      param(2, 'SCALE', 4, [16], Array(16).fill(0.001)),
      param(2, 'OFFSET', 2, [16], Array(16).fill(0)),
      param(2, 'GEN_SCALE', 4, [], [1]),
      group(3, 'FORCE_PLATFORM'),
      param(3, 'USED', 2, [], [1]),
      param(3, 'TYPE', 2, [1], [3]),
      param(3, 'CHANNEL', 2, [8, 1], [1, 2, 3, 4, 5, 6, 7, 8]),
      param(3, 'CORNERS', 4, [3, 4, 1], [300, 200, 0, -300, 200, 0, -300, -200, 0, 300, -200, 0]),
      param(3, 'ORIGIN', 4, [3, 1], [120, 200, -40]),
    ],
  });
}

// ---- text -----------------------------------------------------------------------------------
const crlf = (lines) => lines.join('\r\n') + '\r\n';
const xyz = (f, m) => [(250 * m + 12.5 * Math.cos(0.1 * f)).toFixed(3), (-40 + 3 * m + 0.5 * f).toFixed(3), (950 + 8 * Math.sin(0.1 * f + m)).toFixed(3)];

function qtm(names, types, { stamp = false } = {}) {
  const frames = 8;
  const head = [`NO_OF_FRAMES\t${frames}`, 'NO_OF_CAMERAS\t6', `NO_OF_MARKERS\t${names.length}`, 'FREQUENCY\t100',
    'NO_OF_ANALOG\t0', 'ANALOG_FREQUENCY\t0', 'DESCRIPTION\t--'];
  if (stamp) head.push('TIME_STAMP\t2026-01-02, 09:30:00.000\t1000.00000000');
  head.push('DATA_INCLUDED\t3D', `MARKER_NAMES\t${names.join('\t')}`, `TRAJECTORY_TYPES\t${types.join('\t')}`,
    `Frame\tTime\t${names.map((n) => `${n} X\t${n} Y\t${n} Z`).join('\t')}\t`);
  for (let f = 0; f < frames; f++) head.push(`${f + 1}\t${(f / 100).toFixed(5)}\t${names.map((_, m) => xyz(f, m).join('\t')).join('\t')}\t`);
  return crlf(head);
}
seeds['text/synth_qtm.tsv'] = qtm(['HEAD', 'C7', 'SACR'], ['Measured', 'Mixed', 'Measured']);
seeds['text/synth_qtm_unlabeled.tsv'] = qtm(['New 0000', 'New 0001', 'New 0002', 'New 0003'], ['Measured', 'Measured', 'Measured', 'Mixed'], { stamp: true });

{
  const names = ['RAsis', 'LAsis', 'RThigh1', 'RKneeOut'];
  const frames = 10;
  const lines = [`Frame number,${frames}`, 'First frame,1', 'Point frequency,200', 'Analog frequency,200', '',
    `Time,${names.map((n) => `${n},,`).join(',')}`, `s,${names.map(() => 'mm,mm,mm').join(',')}`, `,${names.map(() => 'X,Y,Z').join(',')}`];
  for (let f = 0; f < frames; f++) lines.push(`${Number((f * 0.005).toFixed(3))},${names.map((_, m) => xyz(f, m).join(',')).join(',')}`);
  seeds['text/synth_mac3d.csv'] = crlf(lines);
}
{
  const names = ['RAsis', 'LAsis', 'RPsi', 'MidHJC'];
  const frames = 6;
  const pad = '\t'.repeat(3);
  const lines = ['PathFileType\t4\t(X/Y/Z)\tC:\\capture\\session1\\TPose.trc' + pad,
    'DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames' + pad,
    `1000\t200\t${frames}\t${names.length}\tmm\t200\t1\t${frames}` + pad,
    `Frame#\tTime\t${names.map((n) => `${n}\t\t`).join('\t')}`,
    `\t\t${names.map((_, i) => `X${i + 1}\tY${i + 1}\tZ${i + 1}`).join('\t')}`,
    '\t'.repeat(2 + 3 * names.length)];
  for (let f = 0; f < frames; f++) lines.push(`${f + 1}\t${Number((f * 0.005).toFixed(3))}\t${names.map((_, m) => xyz(f, m).join('\t')).join('\t')}`);
  seeds['text/synth_trc_rates.trc'] = crlf(lines);
}

for (const [rel, content] of Object.entries(seeds)) {
  const path = join(out, rel);
  mkdirSync(join(path, '..'), { recursive: true });
  writeFileSync(path, content);
  console.log(`wrote ${path} (${content.length} bytes)`);
}
