// Small DOM helpers shared by the app and the teaching mode: one el(), one download(), one
// frame-range parser, and the page's number formatting.
export const $ = (id) => document.getElementById(id);
export const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
export const fx = (x, d = 2) => (Number.isFinite(x) ? x.toFixed(d) : '–');
export const v3 = (v, d = 1) => `(${Array.from(v, (x) => fx(x, d)).join(', ')})`;
/** A marker list typed by the user: commas, blanks or semicolons between labels. */
export const split = (s) => s.split(/[,\s;]+/).map((x) => x.trim()).filter(Boolean);

/** An element: attributes (class, text, html, or any attribute; null/false skipped) and children. */
export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v == null || v === false) continue;
    if (k === 'class') e.className = v; else if (k === 'text') e.textContent = v; else if (k === 'html') e.innerHTML = v; else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children) if (c != null) e.append(c);
  return e;
}

/** Saves a Blob (or text) as a download named `name`. */
export function download(name, blob, type = 'text/plain') {
  const data = blob instanceof Blob ? blob : new Blob([blob], { type });
  const a = document.createElement('a');
  a.href = URL.createObjectURL(data);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

/** "FIRST-LAST" (file frame numbers) as [first, last], or null: the library's one parser. */
export { parseFrameRange } from '../lib/results.js';
