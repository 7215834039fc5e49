// How teaching mode draws each axis method — the same colour in the 3D view, the legends and all
// six plots, and the same colours as the analysis app (METHOD_COLOURS in web/src/lib/results.js).
// The paper's classification (§4): transformation methods use the segments' poses; fitting
// methods fit circles/cylinders to the individual markers' paths. Fits are dashed in the plots.
import { AXIS_METHODS, METHOD_NAMES, METHOD_COLOURS as COLOURS } from '../lib/results.js';

const FITS = new Set(['geometric', 'cylinder', 'algebraic']);
const SHORT = {
  sara: 'SARA', att: 'ATT', mha: 'MHA', 'mha-unweighted': 'MHA (unweighted)', 'schwartz-mean': 'Schwartz mean',
  'schwartz-median': 'Schwartz median', 'schwartz-mode': 'Schwartz mode', geometric: 'geometric fit', cylinder: 'cylinder fit',
  algebraic: 'algebraic fit',
};

export const METHODS = AXIS_METHODS.map((id) => ({
  id,
  name: METHOD_NAMES[id] ?? id,
  short: SHORT[id] ?? id,
  colour: COLOURS[id] ?? '#333',
  group: FITS.has(id) ? 'fitting' : 'transformation',
  // SARA is drawn wide and ATT short-dashed on top of it: in scenario A they are identical (§3).
  width: id === 'sara' ? 3.5 : id === 'att' ? 2 : 1.6,
  dash: id === 'att' ? [3, 3] : FITS.has(id) ? [8, 4] : null,
}));

export const METHOD_BY_ID = Object.fromEntries(METHODS.map((m) => [m.id, m]));
