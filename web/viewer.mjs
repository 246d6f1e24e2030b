// three.js viewer: one or more meshes ("slots", e.g. a source and a target side by side), vertex
// colors, a scalar field (1D colormap texture with isolines) or a checkerboard of transferred
// coordinates, marker dots, OrbitControls (linkable between two viewers), on-demand rendering,
// click and hover picking of vertices, projection of points for overlays.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { fieldTextureRGBA, FIELD_UNREACHABLE_U, fieldU } from './colormap.mjs';

const NEUTRAL = new THREE.Color(0xc9c2b8); // sRGB; converted to linear by three.js ColorManagement
const CLICK_SLOP = 5; // px a pointer may move between down and up and still count as a click

export class Viewer {
  static CHECKER_SCALE = 12; // checker squares per source bounding-box diagonal
  /**
   * @param {HTMLCanvasElement} canvas
   * @param {{ onRender?: () => void, onPick?: (hit, ev) => void, onHover?: (hit) => void,
   *   hoverActive?: () => boolean, onViewChange?: (viewer) => void }} [opts]  hoverActive: whether
   *   hovering needs a pick at all; onViewChange: after the camera moved (not by copyViewFrom), for
   *   linked views
   * Throws when no WebGL context can be created.
   */
  constructor(canvas, opts = {}) {
    this.canvas = canvas;
    this.onRender = opts.onRender ?? (() => {});
    this.onPick = opts.onPick ?? null;
    this.onHover = opts.onHover ?? null;
    this.hoverActive = opts.hoverActive ?? (() => true);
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
    // Scalar fields: the value goes into uv.x and is looked up per fragment in a 1D colormap
    // texture, so isolines stay crisp inside triangles.
    const tex = new THREE.DataTexture(fieldTextureRGBA(), fieldTextureRGBA().length / 4, 1, THREE.RGBAFormat);
    tex.colorSpace = THREE.SRGBColorSpace;
    tex.magFilter = THREE.LinearFilter;
    tex.minFilter = THREE.LinearFilter;
    tex.generateMipmaps = false;
    tex.wrapS = tex.wrapT = THREE.ClampToEdgeWrapping;
    tex.needsUpdate = true;
    this.fieldMaterial = new THREE.MeshStandardMaterial({
      map: tex, roughness: 0.62, metalness: 0.0, side: THREE.DoubleSide,
    });
    // Checkerboard transfer: a solid checker of the per-vertex 'srcpos' attribute (normalized
    // source positions; on the target, those of its mapped source vertex), evaluated per
    // fragment so that the squares stay crisp; optionally modulating the vertex colors.
    this.checkerMaterial = Viewer.checkerMaterial(true);
    this.checkerPlainMaterial = Viewer.checkerMaterial(false);
    this.markerGeometry = new THREE.IcosahedronGeometry(1, 2);
    this.slots = []; // { mesh: THREE.Mesh, markers: Map(name -> THREE.InstancedMesh) }
    this.mesh = null; // slot 0's mesh (kept for compatibility)

    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = false;
    this.controls.screenSpacePanning = true;
    this.onViewChange = opts.onViewChange ?? null; // (viewer) after the user (or resetView) moved the camera
    this.syncing = false;
    this.controls.addEventListener('change', () => {
      this.requestRender();
      if (!this.syncing) this.onViewChange?.(this);
    });

    this.home = { radius: 1, target: new THREE.Vector3(), distance: null };
    this.resetView();

    this.raycaster = new THREE.Raycaster();
    this.wirePointer();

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
    g.setAttribute('color', new THREE.BufferAttribute(Viewer.neutralColors(n), 3));
    g.computeBoundingSphere();
    return g;
  }

  static neutralColors(n) {
    const colors = new Float32Array(n * 3);
    for (let i = 0; i < n; i++) {
      colors[i * 3] = NEUTRAL.r; colors[i * 3 + 1] = NEUTRAL.g; colors[i * 3 + 2] = NEUTRAL.b;
    }
    return colors;
  }

  /**
   * A geometry sharing the triangles (and, unless ownPositions, positions and normals) of
   * `geometry`, with its own neutral color attribute: the same mesh shown twice with other colors,
   * or a copy whose vertices move (ownPositions).
   */
  static derivedGeometry(geometry, { ownPositions = false } = {}) {
    const g = new THREE.BufferGeometry();
    const pos = geometry.getAttribute('position');
    if (ownPositions) {
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(pos.array), 3));
      g.setAttribute('normal', new THREE.BufferAttribute(new Float32Array(geometry.getAttribute('normal').array), 3));
    } else {
      g.setAttribute('position', pos);
      g.setAttribute('normal', geometry.getAttribute('normal'));
    }
    g.setIndex(geometry.getIndex());
    g.setAttribute('color', new THREE.BufferAttribute(Viewer.neutralColors(pos.count), 3));
    g.boundingSphere = geometry.boundingSphere.clone();
    return g;
  }

  static resetColors(geometry) {
    const c = geometry.getAttribute('color');
    for (let i = 0; i < c.count; i++) c.setXYZ(i, NEUTRAL.r, NEUTRAL.g, NEUTRAL.b);
    c.needsUpdate = true;
  }

  /**
   * Writes a scalar field for the field material: t[i] in [0, 1] (clamped), non-finite = unreachable
   * (gray).
   */
  static setField(geometry, t) {
    const n = geometry.getAttribute('position').count;
    let uv = geometry.getAttribute('uv');
    if (!uv || uv.count !== n) {
      uv = new THREE.BufferAttribute(new Float32Array(2 * n), 2);
      geometry.setAttribute('uv', uv);
    }
    const a = uv.array;
    for (let i = 0; i < n; i++) {
      a[2 * i] = Number.isFinite(t[i]) ? fieldU(t[i]) : FIELD_UNREACHABLE_U;
      a[2 * i + 1] = 0.5;
    }
    uv.needsUpdate = true;
  }

  /** Shows one geometry (replacing whatever is shown); refits the view when `fit` is true. */
  setGeometry(geometry, fit = true) {
    this.setSlots([{ geometry }], fit);
  }

  /**
   * Shows several geometries: [{ geometry, offset?: [x, y, z] }]. Refits to all of them (or to
   * `fitSphere` {center: [x,y,z], radius}) when `fit`.
   */
  setSlots(list, fit = true, fitSphere = null) {
    for (const s of this.slots) {
      this.scene.remove(s.mesh);
      for (const m of s.markers.values()) m.dispose();
    }
    this.slots = list.map(({ geometry, offset }) => {
      const mesh = new THREE.Mesh(geometry, this.material);
      if (offset) mesh.position.set(offset[0], offset[1], offset[2]);
      this.scene.add(mesh);
      mesh.updateMatrixWorld(true);
      return { mesh, markers: new Map() };
    });
    this.mesh = this.slots[0]?.mesh ?? null;
    if (fit) {
      if (fitSphere) this.fitSphere(new THREE.Vector3(...fitSphere.center), fitSphere.radius);
      else this.fitSlots();
    }
    this.requestRender();
  }

  /** Offsets that put two geometries side by side along x (a left of b), centered at the origin. */
  static sideBySide(a, b) {
    const sa = a.boundingSphere, sb = b.boundingSphere;
    const gap = 0.12 * (sa.radius + sb.radius);
    const xa = -(sa.radius + gap / 2), xb = sb.radius + gap / 2;
    const shift = (xa + xb) / 2; // keep the pair centered
    return [
      [xa - shift - sa.center.x, -sa.center.y, -sa.center.z],
      [xb - shift - sb.center.x, -sb.center.y, -sb.center.z],
    ];
  }

  /**
   * 'vertex' (vertex colors), 'field' (Viewer.setField values), 'checker' (vertex colors times a
   * checkerboard of the 'srcpos' attribute) or 'checker-plain' (the checkerboard alone) for a slot.
   */
  setSlotMaterial(slot, kind) {
    const s = this.slots[slot];
    if (!s) return;
    s.mesh.material = kind === 'field' ? this.fieldMaterial : kind === 'checker' ? this.checkerMaterial
      : kind === 'checker-plain' ? this.checkerPlainMaterial : this.material;
    this.requestRender();
  }

  static checkerMaterial(useColor) {
    const m = new THREE.MeshStandardMaterial({
      vertexColors: true, roughness: 0.62, metalness: 0.0, side: THREE.DoubleSide,
    });
    m.onBeforeCompile = (shader) => {
      shader.uniforms.uCheckerScale = { value: Viewer.CHECKER_SCALE };
      shader.uniforms.uUseColor = { value: useColor ? 1 : 0 };
      shader.vertexShader = shader.vertexShader
        .replace('#include <common>', '#include <common>\nattribute vec3 srcpos;\nvarying vec3 vSrcpos;')
        .replace('#include <begin_vertex>', '#include <begin_vertex>\nvSrcpos = srcpos;');
      shader.fragmentShader = shader.fragmentShader
        .replace('#include <common>', '#include <common>\nvarying vec3 vSrcpos;\nuniform float uCheckerScale;\nuniform float uUseColor;')
        .replace('#include <color_fragment>', [
          '#include <color_fragment>',
          'vec3 cq = floor(vSrcpos * uCheckerScale);',
          'float cc = mod(cq.x + cq.y + cq.z, 2.0);',
          'vec3 cbase = uUseColor > 0.5 ? diffuseColor.rgb : vec3(0.78);',
          'diffuseColor.rgb = cbase * mix(0.22, 1.0, cc);',
        ].join('\n'));
    };
    m.customProgramCacheKey = () => 'meshmatch-checker';
    return m;
  }

  /**
   * Sets the 'srcpos' attribute of a geometry (checkerboard coordinates): srcpos[j] = normalized
   * position of source vertex map[j] (map: null for the identity), normalized by the source's
   * bounding box (centre, diagonal). With `points` ({ faces, barycentric, indices }: vertex j's
   * point on source face faces[j] at barycentric[3j..3j+2] of its corners indices[3·faces[j] + c],
   * engine.match's targetToSourcePoints and the source's triangles) the position of that point
   * instead, so the checkerboard follows the map between source vertices too.
   */
  static setCheckerCoords(geometry, sourcePositions, map = null, points = null) {
    const n = geometry.getAttribute('position').count;
    let attr = geometry.getAttribute('srcpos');
    if (!attr || attr.count !== n) {
      attr = new THREE.BufferAttribute(new Float32Array(3 * n), 3);
      geometry.setAttribute('srcpos', attr);
    }
    const m = sourcePositions.length / 3;
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < m; i++) for (let c = 0; c < 3; c++) {
      const x = sourcePositions[3 * i + c];
      if (x < lo[c]) lo[c] = x;
      if (x > hi[c]) hi[c] = x;
    }
    const diag = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) || 1;
    const mid = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    const a = attr.array;
    const P = points && points.faces?.length === n ? points : null;
    const I = P?.indices, nf = I ? I.length / 3 : 0;
    for (let j = 0; j < n; j++) {
      const f = P ? P.faces[j] : -1;
      if (P && f >= 0 && f < nf) {
        const w = P.barycentric;
        for (let c = 0; c < 3; c++) {
          const x = w[3 * j] * sourcePositions[3 * I[3 * f] + c] + w[3 * j + 1] * sourcePositions[3 * I[3 * f + 1] + c] +
            w[3 * j + 2] * sourcePositions[3 * I[3 * f + 2] + c];
          a[3 * j + c] = (x - mid[c]) / diag;
        }
        continue;
      }
      const i = map ? map[j] : j;
      for (let c = 0; c < 3; c++) a[3 * j + c] = i >= 0 && i < m ? (sourcePositions[3 * i + c] - mid[c]) / diag : 0;
    }
    attr.needsUpdate = true;
  }

  colorsChanged(slot = null) {
    for (const [i, s] of this.slots.entries()) {
      if (slot !== null && i !== slot) continue;
      s.mesh.geometry.getAttribute('color').needsUpdate = true;
      const uv = s.mesh.geometry.getAttribute('uv');
      if (uv) uv.needsUpdate = true;
    }
    this.requestRender();
  }

  /** After moving a slot's vertices: normals, bounds, upload. */
  positionsChanged(slot) {
    const s = this.slots[slot];
    if (!s) return;
    const g = s.mesh.geometry;
    g.getAttribute('position').needsUpdate = true;
    g.computeVertexNormals();
    this.requestRender();
  }

  /**
   * Marker dots on a slot's mesh (in its local coordinates): name identifies the set (replaced on
   * each call); points: array of [x, y, z]; colors: one THREE-compatible color or an array of
   * sRGB hex numbers (one per point); size: radius relative to the mesh's bounding radius.
   */
  setMarkers(slot, name, points, colors = 0xffffff, size = 0.012) {
    const s = this.slots[slot];
    if (!s) return;
    const old = s.markers.get(name);
    if (old) {
      s.mesh.remove(old);
      old.dispose();
      s.markers.delete(name);
    }
    if (points && points.length) {
      const material = new THREE.MeshStandardMaterial({ roughness: 0.4, metalness: 0.0, color: 0xffffff });
      const inst = new THREE.InstancedMesh(this.markerGeometry, material, points.length);
      const r = size * (s.mesh.geometry.boundingSphere?.radius || 1);
      const m = new THREE.Matrix4();
      const c = new THREE.Color();
      for (let i = 0; i < points.length; i++) {
        m.makeScale(r, r, r).setPosition(points[i][0], points[i][1], points[i][2]);
        inst.setMatrixAt(i, m);
        c.set(Array.isArray(colors) ? colors[i % colors.length] : colors);
        inst.setColorAt(i, c);
      }
      inst.instanceMatrix.needsUpdate = true;
      if (inst.instanceColor) inst.instanceColor.needsUpdate = true;
      inst.raycast = () => {}; // markers are never picked
      inst.renderOrder = 1;
      s.mesh.add(inst);
      s.markers.set(name, inst);
    }
    this.requestRender();
  }

  clearMarkers(slot, name) { this.setMarkers(slot, name, null); }

  /**
   * Client coordinates of a local point of a slot: { x, y, inFront } (inFront: in the view
   * frustum's depth range), without any occlusion test; null for a missing slot.
   */
  project(slot, point) {
    const s = this.slots[slot];
    if (!s) return null;
    const p = new THREE.Vector3(point[0], point[1], point[2]).add(s.mesh.position);
    this.camera.updateMatrixWorld();
    const q = p.project(this.camera);
    const rect = this.canvas.getBoundingClientRect();
    return { x: rect.left + ((q.x + 1) / 2) * rect.width, y: rect.top + ((1 - q.y) / 2) * rect.height,
      inFront: q.z >= -1 && q.z <= 1 };
  }

  /** Whether a local point of a slot is hidden behind the surface (one raycast). */
  occluded(slot, point) {
    const s = this.slots[slot];
    if (!s) return true;
    const p = new THREE.Vector3(point[0], point[1], point[2]).add(s.mesh.position);
    this.camera.updateMatrixWorld();
    const dir = p.clone().sub(this.camera.position);
    const dist = dir.length();
    this.raycaster.set(this.camera.position, dir.normalize());
    const hits = this.raycaster.intersectObject(s.mesh, false);
    if (!hits.length) return false;
    return hits[0].distance < dist - 0.02 * (s.mesh.geometry.boundingSphere?.radius || 1);
  }

  /**
   * Puts this camera where `other`'s is, relative to each viewer's home view (target and
   * radius): linked cameras of two side-by-side views. Does not call onViewChange.
   */
  copyViewFrom(other) {
    const k = this.home.radius / (other.home.radius || 1);
    const offset = other.camera.position.clone().sub(other.controls.target).multiplyScalar(k);
    const target = other.controls.target.clone().sub(other.home.target).multiplyScalar(k).add(this.home.target);
    this.syncing = true;
    this.controls.target.copy(target);
    this.camera.position.copy(target).add(offset);
    this.camera.up.copy(other.camera.up);
    this.camera.near = other.camera.near * k;
    this.camera.far = other.camera.far * k;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.syncing = false;
    this.requestRender();
  }

  fit(geometry) {
    const s = geometry.boundingSphere;
    const r = s && s.radius > 0 && Number.isFinite(s.radius) ? s.radius : 1;
    this.fitSphere(s ? s.center : new THREE.Vector3(), r);
  }

  fitSlots() {
    if (this.slots.length === 0) return;
    if (this.slots.length === 1 && this.slots[0].mesh.position.lengthSq() === 0) {
      this.fit(this.slots[0].mesh.geometry);
      return;
    }
    // Several meshes side by side along x: fit the box of their bounding spheres, x against the
    // horizontal field of view and the other extents against the vertical one.
    const box = new THREE.Box3();
    for (const s of this.slots) {
      const bs = s.mesh.geometry.boundingSphere;
      const c = bs.center.clone().add(s.mesh.position);
      box.expandByPoint(c.clone().addScalar(bs.radius));
      box.expandByPoint(c.clone().addScalar(-bs.radius));
    }
    const center = box.getCenter(new THREE.Vector3());
    const half = box.getSize(new THREE.Vector3()).multiplyScalar(0.5);
    let r = 0;
    for (const s of this.slots) {
      const bs = s.mesh.geometry.boundingSphere;
      r = Math.max(r, bs.center.clone().add(s.mesh.position).distanceTo(center) + bs.radius);
    }
    const vfov = (this.camera.fov * Math.PI) / 180;
    const hfov = 2 * Math.atan(Math.tan(vfov / 2) * this.camera.aspect);
    const dist = Math.max(half.x / Math.sin(hfov / 2), Math.max(half.y, half.z) / Math.sin(vfov / 2)) * 1.15;
    this.fitSphere(center, r, Math.min(dist, this.homeDistance(r)));
  }

  /** Home view: looking at `center`, from `distance` (default: so that the sphere fits). */
  fitSphere(center, radius, distance = null) {
    this.home.radius = radius > 0 && Number.isFinite(radius) ? radius : 1;
    this.home.distance = distance > 0 && Number.isFinite(distance) ? distance : null;
    this.home.target.copy(center);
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
    const dist = this.home.distance ?? this.homeDistance(r);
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

  // ------------------------------------------------------------------ picking
  /** The vertex under client coordinates: { slot, vertex, point: [x,y,z] (local) } or null. */
  pick(clientX, clientY) {
    if (this.slots.length === 0) return null;
    const rect = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.camera.updateMatrixWorld();
    this.raycaster.setFromCamera(ndc, this.camera);
    const meshes = this.slots.map((s) => s.mesh);
    const hits = this.raycaster.intersectObjects(meshes, false);
    const hit = hits.find((h) => h.face);
    if (!hit) return null;
    const slot = meshes.indexOf(hit.object);
    const local = hit.object.worldToLocal(hit.point.clone());
    const pos = hit.object.geometry.getAttribute('position');
    let best = -1, bestD = Infinity;
    for (const v of [hit.face.a, hit.face.b, hit.face.c]) {
      const d = local.distanceToSquared(new THREE.Vector3(pos.getX(v), pos.getY(v), pos.getZ(v)));
      if (d < bestD) { bestD = d; best = v; }
    }
    return { slot, vertex: best, point: [local.x, local.y, local.z] };
  }

  /**
   * Client coordinates of a vertex of a slot, or null when it is off screen or hidden behind the
   * surface (for tests and tooltips).
   */
  screenOf(slot, vertex) {
    const s = this.slots[slot];
    if (!s) return null;
    const pos = s.mesh.geometry.getAttribute('position');
    if (!(vertex >= 0 && vertex < pos.count)) return null;
    const p = new THREE.Vector3(pos.getX(vertex), pos.getY(vertex), pos.getZ(vertex)).add(s.mesh.position);
    this.camera.updateMatrixWorld();
    const q = p.clone().project(this.camera);
    if (q.z < -1 || q.z > 1 || Math.abs(q.x) > 1 || Math.abs(q.y) > 1) return null;
    const rect = this.canvas.getBoundingClientRect();
    const x = rect.left + ((q.x + 1) / 2) * rect.width, y = rect.top + ((1 - q.y) / 2) * rect.height;
    const hit = this.pick(x, y);
    if (!hit || hit.slot !== slot) return null;
    const h = new THREE.Vector3(...hit.point).add(s.mesh.position);
    if (h.distanceTo(p) > 0.02 * (s.mesh.geometry.boundingSphere?.radius || 1)) return null; // occluded
    return { x, y };
  }

  wirePointer() {
    const el = this.canvas;
    let down = null;
    el.addEventListener('pointerdown', (ev) => {
      down = ev.button === 0 ? { x: ev.clientX, y: ev.clientY } : null;
    });
    el.addEventListener('pointerup', (ev) => {
      if (!down || ev.button !== 0) return;
      const moved = Math.hypot(ev.clientX - down.x, ev.clientY - down.y);
      down = null;
      if (moved > CLICK_SLOP || !this.onPick) return;
      this.onPick(this.pick(ev.clientX, ev.clientY), ev);
    });
    let hoverPending = false, last = null;
    el.addEventListener('pointermove', (ev) => {
      if (!this.onHover || ev.buttons !== 0 || !this.hoverActive()) return;
      last = { x: ev.clientX, y: ev.clientY };
      if (hoverPending) return;
      hoverPending = true;
      requestAnimationFrame(() => {
        hoverPending = false;
        if (last) this.onHover(this.pick(last.x, last.y));
      });
    });
    el.addEventListener('pointerleave', () => {
      last = null;
      this.onHover?.(null);
    });
  }
}
