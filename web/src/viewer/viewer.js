// The 3D view: markers, segment links and local frames, and each method's axis (a rod ±100 mm
// about the joint point) or centre (a sphere) carried by the reference segment, with the
// bootstrap cone of the highlighted method. Knows nothing of the page: the app calls set*() and
// listens to onMarkerClick / onMarkerHover. Renders on demand (requestRender), never in a loop.
//
// Data arrive in the file's lab frame, mm. They live in `data`, a group rotated so that the
// file's up axis (Y or Z) is the screen's up; camera framing uses the data's bounding box.
import * as THREE from 'three';
import { Stage } from './stage.js';
import { slideToMidpoint } from '../lib/placement.js';

const ROLE_COLOURS = { reference: 0x2f6fd6, moving: 0xe07b00, none: 0x8a8f98 };
const AXIS_HALF_LENGTH_MM = 100;

/**
 * The file's up axis. Formats have conventions (C3D from Vicon, Qualisys, Motion Analysis: Z up;
 * OpenSim TRC and OptiTrack Motive: Y up); a bare CSV falls back on the coordinate, Y or Z, along
 * which the markers spread most (a standing subject is taller than deep).
 */
export function guessUpAxis(trial, format = '') {
  if (format === 'trc' || format === 'optitrack-csv') return 'y';
  if (format && format !== 'csv') return 'z';
  const { xyz, frames, markers } = trial;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const step = Math.max(1, Math.floor(frames / 50));
  for (let f = 0; f < frames; f += step)
    for (let m = 0; m < markers; m++)
      for (let k = 0; k < 3; k++) {
        const x = xyz[(f * markers + m) * 3 + k];
        if (Number.isFinite(x)) { lo[k] = Math.min(lo[k], x); hi[k] = Math.max(hi[k], x); }
      }
  return hi[1] - lo[1] > hi[2] - lo[2] ? 'y' : 'z';
}

/**
 * Which way along the up axis (1 = Y, 2 = Z) is up: +1, or -1 when the reference (proximal)
 * segment's markers are on average below the moving (distal) segment's — a thigh is above its
 * shank, a pelvis above its thigh, whatever sign the lab's vertical axis has (some C3D files
 * have -Z up). +1 when the segments are not chosen.
 */
export function upSign(trial, axis, reference, moving) {
  const k = axis === 'y' ? 1 : 2;
  const mean = (list) => {
    let s = 0, n = 0;
    const step = Math.max(1, Math.floor(trial.frames / 200));
    for (let f = 0; f < trial.frames; f += step)
      for (const m of list) {
        const v = trial.xyz[(f * trial.markers + m) * 3 + k];
        if (Number.isFinite(v)) { s += v; n++; }
      }
    return n ? s / n : NaN;
  };
  if (!reference.length || !moving.length) return 1;
  return mean(reference) < mean(moving) ? -1 : 1;
}

// A 4x4 from the core's 12 numbers (R row-major, then t): p_lab = R p_local + t.
function setPose(matrix, T, i) {
  const o = 12 * i;
  if (!Number.isFinite(T[o])) return false;
  matrix.set(T[o], T[o + 1], T[o + 2], T[o + 9], T[o + 3], T[o + 4], T[o + 5], T[o + 10], T[o + 6], T[o + 7], T[o + 8], T[o + 11], 0, 0, 0, 1);
  return true;
}

export class Viewer {
  constructor(container) {
    this.container = container;
    this.stage = new Stage(container, { clearColor: 0xf7f8fa, fov: 40, near: 1, far: 1e5, preserveDrawingBuffer: true, prepend: true,
      afterRender: () => this.placeLabels() });
    ({ renderer: this.renderer, scene: this.scene, camera: this.camera, controls: this.controls } = this.stage);
    this.controls.enableDamping = false;
    this.controls.screenSpacePanning = true;
    const sun = new THREE.DirectionalLight(0xffffff, 1.2);
    sun.position.set(1, 2, 1.5);
    this.stage.addLights(new THREE.HemisphereLight(0xffffff, 0x888899, 2.2), sun);
    this.data = new THREE.Group();
    this.scene.add(this.data);
    this.grid = null;
    this.trial = null;
    this.frame = 0;
    this.roles = null;
    this.poses = null;
    this.methods = [];
    this.labelsVisible = false;
    this.othersVisible = true;
    this.labelLayer = document.createElement('div');
    this.labelLayer.className = 'marker-labels';
    container.appendChild(this.labelLayer);
    this.raycaster = new THREE.Raycaster();
    this.pointer = new THREE.Vector2();
    this.onMarkerClick = () => {};
    this.onMarkerHover = () => {};
    this.bindPointer();
    this.resize();
  }

  // ---- data --------------------------------------------------------------------------------

  /** A new trial: markers, bounding box, camera framing. */
  setTrial(trial, up = 'auto', format = '') {
    this.clearTrial();
    this.trial = trial;
    this.format = format;
    const geometry = new THREE.SphereGeometry(1, 16, 12);
    const material = new THREE.MeshStandardMaterial({ roughness: 0.5, metalness: 0.05 });
    this.markers = new THREE.InstancedMesh(geometry, material, trial.markers);
    this.markers.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    this.data.add(this.markers);
    this.links = new THREE.LineSegments(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ vertexColors: true }));
    this.data.add(this.links);
    this.frameAxes = { reference: new THREE.AxesHelper(60), moving: new THREE.AxesHelper(60) };
    for (const a of Object.values(this.frameAxes)) { a.matrixAutoUpdate = false; a.visible = false; this.data.add(a); }
    this.labelEls = trial.labels.map((l) => {
      const el = document.createElement('span');
      el.textContent = l;
      this.labelLayer.appendChild(el);
      return el;
    });
    this.box = this.boundingBox();
    this.focus = null;
    this.markerRadius = Math.max(4, Math.min(12, this.box.getSize(new THREE.Vector3()).length() / 150));
    this.setRoles([], []);
    this.setUp(up);
    this.setFrame(0);
  }

  clearTrial() {
    this.setMethods([]);
    for (const obj of [this.markers, this.links, ...(this.frameAxes ? Object.values(this.frameAxes) : [])]) {
      if (!obj) continue;
      this.data.remove(obj);
      obj.geometry?.dispose();
      obj.material?.dispose?.();
    }
    this.markers = this.links = this.frameAxes = null;
    this.labelLayer.replaceChildren();
    this.labelEls = [];
    this.poses = null;
    this.trial = null;
  }

  /** The markers' box over the trial (all markers, or only `only`). */
  boundingBox(only = null) {
    const { xyz, frames } = this.trial;
    const markers = this.trial.markers;
    const list = only ?? Array.from({ length: markers }, (_, m) => m);
    const box = new THREE.Box3();
    const v = new THREE.Vector3();
    const step = Math.max(1, Math.floor(frames / 200));
    for (let f = 0; f < frames; f += step)
      for (const m of list) {
        const i = (f * markers + m) * 3;
        if (Number.isFinite(xyz[i]) && Number.isFinite(xyz[i + 1]) && Number.isFinite(xyz[i + 2])) box.expandByPoint(v.set(xyz[i], xyz[i + 1], xyz[i + 2]));
      }
    if (box.isEmpty()) box.set(new THREE.Vector3(-500, -500, -500), new THREE.Vector3(500, 500, 500));
    return box;
  }

  /** Which markers belong to which segment (indices), for colours and links. */
  setRoles(reference, moving) {
    if (!this.trial) return;
    this.roles = { reference: [...reference], moving: [...moving] };
    const colour = new THREE.Color();
    for (let m = 0; m < this.trial.markers; m++) {
      const role = reference.includes(m) ? 'reference' : moving.includes(m) ? 'moving' : 'none';
      this.markers.setColorAt(m, colour.setHex(ROLE_COLOURS[role]));
    }
    this.markers.instanceColor.needsUpdate = true;
    const pairs = [];
    for (const [role, list] of Object.entries(this.roles))
      for (let a = 0; a < list.length; a++) for (let b = a + 1; b < list.length; b++) pairs.push([list[a], list[b], role]);
    this.linkPairs = pairs;
    // The camera frames the two segments once they are chosen (the joint is what matters).
    const chosen = [...reference, ...moving];
    const hadFocus = Boolean(this.focus);
    this.focus = chosen.length >= 2 ? this.boundingBox(chosen) : null;
    if (this.focus?.isEmpty()) this.focus = null;
    const upBefore = this.up;
    if (this.upChoice === 'auto') this.orient('auto');
    if ((this.focus && !hadFocus) || this.up !== upBefore) this.view(this.preset ?? 'iso');
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(pairs.length * 6), 3));
    const colours = new Float32Array(pairs.length * 6);
    pairs.forEach(([, , role], i) => { colour.setHex(ROLE_COLOURS[role]); for (let k = 0; k < 2; k++) colour.toArray(colours, i * 6 + k * 3); });
    g.setAttribute('color', new THREE.BufferAttribute(colours, 3));
    this.links.geometry.dispose();
    this.links.geometry = g;
    this.updateFrame();
  }

  /** Per-frame poses of the two segments (the core's 12-number transforms) or null. */
  setPoses(reference, moving) {
    this.poses = reference && moving ? { reference, moving } : null;
    this.updateFrame();
  }

  /**
   * The methods to draw: [{ method, colour, kind, axis: {point, direction} | centre: [x,y,z]
   * (reference-segment frame), cone: half-angle deg | null, spreadMm }]; `highlight` is the
   * method whose bootstrap cone is shown.
   */
  setMethods(methods, highlight = null) {
    for (const m of this.methods) { this.data.remove(m.group); m.group.traverse((o) => { o.geometry?.dispose(); o.material?.dispose(); }); }
    this.methods = methods.map((m) => {
      const o = { ...m };
      o.group = this.methodGroup(o, m.method === highlight);
      return o;
    });
    for (const m of this.methods) this.data.add(m.group);
    this.updateFrame();
  }

  methodGroup(m, highlighted) {
    const group = new THREE.Group();
    group.matrixAutoUpdate = false;
    const material = new THREE.MeshStandardMaterial({ color: m.colour, roughness: 0.4 });
    if (m.axis) {
      // A rod along the axis in the reference frame. `slide` moves it along the axis each frame
      // so that it is centred where the results table puts the lab point: the axis point
      // nearest the midpoint of the two segments' origins (estimators/estimate.cpp labAxisAt).
      const d = new THREE.Vector3(...m.axis.direction).normalize();
      const c = new THREE.Vector3(...m.axis.point);
      const slide = new THREE.Group();
      slide.name = 'slide';
      group.add(slide);
      // A landmark centre (axis.fixed) stays where the reference segment carries it.
      m.slide = { group: slide, direction: d.clone(), line: { point: c.toArray(), direction: d.toArray() }, fixed: Boolean(m.axis.fixed) };
      const rod = new THREE.Mesh(new THREE.CylinderGeometry(1.6, 1.6, 2 * AXIS_HALF_LENGTH_MM, 12), material);
      rod.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d);
      rod.position.copy(c);
      slide.add(rod);
      if (highlighted && Number.isFinite(m.cone) && m.cone > 0) {
        // The 95% bootstrap cone of directions: two cones meeting at the joint point.
        const r = AXIS_HALF_LENGTH_MM * Math.tan((Math.min(m.cone, 60) * Math.PI) / 180);
        const coneMat = new THREE.MeshBasicMaterial({ color: m.colour, transparent: true, opacity: 0.18, depthWrite: false, side: THREE.DoubleSide });
        for (const s of [1, -1]) {
          const cone = new THREE.Mesh(new THREE.ConeGeometry(r, AXIS_HALF_LENGTH_MM, 32, 1, true), coneMat);
          cone.quaternion.setFromUnitVectors(new THREE.Vector3(0, -s, 0), d);
          cone.position.copy(c).addScaledVector(d, (s * AXIS_HALF_LENGTH_MM) / 2);
          slide.add(cone);
        }
      }
    } else if (m.centre) {
      const ball = new THREE.Mesh(new THREE.SphereGeometry(7, 24, 16), material);
      ball.position.set(...m.centre);
      group.add(ball);
      if (highlighted && Number.isFinite(m.spreadMm) && m.spreadMm > 0) {
        const halo = new THREE.Mesh(new THREE.SphereGeometry(m.spreadMm, 24, 16),
          new THREE.MeshBasicMaterial({ color: m.colour, transparent: true, opacity: 0.15, depthWrite: false }));
        halo.position.set(...m.centre);
        group.add(halo);
      }
    }
    return group;
  }

  // ---- frame -------------------------------------------------------------------------------

  setFrame(f) {
    this.frame = f;
    this.updateFrame();
  }

  updateFrame() {
    if (!this.trial) return;
    const { xyz, markers } = this.trial;
    const f = Math.max(0, Math.min(this.trial.frames - 1, this.frame));
    const m4 = new THREE.Matrix4();
    const p = new THREE.Vector3(), s = new THREE.Vector3(), q = new THREE.Quaternion();
    this.visible = new Uint8Array(markers);
    for (let m = 0; m < markers; m++) {
      const i = (f * markers + m) * 3;
      const shown = this.othersVisible || this.roles.reference.includes(m) || this.roles.moving.includes(m);
      const ok = shown && Number.isFinite(xyz[i]) && Number.isFinite(xyz[i + 1]) && Number.isFinite(xyz[i + 2]);
      this.visible[m] = ok ? 1 : 0;
      p.set(ok ? xyz[i] : 0, ok ? xyz[i + 1] : 0, ok ? xyz[i + 2] : 0);
      s.setScalar(ok ? this.markerRadius : 0);
      this.markers.setMatrixAt(m, m4.compose(p, q, s));
    }
    this.markers.instanceMatrix.needsUpdate = true;
    this.markers.computeBoundingSphere();
    const pos = this.links.geometry.getAttribute('position');
    (this.linkPairs ?? []).forEach(([a, b], k) => {
      const ia = (f * markers + a) * 3, ib = (f * markers + b) * 3;
      const ok = this.visible[a] && this.visible[b];
      for (let c = 0; c < 3; c++) {
        pos.array[k * 6 + c] = ok ? xyz[ia + c] : 0;
        pos.array[k * 6 + 3 + c] = ok ? xyz[ib + c] : 0;
      }
    });
    pos.needsUpdate = true;
    this.links.geometry.computeBoundingSphere();
    for (const role of ['reference', 'moving']) {
      const axes = this.frameAxes[role];
      axes.visible = Boolean(this.poses) && setPose(axes.matrix, this.poses[role], f);
    }
    for (const m of this.methods) {
      m.group.visible = Boolean(this.poses) && setPose(m.group.matrix, this.poses.reference, f);
      if (!m.group.visible || !m.slide || m.slide.fixed) continue;
      const k = slideToMidpoint(m.slide.line, this.poses.reference, this.poses.moving, f);
      if (k === null) { m.group.visible = false; continue; }
      m.slide.group.position.copy(m.slide.direction).multiplyScalar(k);
    }
    this.requestRender();
  }

  // ---- view --------------------------------------------------------------------------------

  /** 'z' or 'y' (or 'auto': guessed from the data) shown upright. */
  /** 'z', '-z', 'y', '-y' (or 'auto': axis from the format, sign from the segments) shown upright. */
  setUp(up) {
    if (!this.trial) return;
    this.orient(up);
    this.view(this.preset ?? 'iso');
  }

  orient(up) {
    this.upChoice = up;
    const axis = up === 'auto' ? guessUpAxis(this.trial, this.format) : up.replace('-', '');
    const sign = up === 'auto' ? upSign(this.trial, axis, this.roles?.reference ?? [], this.roles?.moving ?? []) : up.startsWith('-') ? -1 : 1;
    this.up = (sign < 0 ? '-' : '') + axis;
    // Rotate the data so that its up direction is the screen's +Y.
    if (axis === 'z') this.data.rotation.set(sign > 0 ? -Math.PI / 2 : Math.PI / 2, 0, 0);
    else this.data.rotation.set(sign > 0 ? 0 : Math.PI, 0, 0);
    this.data.updateMatrixWorld(true);
    const size = this.box.getSize(new THREE.Vector3()).length();
    if (this.grid) { this.scene.remove(this.grid); this.grid.geometry.dispose(); }
    const worldBox = this.box.clone().applyMatrix4(this.data.matrixWorld);
    this.grid = new THREE.GridHelper(Math.ceil(size / 100) * 200, Math.ceil(size / 100) * 2, 0xc7ccd4, 0xe1e4e9);
    this.grid.position.set(worldBox.getCenter(new THREE.Vector3()).x, worldBox.min.y, worldBox.getCenter(new THREE.Vector3()).z);
    this.scene.add(this.grid);
  }

  /** Camera presets around the data's bounding box: front, side, top, iso. */
  view(preset) {
    if (!this.trial) return;
    this.preset = preset;
    const worldBox = (this.focus ?? this.box).clone().applyMatrix4(this.data.matrixWorld);
    const centre = worldBox.getCenter(new THREE.Vector3());
    const radius = Math.max(150, worldBox.getSize(new THREE.Vector3()).length() * 0.6);
    const dist = radius / Math.sin((this.camera.fov * Math.PI) / 360);
    const dirs = { front: [0, 0.05, 1], side: [1, 0.05, 0], top: [0, 1, 0.001], iso: [0.8, 0.55, 1] };
    const d = new THREE.Vector3(...(dirs[preset] ?? dirs.iso)).normalize();
    this.camera.position.copy(centre).addScaledVector(d, dist);
    this.camera.near = dist / 100;
    this.camera.far = dist * 100;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(centre);
    this.controls.update();
    this.requestRender();
  }

  /** Show or hide the markers that belong to neither segment. */
  setOthersVisible(v) {
    this.othersVisible = v;
    this.updateFrame();
  }

  setLabelsVisible(v) {
    this.labelsVisible = v;
    this.requestRender();
  }

  resize() { this.stage.resize(); }

  requestRender() { this.stage.requestRender(); }

  render() { this.stage.render(); }

  placeLabels() {
    if (!this.trial) return;
    const w = this.container.clientWidth, h = this.container.clientHeight;
    const v = new THREE.Vector3();
    const { xyz, markers } = this.trial;
    const f = this.frame;
    this.labelEls.forEach((el, m) => {
      const show = (this.labelsVisible || m === this.hovered) && this.visible?.[m];
      el.hidden = !show;
      if (!show) return;
      const i = (f * markers + m) * 3;
      v.set(xyz[i], xyz[i + 1], xyz[i + 2]).applyMatrix4(this.data.matrixWorld).project(this.camera);
      el.style.transform = `translate(${((v.x + 1) / 2) * w + 8}px, ${((1 - v.y) / 2) * h - 8}px)`;
      el.classList.toggle('hovered', m === this.hovered);
    });
  }

  /** The marker under a pointer event, or -1. */
  pick(event) {
    if (!this.markers) return -1;
    const r = this.renderer.domElement.getBoundingClientRect();
    this.pointer.set(((event.clientX - r.left) / r.width) * 2 - 1, -((event.clientY - r.top) / r.height) * 2 + 1);
    this.raycaster.setFromCamera(this.pointer, this.camera);
    const hit = this.raycaster.intersectObject(this.markers, false)[0];
    return hit ? hit.instanceId : -1;
  }

  bindPointer() {
    const el = this.renderer.domElement;
    let down = null;
    el.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
    el.addEventListener('pointerup', (e) => {
      if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
      const m = this.pick(e);
      if (m >= 0) this.onMarkerClick(m, e);
    });
    el.addEventListener('pointermove', (e) => {
      if (e.buttons) return;
      const m = this.pick(e);
      if (m !== this.hovered) {
        this.hovered = m;
        el.style.cursor = m >= 0 ? 'pointer' : '';
        this.onMarkerHover(m);
        this.requestRender();
      }
    });
  }

  /** Where a method's rod (its centre) or centre sphere is drawn, in the file's lab frame (mm). */
  drawnPoint(method) {
    const m = this.methods.find((x) => x.method === method);
    if (!m || !m.group.visible) return null;
    const mesh = (m.slide?.group ?? m.group).children[0];
    this.scene.updateMatrixWorld(true);
    const p = mesh.getWorldPosition(new THREE.Vector3()).applyMatrix4(this.data.matrixWorld.clone().invert());
    return [p.x, p.y, p.z];
  }

  /** The current view as a PNG data URL. */
  toPNG() {
    this.render();
    return this.renderer.domElement.toDataURL('image/png');
  }

  /** Screen position (px, in the container) of a marker at the current frame, for tests and tooltips. */
  markerScreenPosition(m) {
    const { xyz, markers } = this.trial;
    const i = (this.frame * markers + m) * 3;
    const v = new THREE.Vector3(xyz[i], xyz[i + 1], xyz[i + 2]).applyMatrix4(this.data.matrixWorld).project(this.camera);
    return [((v.x + 1) / 2) * this.container.clientWidth, ((1 - v.y) / 2) * this.container.clientHeight];
  }

  dispose() {
    this.clearTrial();
    this.stage.dispose();
  }
}
