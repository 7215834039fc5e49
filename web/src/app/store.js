// The page's one store: plain state plus a handful of named events. Panels change state through
// the setters and redraw on the events; nothing renders unless something changed.
//   trialLoaded     a new recording replaced the old one
//   segmentsChanged the reference / moving marker lists changed
//   rangeChanged    the frame range to use changed (file frame numbers, or null = all)
//   resultReady     a new analysis arrived
//   frameChanged    the frame shown changed (playback, scrubber, plots)
//   highlightChanged     the method whose row and bootstrap cone are highlighted changed
//   methodsShownChanged  a method was hidden from / shown again in the 3D view
//   sessionChanged  a session (several trials at once) started, progressed or finished
export class Store extends EventTarget {
  constructor() {
    super();
    this.recording = null;   // what readTrial returned (+ fileName)
    this.suggestion = null;  // detectSegments' answer
    this.segments = { reference: [], moving: [] }; // marker labels
    this.range = null;       // [first, last] file frames
    this.analysis = null;    // estimate()'s value for the segments/range it was asked with
    this.asked = null;       // that request
    this.frame = 0;          // trial frame index shown
    this.highlight = null;   // method highlighted in the table and the view
    this.hidden = new Set(); // methods not drawn in the view
    this.session = null;     // { files, progress, result } of the session view, or null
  }

  emit(name, detail) { this.dispatchEvent(new CustomEvent(name, { detail })); }
  on(name, fn) { this.addEventListener(name, (e) => fn(e.detail)); }

  /**
   * The loaded trial as the core worker keeps it (openTrial): its handle and shape, not its
   * marker data; a trial the worker does not keep (a session's) is sent whole.
   */
  coreTrial() {
    const t = this.recording?.trial;
    return t && Number.isInteger(t.handle)
      ? { handle: t.handle, frames: t.frames, markers: t.markers, labels: t.labels, firstFrame: t.firstFrame, rateHz: t.rateHz } : t;
  }

  setRecording(recording, suggestion) {
    this.recording = recording;
    this.suggestion = suggestion;
    this.analysis = null;
    this.asked = null;
    this.range = null;
    this.frame = 0;
    this.emit('trialLoaded');
  }

  setSegments(reference, moving) {
    this.segments = { reference: [...reference], moving: [...moving] };
    this.emit('segmentsChanged');
  }

  setRange(range) {
    this.range = range;
    this.emit('rangeChanged');
  }

  setAnalysis(analysis, asked) {
    this.analysis = analysis;
    this.asked = asked;
    this.emit('resultReady');
  }

  setHighlight(method) {
    this.highlight = method;
    this.emit('highlightChanged');
  }

  setMethodShown(method, shown) {
    if (shown) this.hidden.delete(method); else this.hidden.add(method);
    this.emit('methodsShownChanged');
  }

  setSession(session) {
    this.session = session;
    this.emit('sessionChanged');
  }

  setFrame(index) {
    const t = this.recording?.trial;
    if (!t) return;
    const f = Math.max(0, Math.min(t.frames - 1, Math.round(index)));
    if (f === this.frame) return;
    this.frame = f;
    this.emit('frameChanged');
  }
}
