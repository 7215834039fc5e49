// The ArrayBuffers under a value, to transfer with postMessage instead of copying.
export function buffersOf(value, out = new Set()) {
  if (value && typeof value === 'object') {
    if (ArrayBuffer.isView(value)) out.add(value.buffer);
    else if (value instanceof ArrayBuffer) out.add(value);
    else for (const v of Array.isArray(value) ? value : Object.values(value)) buffersOf(v, out);
  }
  return out;
}
