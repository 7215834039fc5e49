// How teaching mode draws each axis method — the same colour in the 3D view, the legends and all
// six plots, and the same colours as the analysis app: names, colours and families come from the
// core's method registry (web/src/generated/methods.json, through web/src/lib/results.js).
// The paper's classification (§4): transformation methods use the segments' poses; fitting
// methods fit circles/cylinders to the individual markers' paths. Fits are dashed in the plots.
import { METHODS as REGISTRY } from '../lib/results.js';

export const METHODS = REGISTRY.filter((m) => m.kind === 'axis').map(({ id, name, short, colour, family }) => ({
  id,
  name,
  short,
  colour,
  group: family === 'fit' ? 'fitting' : 'transformation',
  // SARA is drawn wide and ATT short-dashed on top of it: in scenario A they are identical (§3).
  width: id === 'sara' ? 3.5 : id === 'att' ? 2 : 1.6,
  dash: id === 'att' ? [3, 3] : family === 'fit' ? [8, 4] : null,
}));

export const METHOD_BY_ID = Object.fromEntries(METHODS.map((m) => [m.id, m]));
