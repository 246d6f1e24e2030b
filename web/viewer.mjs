// three.js viewer: one mesh, vertex colors, OrbitControls, on-demand rendering.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const NEUTRAL = new THREE.Color(0xc9c2b8); // sRGB; converted to linear by three.js ColorManagement

export class Viewer {
  /**
   * @param {HTMLCanvasElement} canvas
   * @param {{ onRender?: () => void }} [opts]
   * Throws when no WebGL context can be created.
   */
  constructor(canvas, opts = {}) {
    this.canvas = canvas;
    this.onRender = opts.onRender ?? (() => {});
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, alpha: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(0x000000, 0); // the CSS background shows through

    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(35, 1, 0.01, 100);
    this.scene.add(this.camera);
    this.scene.add(new THREE.HemisphereLight(0xf4f6ff, 0x3a3530, 1.35));
    const key = new THREE.DirectionalLight(0xffffff, 1.9);
    key.position.set(-1.0, 1.4, 2.0); // relative to the camera: a head light from the upper left
    this.camera.add(key);
    const rim = new THREE.DirectionalLight(0xbfd0ff, 0.5);
    rim.position.set(1.5, -0.3, -1.0);
    this.camera.add(rim);

    this.material = new THREE.MeshStandardMaterial({
      vertexColors: true, roughness: 0.62, metalness: 0.0, side: THREE.DoubleSide,
    });
    this.mesh = null;

    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = false;
    this.controls.screenSpacePanning = true;
    this.controls.addEventListener('change', () => this.requestRender());

    this.home = { radius: 1, target: new THREE.Vector3() };
    this.resetView();

    this.pending = false;
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(canvas.parentElement ?? canvas);
    this.resize();
  }

  resize() {
    const el = this.canvas;
    const w = Math.max(1, el.clientWidth), h = Math.max(1, el.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  requestRender() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.renderer.render(this.scene, this.camera);
      this.onRender();
    });
  }

  /** Builds a BufferGeometry (with a neutral color attribute) from engine geometry. */
  static makeGeometry({ positions, indices }) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    g.setIndex(new THREE.BufferAttribute(indices, 1));
    g.computeVertexNormals();
    const n = positions.length / 3;
    const colors = new Float32Array(n * 3);
    for (let i = 0; i < n; i++) {
      colors[i * 3] = NEUTRAL.r; colors[i * 3 + 1] = NEUTRAL.g; colors[i * 3 + 2] = NEUTRAL.b;
    }
    g.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    g.computeBoundingSphere();
    return g;
  }

  static resetColors(geometry) {
    const c = geometry.getAttribute('color');
    for (let i = 0; i < c.count; i++) c.setXYZ(i, NEUTRAL.r, NEUTRAL.g, NEUTRAL.b);
    c.needsUpdate = true;
  }

  /** Shows geometry (replacing the current mesh); refits the view when `fit` is true. */
  setGeometry(geometry, fit = true) {
    if (this.mesh) this.scene.remove(this.mesh);
    this.mesh = new THREE.Mesh(geometry, this.material);
    this.scene.add(this.mesh);
    if (fit) this.fit(geometry);
    this.requestRender();
  }

  colorsChanged() {
    if (this.mesh) this.mesh.geometry.getAttribute('color').needsUpdate = true;
    this.requestRender();
  }

  fit(geometry) {
    const s = geometry.boundingSphere;
    const r = s && s.radius > 0 && Number.isFinite(s.radius) ? s.radius : 1;
    this.home.radius = r;
    this.home.target.copy(s ? s.center : new THREE.Vector3());
    this.resetView();
  }

  // Distance at which a sphere of radius r fits the view in both directions.
  homeDistance(r) {
    const vfov = (this.camera.fov * Math.PI) / 180;
    const hfov = 2 * Math.atan(Math.tan(vfov / 2) * this.camera.aspect);
    return (r / Math.sin(Math.min(vfov, hfov) / 2)) * 1.05;
  }

  resetView() {
    const r = this.home.radius;
    const dist = this.homeDistance(r);
    const dir = new THREE.Vector3(0.55, 0.38, 1.0).normalize();
    this.camera.position.copy(this.home.target).addScaledVector(dir, dist);
    this.controls.target.copy(this.home.target);
    this.camera.near = Math.max(dist / 1000, r / 100);
    this.camera.far = dist + r * 20;
    this.controls.minDistance = r * 0.05;
    this.controls.maxDistance = dist * 20;
    this.camera.up.set(0, 1, 0);
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.requestRender();
  }
}
