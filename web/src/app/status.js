// The status line (one line at the foot of the page, never alert()), the busy bar, and progress bars.
import { $ } from './dom.js';

export function status(text, kind = 'info') {
  $('status').textContent = text;
  $('status').title = text;  // the line shows one row; the whole text on hover
  $('status').className = kind;
}
export function busy(on) { $('busy').hidden = !on; }
export function progress(el, done, total) {
  el.hidden = false;
  if (total > 0) { el.max = total; el.value = done; } else el.removeAttribute('value');
}
