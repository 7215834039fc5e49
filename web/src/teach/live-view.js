// The virtual hinge joint of paper §2.1 in its own small three.js scene: the reference segment
// (thigh) and the moving segment (shank), four markers each — every frame's marker positions as a
// faint cloud and one frame at a time as spheres, swept through the trial's angles — the true axis
// (black), the two Eq. 3 planes (10 mm either side of the joint centre, or where setPlanes() puts
// them), each method's estimated axis in its colour, with the points where it pierces the planes,
// and the bias: the mean SARA axis over further trials, with an arrow from the true axis to it.
//
// Everything is drawn in the design frame (mm): the true axis is z through the origin, the thigh
// cluster sits 100 mm along +y and the shank's 150 mm along −y (or +x with the clusters at 90°). Scenario B's random translation
// of the whole joint is removed (the worker maps the markers through the thigh's pose), which is
// how the transformation methods see the data too.
//
// Knows nothing of the page: setTrial(), setEstimates(), setExaggeration(), setVisible(); renders
// on demand and during the sweep, and only while it is on screen. dispose() frees the GPU side.
import * as THREE from 'three';
import { Stage } from '../viewer/stage.js';
import { CSS2DRenderer, CSS2DObject } from 'three/examples/jsm/renderers/CSS2DRenderer.js';
import { METHODS } from './methods.js';
import { crossingAtZ, EQ3_PLANE_OFFSET_MM } from '../lib/design-frame.js';
import { VALUE } from '../lib/schema.js';

const AXIS_HALF_MM = 150;      // drawn length of every axis either side of the joint centre
const VIEW_RADIUS_MM = 420;    // axes are clipped to this sphere; beyond it they are "off the view"
const REF_COLOUR = 0x33415a, MOV_COLOUR = 0x7d8a99, BONE_COLOUR = 0xd9dee5;
const SWEEP_SECONDS = 3;       // one pass through the trial's angles
const HOME_CAMERA = [540, 170, 650], HOME_TARGET = [0, -10, 0];

/** A cylinder mesh from a to b (THREE.Vector3), radius r. */
function rod(a, b, r, material) {
  const dir = new THREE.Vector3().subVectors(b, a);
  const len = dir.length();
  const g = new THREE.CylinderGeometry(r, r, Math.max(len, 1e-6), 12, 1);
  const m = new THREE.Mesh(g, material);
  m.position.copy(a).addScaledVector(dir, 0.5);
  if (len > 0) m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir.divideScalar(len));
  return m;
}

/** The part of segment p0–p1 inside the sphere |x| ≤ R, or null. */
function clipToSphere(p0, p1, R) {
  const d = new THREE.Vector3().subVectors(p1, p0);
  const a = d.dot(d), b = 2 * p0.dot(d), c = p0.dot(p0) - R * R;
  const disc = b * b - 4 * a * c;
  if (a === 0 || disc <= 0) return null;
  const s = Math.sqrt(disc);
  const t0 = Math.max(0, (-b - s) / (2 * a)), t1 = Math.min(1, (-b + s) / (2 * a));
  if (t1 <= t0) return null;
  return [p0.clone().addScaledVector(d, t0), p0.clone().addScaledVector(d, t1)];
}

function label(text, cls) {
  const div = document.createElement('div');
  div.className = `teach-3d-label ${cls ?? ''}`;
  div.textContent = text;
  return new CSS2DObject(div);
}

function disposeTree(obj) {
  obj.traverse((o) => {
    o.geometry?.dispose();
    if (o.material && !o.material.userData?.shared) o.material.dispose();
    if (o.element) o.element.remove();
  });
}

export class LiveView {
  constructor(container) {
    this.container = container;
    this.labels = new CSS2DRenderer();
    this.labels.domElement.className = 'teach-3d-labels';
    this.stage = new Stage(container, { clearColor: 0xfbfcfd, fov: 36, near: 5, far: 8000,
      onResize: (w, h) => this.labels.setSize(w, h), afterRender: () => this.labels.render(this.scene, this.camera) });
    container.append(this.labels.domElement);
    ({ renderer: this.renderer, scene: this.scene, camera: this.camera, controls: this.controls } = this.stage);
    this.camera.position.set(...HOME_CAMERA);
    this.controls.target.set(...HOME_TARGET);
    this.controls.update();
    const sun = new THREE.DirectionalLight(0xffffff, 2.2);
    sun.position.set(300, 500, 400);
    this.stage.addLights(new THREE.AmbientLight(0xffffff, 1.6), sun);

    this.exaggeration = 1;
    this.hidden = new Set();
    this.estimates = null;
    this.bias = null;
    this.trial = null;
    this.order = null;
    this.sweep = 0;
    this.animate = true;

    this.buildStatic();
    this.trialGroup = new THREE.Group();
    this.axesGroup = new THREE.Group();
    this.biasGroup = new THREE.Group();
    this.scene.add(this.trialGroup, this.axesGroup, this.biasGroup);

    // The sweep runs only while the view is on screen; everything else renders on demand.
    this.visible = true;
    this.io = new IntersectionObserver((entries) => { this.visible = entries.some((e) => e.isIntersecting); if (this.visible) this.requestRender(); });
    this.io.observe(container);
    this.stage.resize();
    this.last = performance.now();
    const loop = (now) => {
      this.raf = requestAnimationFrame(loop);
      const dt = Math.min(0.1, (now - this.last) / 1000);
      this.last = now;
      if (this.visible && this.animate && this.trial) { this.sweep = (this.sweep + dt / SWEEP_SECONDS) % 2; this.showFrame(); }
    };
    this.raf = requestAnimationFrame(loop);
  }

  requestRender() { this.stage.requestRender(); }

  resize() { this.stage.resize(); }

  buildStatic() {
    const g = new THREE.Group();
    const black = new THREE.MeshStandardMaterial({ color: 0x111111, roughness: 0.6 });
    g.add(rod(new THREE.Vector3(0, 0, -AXIS_HALF_MM - 20), new THREE.Vector3(0, 0, AXIS_HALF_MM + 20), 1.6, black));
    const axisLabel = label('true axis', 'true');
    axisLabel.position.set(0, 0, AXIS_HALF_MM + 32);
    g.add(axisLabel);
    // The Eq. 3 planes (paper Fig. 2): normal to the true axis, 1 cm either side of the centre
    // unless setPlanes() moves them.
    this.planesGroup = new THREE.Group();
    g.add(this.planesGroup);
    this.planesMm = null;
    this.setPlanes(EQ3_PLANE_OFFSET_MM);
    // Bones: the thigh up (+y), the shank down (−y), turned by the frame's angle in showFrame().
    const bone = new THREE.MeshStandardMaterial({ color: BONE_COLOUR, roughness: 0.9, transparent: true, opacity: 0.55 });
    g.add(rod(new THREE.Vector3(0, 18, 0), new THREE.Vector3(0, 200, 0), 11, bone));
    this.shank = new THREE.Group();
    this.shank.add(rod(new THREE.Vector3(0, -18, 0), new THREE.Vector3(0, -230, 0), 10, bone));
    g.add(this.shank);
    const refLabel = label('reference segment (thigh)', 'seg');
    refLabel.position.set(0, 212, 0);
    g.add(refLabel);
    this.movLabel = label('moving segment (shank)', 'seg');
    this.movLabel.position.set(0, -245, 0);
    this.shank.add(this.movLabel);
    this.scene.add(g);
    this.staticGroup = g;
  }

  /** Draws the Eq. 3 planes at ±mm from the joint centre (and the axes' crossings there). */
  setPlanes(mm) {
    if (mm === this.planesMm) return;
    this.planesMm = mm;
    disposeTree(this.planesGroup);
    this.planesGroup.clear();
    const planeMat = new THREE.MeshBasicMaterial({ color: 0x8ea0b8, transparent: true, opacity: 0.22, side: THREE.DoubleSide, depthWrite: false });
    const ringMat = new THREE.LineBasicMaterial({ color: 0x8ea0b8 });
    for (const h of [-mm, mm]) {
      const disc = new THREE.Mesh(new THREE.CircleGeometry(40, 48), planeMat);
      disc.position.z = h;
      this.planesGroup.add(disc);
      const ring = new THREE.LineLoop(new THREE.BufferGeometry().setFromPoints(
        Array.from({ length: 48 }, (_, i) => new THREE.Vector3(40 * Math.cos((i / 48) * 2 * Math.PI), 40 * Math.sin((i / 48) * 2 * Math.PI), h))), ringMat);
      this.planesGroup.add(ring);
    }
    const planeLabel = label(`Eq. 3 planes, ±${mm} mm`, 'plane');
    planeLabel.position.set(0, -46, mm);
    this.planesGroup.add(planeLabel);
    if (this.estimates) this.drawAxes();
    this.requestRender();
  }

  /**
   * The bias from the liveTrial request (null: none): each further trial's SARA axis crossing the
   * joint's plane (small dots), their mean (a ring, with the mean axis through it parallel to the
   * true one) and an arrow from the true axis to the mean — the systematic shift toward the noisy
   * cluster. Offsets are drawn at the view's exaggeration.
   */
  setBias(bias) {
    this.bias = bias;
    this.drawBias();
  }

  drawBias() {
    disposeTree(this.biasGroup);
    this.biasGroup.clear();
    const b = this.bias;
    if (!b || !b.crossings.length || this.hidden.has('sara')) { this.requestRender(); return; }
    const k = this.exaggeration;
    const sara = METHODS.find((m) => m.id === 'sara');
    const dotMat = new THREE.MeshBasicMaterial({ color: sara.colour, transparent: true, opacity: 0.55 });
    const dot = new THREE.SphereGeometry(1.3, 8, 6);
    for (const [x, y] of b.crossings) {
      const p = new THREE.Vector3(k * x, k * y, 0);
      if (p.length() > VIEW_RADIUS_MM) continue;
      const d = new THREE.Mesh(dot, dotMat);
      d.position.copy(p);
      this.biasGroup.add(d);
    }
    const mean = new THREE.Vector3(k * b.meanCrossing[0], k * b.meanCrossing[1], 0);
    if (mean.length() < VIEW_RADIUS_MM) {
      const black = new THREE.MeshBasicMaterial({ color: 0x111111 });
      const len = mean.length();
      if (len > 3) {
        const dir = mean.clone().divideScalar(len);
        const shaft = mean.clone().addScaledVector(dir, -6);
        this.biasGroup.add(rod(new THREE.Vector3(0, 0, 0), shaft, 0.8, black));
        const head = new THREE.Mesh(new THREE.ConeGeometry(2.6, 7, 12), black);
        head.position.copy(shaft).addScaledVector(dir, 3.5);
        head.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir);
        this.biasGroup.add(head);
      }
      const ring = new THREE.Mesh(new THREE.TorusGeometry(3.2, 0.6, 8, 24), black);
      ring.position.copy(mean);
      this.biasGroup.add(ring);
      const meanAxis = new THREE.MeshBasicMaterial({ color: sara.colour, transparent: true, opacity: 0.5 });
      this.biasGroup.add(rod(mean.clone().setZ(-AXIS_HALF_MM), mean.clone().setZ(AXIS_HALF_MM), 0.7, meanAxis));
      const tag = label(`mean SARA axis (${b.crossings.length} trials)`, 'bias');
      tag.position.copy(mean).setZ(-AXIS_HALF_MM - 14);  // at the lower end: the true axis is labelled at the upper
      this.biasGroup.add(tag);
    }
    this.requestRender();
  }

  /** The trial from the liveTrial request (markers in the design frame, angles per frame). */
  setTrial(v) {
    disposeTree(this.trialGroup);
    this.trialGroup.clear();
    this.trial = v;
    // The shank's bone points from the axis toward its cluster: −y, or +x when the layout is angled.
    this.shankBase = v.options?.layout === VALUE.layout.Angled ? Math.PI / 2 : 0;
    this.shownFrame = -1;
    const F = v.frames, M = v.markers, xyz = v.markersDesign;
    const ref = [], mov = [];
    for (let f = 0; f < F; f++)
      for (let m = 0; m < M; m++) {
        const i = (f * M + m) * 3;
        if (!Number.isFinite(xyz[i])) continue;
        (m < 4 ? ref : mov).push(xyz[i], xyz[i + 1], xyz[i + 2]);
      }
    const cloud = (arr, colour) => {
      const geo = new THREE.BufferGeometry();
      geo.setAttribute('position', new THREE.Float32BufferAttribute(arr, 3));
      return new THREE.Points(geo, new THREE.PointsMaterial({ color: colour, size: 2.2, sizeAttenuation: false, transparent: true, opacity: 0.45 }));
    };
    this.trialGroup.add(cloud(ref, REF_COLOUR), cloud(mov, MOV_COLOUR));
    const sphere = new THREE.SphereGeometry(4.5, 16, 12);
    const refMat = new THREE.MeshStandardMaterial({ color: REF_COLOUR, roughness: 0.4 });
    const movMat = new THREE.MeshStandardMaterial({ color: MOV_COLOUR, roughness: 0.4 });
    this.markerMeshes = Array.from({ length: M }, (_, m) => {
      const s = new THREE.Mesh(m === 0 ? sphere : sphere.clone(), m < 4 ? refMat : movMat);
      this.trialGroup.add(s);
      return s;
    });
    // Frames in order of their true angle: the sweep swings the shank smoothly through the RoM.
    this.order = Array.from({ length: F }, (_, f) => f).sort((a, b) => v.angleDeg[a] - v.angleDeg[b]);
    this.showFrame();
    this.requestRender();
  }

  showFrame() {
    const v = this.trial;
    if (!v || !this.order.length) return;
    const s = this.sweep < 1 ? this.sweep : 2 - this.sweep;
    const f = this.order[Math.min(this.order.length - 1, Math.floor(s * this.order.length))];
    if (f === this.shownFrame) return;
    this.shownFrame = f;
    const M = v.markers, xyz = v.markersDesign;
    for (let m = 0; m < M; m++) {
      const i = (f * M + m) * 3;
      const mesh = this.markerMeshes[m];
      mesh.visible = Number.isFinite(xyz[i]);
      if (mesh.visible) mesh.position.set(xyz[i], xyz[i + 1], xyz[i + 2]);
    }
    this.shank.rotation.z = this.shankBase + (v.angleDeg[f] * Math.PI) / 180;
    this.requestRender();
  }

  /** methods: the liveTrial methods [{ method, axis (design frame) | null, eq3Mm }]. */
  setEstimates(methods) {
    this.estimates = methods;
    this.drawAxes();
  }

  /** Draws each axis's offset from the true axis k times larger (k = 1: as it is). */
  setExaggeration(k) {
    this.exaggeration = k;
    this.drawAxes();
    this.drawBias();
  }

  setVisible(methodId, visible) {
    if (visible) this.hidden.delete(methodId); else this.hidden.add(methodId);
    this.drawAxes();
    this.drawBias();
  }

  setAnimate(on) {
    this.animate = on;
  }

  /** Which methods' axes fall outside the view (so the legend can say so). */
  offView() { return this.off ?? new Set(); }

  drawAxes() {
    disposeTree(this.axesGroup);
    this.axesGroup.clear();
    this.off = new Set();
    const k = this.exaggeration;
    const dot = new THREE.SphereGeometry(1.8, 10, 8);
    for (const est of this.estimates ?? []) {
      const style = METHODS.find((m) => m.id === est.method);
      if (!style || !est.axis || this.hidden.has(est.method)) continue;
      const scaled = (h) => {
        const c = crossingAtZ(est.axis, h);
        return c ? new THREE.Vector3(k * c[0], k * c[1], h) : null;
      };
      const a = scaled(-AXIS_HALF_MM), b = scaled(AXIS_HALF_MM);
      const clipped = a && b ? clipToSphere(a, b, VIEW_RADIUS_MM) : null;
      if (!clipped) { this.off.add(est.method); continue; }
      const mat = new THREE.MeshStandardMaterial({ color: style.colour, roughness: 0.5 });
      this.axesGroup.add(rod(clipped[0], clipped[1], est.method === 'sara' ? 1.3 : 0.95, mat));
      for (const h of [-this.planesMm, this.planesMm]) {
        const p = scaled(h);
        if (p && p.length() < VIEW_RADIUS_MM) {
          const d = new THREE.Mesh(dot, mat);
          d.position.copy(p);
          this.axesGroup.add(d);
        }
      }
    }
    this.requestRender();
  }

  /** Back to the starting camera. */
  resetCamera() {
    this.camera.position.set(...HOME_CAMERA);
    this.controls.target.set(...HOME_TARGET);
    this.controls.update();
    this.requestRender();
  }

  dispose() {
    cancelAnimationFrame(this.raf);
    this.io.disconnect();
    disposeTree(this.scene);
    this.stage.dispose();
    this.labels.domElement.remove();
  }
}
