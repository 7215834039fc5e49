// One three.js stage for both 3D views (the app's Viewer and teaching mode's LiveView): the
// renderer in its container, a perspective camera, OrbitControls, lights, resize with the
// container, render on demand (at most once per animation frame) and dispose(). What is drawn
// is the view's business; the stage only owns the scaffolding every view needs.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

export class Stage {
  /**
   * container: the element the canvas goes into. options: { clearColor, fov, near, far,
   * preserveDrawingBuffer (for toDataURL), prepend (canvas first in the container),
   * onResize(w, h) and afterRender() hooks (e.g. a CSS2D label layer) }.
   */
  constructor(container, options = {}) {
    const { clearColor = 0xffffff, fov = 40, near = 1, far = 1e5, preserveDrawingBuffer = false, prepend = false } = options;
    this.container = container;
    this.onResize = options.onResize ?? (() => {});
    this.afterRender = options.afterRender ?? (() => {});
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.renderer.setClearColor(clearColor);
    if (prepend) container.prepend(this.renderer.domElement); else container.append(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(fov, 1, near, far);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.requestRender());
    this.pending = false;
    this.disposed = false;
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
  }

  /** Adds lights: [ambient | hemisphere light, directional light] as the view asks. */
  addLights(...lights) {
    for (const l of lights) this.scene.add(l);
  }

  /** Width and height of the container in CSS pixels (at least 1, so a hidden view has a size). */
  size() {
    return [this.container.clientWidth || 1, this.container.clientHeight || 1];
  }

  resize() {
    if (this.disposed) return;
    const [w, h] = this.size();
    this.renderer.setSize(w, h, true);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.onResize(w, h);
    this.requestRender();
  }

  /** Renders once at the next animation frame, however often it is asked in between. */
  requestRender() {
    if (this.pending || this.disposed) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.render(); });
  }

  /** Renders now. */
  render() {
    if (this.disposed) return;
    this.renderer.render(this.scene, this.camera);
    this.afterRender();
  }

  /** Frees the GPU side of the scene (geometries and materials not marked userData.shared) and the renderer. */
  dispose() {
    this.disposed = true;
    this.resizeObserver.disconnect();
    this.controls.dispose();
    this.scene.traverse((o) => {
      o.geometry?.dispose();
      const mats = Array.isArray(o.material) ? o.material : o.material ? [o.material] : [];
      for (const m of mats) if (!m.userData?.shared) m.dispose();
    });
    this.renderer.dispose();
    this.renderer.domElement.remove();
  }
}
