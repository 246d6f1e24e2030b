#!/usr/bin/env node
// Generates the default mesh pair shown by the web page: a procedural four-legged creature in a
// rest pose (A) and an articulated pose (B) with the same connectivity (vertex i <-> vertex i).
//
// How: a coarse quad "cage" is box-modelled (a body box with extruded legs, neck, head, ears and
// tail), posed by rotating cage vertices about joints (ring vertices at a joint get half the angle),
// then both cages are Catmull-Clark subdivided twice with the same stencil and triangulated along
// the same diagonals. The result is a closed, 2-manifold, genus-0, consistently (outward) oriented
// triangle mesh without degenerate triangles; this script checks all of that before writing.
//
// Everything is computed here; no third-party data is used. Output is CC0 / public domain.
// Deterministic: the same script always writes the same bytes.
//
// Usage: node scripts/make_default_pair.mjs [OUTDIR]     (default: web/assets next to this script)

import { writeFileSync, mkdirSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const outDir = resolve(process.argv[2] ?? join(here, '..', 'web', 'assets'));

// ---------------------------------------------------------------- small vector helpers
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.hypot(a[0], a[1], a[2]);
const centroid = (pts) => mul(pts.reduce((s, p) => add(s, p), [0, 0, 0]), 1 / pts.length);

// Rotation of p about the axis (unit) through pivot by angle (Rodrigues).
function rotateAbout(p, pivot, axis, angle) {
  const v = sub(p, pivot);
  const c = Math.cos(angle), s = Math.sin(angle);
  const r = add(add(mul(v, c), mul(cross(axis, v), s)), mul(axis, dot(axis, v) * (1 - c)));
  return add(r, pivot);
}

// ---------------------------------------------------------------- cage construction
const P = []; // cage vertex positions
const Q = []; // cage quads (vertex index quadruples, counter-clockwise seen from outside)

// A box [x0,x1]x[y0,y1]x[z0,z1] split into nx*ny*nz cells; only its surface lattice is created.
function makeBox(x0, x1, y0, y1, z0, z1, nx, ny, nz) {
  const id = new Map();
  const vid = (i, j, k) => {
    const key = `${i},${j},${k}`;
    if (!id.has(key)) {
      id.set(key, P.length);
      P.push([x0 + ((x1 - x0) * i) / nx, y0 + ((y1 - y0) * j) / ny, z0 + ((z1 - z0) * k) / nz]);
    }
    return id.get(key);
  };
  const faceOf = {}; // faceOf[side] = 2D array of quad indices for later extrusion
  const emit = (side, corners, outward) => {
    let q = corners.map(([i, j, k]) => vid(i, j, k));
    const n = cross(sub(P[q[1]], P[q[0]]), sub(P[q[2]], P[q[0]]));
    if (dot(n, outward) < 0) q = [q[0], q[3], q[2], q[1]];
    Q.push(q);
    return Q.length - 1;
  };
  const sides = [
    // name, fixed axis, fixed value index, the two running axes, outward normal
    ['-x', 0, 0, 1, 2, [-1, 0, 0]], ['+x', 0, nx, 1, 2, [1, 0, 0]],
    ['-y', 1, 0, 0, 2, [0, -1, 0]], ['+y', 1, ny, 0, 2, [0, 1, 0]],
    ['-z', 2, 0, 0, 1, [0, 0, -1]], ['+z', 2, nz, 0, 1, [0, 0, 1]],
  ];
  const counts = [nx, ny, nz];
  for (const [name, fa, fv, a, b, out] of sides) {
    faceOf[name] = [];
    for (let u = 0; u < counts[a]; u++) {
      faceOf[name][u] = [];
      for (let w = 0; w < counts[b]; w++) {
        const c = (du, dw) => {
          const ijk = [0, 0, 0];
          ijk[fa] = fv; ijk[a] = u + du; ijk[b] = w + dw;
          return ijk;
        };
        faceOf[name][u][w] = emit(name, [c(0, 0), c(1, 0), c(1, 1), c(0, 1)], out);
      }
    }
  }
  return faceOf;
}

// Extrude quad f: its ring is copied, moved by `offset` and scaled by `scale` about its centroid;
// the quad becomes the cap and four side quads are added. Returns { ring, sides } where ring are the
// new vertex ids (in the cap's order) and sides[i] is the side quad on edge (ring_old[i], ring_old[i+1]).
function extrude(f, offset, scale = 1) {
  const old = Q[f];
  const c = centroid(old.map((v) => P[v]));
  const ring = old.map((v) => {
    P.push(add(add(c, mul(sub(P[v], c), scale)), offset));
    return P.length - 1;
  });
  const sides = [];
  for (let i = 0; i < 4; i++) {
    const a = old[i], b = old[(i + 1) % 4], a2 = ring[i], b2 = ring[(i + 1) % 4];
    Q.push([a, b, b2, a2]);
    sides.push(Q.length - 1);
  }
  Q[f] = ring.slice();
  return { ring, sides };
}

// A chain of extrusions from face f; steps = [[offset, scale], ...]. Returns the rings (ring 0 is the
// original face) and the side quads of every step.
function chain(f, steps) {
  const rings = [Q[f].slice()];
  const sides = [];
  for (const [off, sc] of steps) {
    const r = extrude(f, off, sc);
    rings.push(r.ring);
    sides.push(r.sides);
  }
  return { rings, sides, cap: f };
}

const quadNormal = (q) => {
  const n = cross(sub(P[q[2]], P[q[0]]), sub(P[q[3]], P[q[1]]));
  return mul(n, 1 / norm(n));
};
// Among the side quads, the one whose normal is closest to dir.
const sideFacing = (sides, dir) => sides.reduce((best, s) =>
  dot(quadNormal(Q[s]), dir) > dot(quadNormal(Q[best]), dir) ? s : best);

// Body: x is forward (head at +x), y is up, z is left/right. Units: roughly metres of a dog.
const NX = 6, NY = 2, NZ = 3;
const body = makeBox(-0.45, 0.45, 0.42, 0.74, -0.16, 0.16, NX, NY, NZ);
// Round the body's cross-section (square -> disc mapping, blended) and give it a chest: the cage
// is then less boxy after subdivision. Done before any extrusion, so all cage vertices are body ones.
for (const p of P) {
  const u = (p[1] - 0.58) / 0.16, w = p[2] / 0.16; // cross-section coordinates in [-1, 1]
  const du = u * Math.sqrt(1 - (w * w) / 2), dw = w * Math.sqrt(1 - (u * u) / 2);
  const t = 0.65; // how round
  const chest = 1 + 0.1 * Math.max(0, p[0] / 0.45); // a little bigger towards the front
  p[1] = 0.58 + 0.16 * chest * (u + (du - u) * t);
  p[2] = 0.16 * chest * (w + (dw - w) * t);
}

// Legs from the four corner cells of the bottom face (-y: running axes x (u) and z (w)).
const legSteps = [
  [[0, -0.05, 0], 1.0],   // 1 hip
  [[0, -0.15, 0], 0.85],  // 2 knee
  [[0, -0.13, 0], 0.8],   // 3 ankle
  [[0.01, -0.07, 0], 1.0],  // 4 foot
  [[0.01, -0.02, 0], 0.92],  // 5 sole
];
const legs = {
  FL: chain(body['-y'][NX - 1][NZ - 1], legSteps), // front left (+z)
  FR: chain(body['-y'][NX - 1][0], legSteps),
  BL: chain(body['-y'][0][NZ - 1], legSteps),
  BR: chain(body['-y'][0][0], legSteps),
};

// Neck and head from the upper middle cell of the front face (+x: running axes y (u), z (w)).
const neck = chain(body['+x'][NY - 1][1], [
  [[0.07, 0.06, 0], 0.95],  // 1 neck base
  [[0.07, 0.1, 0], 0.9],    // 2 neck top
  [[0.06, 0.05, 0], 1.55],  // 3 back of the head
  [[0.14, 0.0, 0], 1.0],    // 4 front of the head
  [[0.09, -0.03, 0], 0.62], // 5 snout
  [[0.03, -0.005, 0], 0.85], // 6 nose
]);
// Ears from the left and right side quads of the head segment (ring 3 -> ring 4).
const headSides = neck.sides[3];
const ears = [
  chain(sideFacing(headSides, [0, 0, 1]), [[[-0.02, 0.04, 0.05], 0.6], [[-0.02, 0.05, 0.04], 0.45]]),
  chain(sideFacing(headSides, [0, 0, -1]), [[[-0.02, 0.04, -0.05], 0.6], [[-0.02, 0.05, -0.04], 0.45]]),
];
// Tail from the upper middle cell of the back face (-x: running axes y, z).
const tail = chain(body['-x'][NY - 1][1], [
  [[-0.06, 0.02, 0], 0.8],
  [[-0.1, 0.03, 0], 0.8],
  [[-0.1, 0.02, 0], 0.85],
  [[-0.1, 0.0, 0], 0.85],
  [[-0.08, -0.01, 0], 0.7],
]);

// ---------------------------------------------------------------- posing the cage
// A joint sits at ring r of a chain: that ring turns by angle/2, everything downstream by angle,
// about the ring centroid (rest pose). Joints are applied leaf first, so composing is correct.
function downstream(ch, r, extra = []) {
  const s = new Set();
  for (let i = r + 1; i < ch.rings.length; i++) for (const v of ch.rings[i]) s.add(v);
  for (const e of extra) for (const ring of e.rings.slice(1)) for (const v of ring) s.add(v);
  return s;
}
const deg = Math.PI / 180;
const Z = [0, 0, 1], Y = [0, 1, 0], X = [1, 0, 0];
function joint(ch, r, axis, angleDeg, extra = []) {
  return { pivot: centroid(ch.rings[r].map((v) => P[v])), half: new Set(ch.rings[r]),
    full: downstream(ch, r, extra), axis, angle: angleDeg * deg };
}
const joints = [
  // front left leg lifted forward, lower leg folded back (a "paw up" pose)
  joint(legs.FL, 3, Z, -35), joint(legs.FL, 2, Z, -75), joint(legs.FL, 1, Z, 55),
  // back right leg stretched backwards
  joint(legs.BR, 2, Z, 25), joint(legs.BR, 1, Z, -22),
  // back left leg a little forward
  joint(legs.BL, 1, Z, 12),
  // head turned to the left and tilted down
  joint(neck, 3, Z, -12, ears), joint(neck, 2, Y, 20, ears), joint(neck, 1, Y, 18, ears),
  // tail curled up
  joint(tail, 4, Z, -25), joint(tail, 3, Z, -25), joint(tail, 2, Z, -22), joint(tail, 1, Z, -18),
];
function pose(rest) {
  const out = rest.map((p) => p.slice());
  for (const j of joints) {
    for (const v of j.full) out[v] = rotateAbout(out[v], j.pivot, j.axis, j.angle);
    for (const v of j.half) out[v] = rotateAbout(out[v], j.pivot, j.axis, j.angle / 2);
  }
  return out;
}

// ---------------------------------------------------------------- Catmull-Clark (closed quad meshes)
function catmullClark(pos, quads) {
  const nv = pos.length;
  const edgeId = new Map();
  const edges = []; // [a, b, f1, f2]
  const ekey = (a, b) => (a < b ? a * 1e7 + b : b * 1e7 + a);
  quads.forEach((q, f) => {
    for (let i = 0; i < 4; i++) {
      const a = q[i], b = q[(i + 1) % 4], k = ekey(a, b);
      if (!edgeId.has(k)) { edgeId.set(k, edges.length); edges.push([a, b, f, -1]); }
      else {
        const e = edges[edgeId.get(k)];
        if (e[3] !== -1) throw new Error('non-manifold edge in cage');
        e[3] = f;
      }
    }
  });
  for (const e of edges) if (e[3] === -1) throw new Error('boundary edge in cage');
  const fp = quads.map((q) => centroid(q.map((v) => pos[v])));
  const ep = edges.map(([a, b, f1, f2]) => mul(add(add(pos[a], pos[b]), add(fp[f1], fp[f2])), 0.25));
  const fSum = Array.from({ length: nv }, () => [0, 0, 0]);
  const rSum = Array.from({ length: nv }, () => [0, 0, 0]);
  const val = new Array(nv).fill(0);
  const fCnt = new Array(nv).fill(0);
  quads.forEach((q, f) => { for (const v of q) { fSum[v] = add(fSum[v], fp[f]); fCnt[v]++; } });
  for (const [a, b] of edges) {
    const m = mul(add(pos[a], pos[b]), 0.5);
    rSum[a] = add(rSum[a], m); rSum[b] = add(rSum[b], m); val[a]++; val[b]++;
  }
  const vp = pos.map((p, v) => {
    const n = val[v];
    if (n !== fCnt[v]) throw new Error('vertex is not a closed fan');
    const F = mul(fSum[v], 1 / n), R = mul(rSum[v], 1 / n);
    return mul(add(add(F, mul(R, 2)), mul(p, n - 3)), 1 / n);
  });
  const newPos = [...vp, ...ep, ...fp];
  const E0 = nv, F0 = nv + edges.length;
  const newQuads = [];
  quads.forEach((q, f) => {
    for (let i = 0; i < 4; i++) {
      const prev = q[(i + 3) % 4], cur = q[i], next = q[(i + 1) % 4];
      newQuads.push([cur, E0 + edgeId.get(ekey(cur, next)), F0 + f, E0 + edgeId.get(ekey(prev, cur))]);
    }
  });
  return { pos: newPos, quads: newQuads };
}

// ---------------------------------------------------------------- build both poses
const LEVELS = 2;
let A = { pos: P.map((p) => p.slice()), quads: Q.map((q) => q.slice()) };
let B = { pos: pose(P), quads: Q.map((q) => q.slice()) };
for (let l = 0; l < LEVELS; l++) { A = catmullClark(A.pos, A.quads); B = catmullClark(B.pos, B.quads); }
if (JSON.stringify(A.quads) !== JSON.stringify(B.quads)) throw new Error('connectivity differs');

// Triangulate each quad along its shorter diagonal in the rest pose; the same split for both poses.
const tris = [];
for (const [a, b, c, d] of A.quads) {
  if (norm(sub(A.pos[a], A.pos[c])) <= norm(sub(A.pos[b], A.pos[d]))) tris.push([a, b, c], [a, c, d]);
  else tris.push([a, b, d], [b, c, d]);
}

// ---------------------------------------------------------------- checks
function check(pos, tris, name) {
  const n = pos.length;
  const directed = new Set();
  const undirected = new Map();
  let minArea = Infinity, area = 0, vol6 = 0, minAngle = Infinity;
  for (const t of tris) {
    for (let i = 0; i < 3; i++) {
      const a = t[i], b = t[(i + 1) % 3];
      const dk = a * n + b;
      if (directed.has(dk)) throw new Error(`${name}: inconsistently oriented or non-manifold edge`);
      directed.add(dk);
      const uk = Math.min(a, b) * n + Math.max(a, b);
      undirected.set(uk, (undirected.get(uk) ?? 0) + 1);
    }
    const [p, q, r] = t.map((v) => pos[v]);
    const ar = norm(cross(sub(q, p), sub(r, p))) / 2;
    minArea = Math.min(minArea, ar); area += ar;
    vol6 += dot(p, cross(q, r));
    for (let i = 0; i < 3; i++) {
      const o = [p, q, r][i], u = sub([p, q, r][(i + 1) % 3], o), w = sub([p, q, r][(i + 2) % 3], o);
      minAngle = Math.min(minAngle, Math.acos(Math.max(-1, Math.min(1, dot(u, w) / (norm(u) * norm(w))))));
    }
  }
  for (const c of undirected.values()) if (c !== 2) throw new Error(`${name}: edge with ${c} faces`);
  // each vertex's faces must form a single closed fan (no non-manifold vertices)
  const out = Array.from({ length: n }, () => new Map());
  for (const t of tris) for (let i = 0; i < 3; i++) out[t[i]].set(t[(i + 1) % 3], t[(i + 2) % 3]);
  for (let v = 0; v < n; v++) {
    const m = out[v];
    if (m.size === 0) throw new Error(`${name}: unreferenced vertex ${v}`);
    const start = m.keys().next().value;
    let cur = start, steps = 0;
    do { cur = m.get(cur); steps++; } while (cur !== start && steps <= m.size);
    if (steps !== m.size) throw new Error(`${name}: non-manifold vertex ${v}`);
  }
  // connected components (union-find over triangles' vertices)
  const parent = Array.from({ length: n }, (_, i) => i);
  const find = (x) => { while (parent[x] !== x) { parent[x] = parent[parent[x]]; x = parent[x]; } return x; };
  for (const [a, b, c] of tris) { parent[find(a)] = find(b); parent[find(b)] = find(c); }
  const comps = new Set(Array.from({ length: n }, (_, i) => find(i))).size;
  const euler = n - undirected.size + tris.length;
  if (comps !== 1) throw new Error(`${name}: ${comps} components`);
  if (euler !== 2) throw new Error(`${name}: Euler characteristic ${euler}`);
  if (!(vol6 > 0)) throw new Error(`${name}: not outward oriented`);
  const meanEdge = [...undirected.keys()].reduce((s, k) => {
    const a = Math.floor(k / n), b = k % n;
    return s + norm(sub(pos[a], pos[b]));
  }, 0) / undirected.size;
  if (minArea < 1e-3 * meanEdge * meanEdge) throw new Error(`${name}: near-degenerate triangle`);
  return { vertices: n, faces: tris.length, area, volume: vol6 / 6, minAngleDeg: minAngle / deg, meanEdge };
}

// ---------------------------------------------------------------- GLB encoder (glTF 2.0)
function encodeGlb(pos, tris, name) {
  const n = pos.length;
  const positions = new Float32Array(n * 3);
  pos.forEach((p, i) => positions.set(p, i * 3));
  const indices = new Uint32Array(tris.length * 3);
  tris.forEach((t, i) => indices.set(t, i * 3));
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; i++) for (let c = 0; c < 3; c++) {
    const x = positions[i * 3 + c]; // already float32-rounded, as the spec requires for min/max
    if (x < min[c]) min[c] = x;
    if (x > max[c]) max[c] = x;
  }
  const posBytes = positions.byteLength, idxBytes = indices.byteLength; // both multiples of 4
  const gltf = {
    asset: { version: '2.0', generator: 'meshmatch scripts/make_default_pair.mjs',
      copyright: 'CC0 1.0 Universal (public domain dedication), meshmatch project' },
    scene: 0,
    scenes: [{ nodes: [0] }],
    nodes: [{ mesh: 0, name }],
    meshes: [{ name, primitives: [{ attributes: { POSITION: 0 }, indices: 1, mode: 4 }] }],
    accessors: [
      { bufferView: 0, byteOffset: 0, componentType: 5126, count: n, type: 'VEC3', min, max },
      { bufferView: 1, byteOffset: 0, componentType: 5125, count: indices.length, type: 'SCALAR',
        min: [0], max: [n - 1] },
    ],
    bufferViews: [
      { buffer: 0, byteOffset: 0, byteLength: posBytes, byteStride: 12, target: 34962 },
      { buffer: 0, byteOffset: posBytes, byteLength: idxBytes, target: 34963 },
    ],
    buffers: [{ byteLength: posBytes + idxBytes }],
  };
  let json = Buffer.from(JSON.stringify(gltf), 'utf8');
  const jsonPad = (4 - (json.length % 4)) % 4;
  json = Buffer.concat([json, Buffer.alloc(jsonPad, 0x20)]); // JSON chunk padded with spaces
  const binLen = posBytes + idxBytes; // already 4-aligned; BIN padding would be zeros
  const total = 12 + 8 + json.length + 8 + binLen;
  const out = Buffer.alloc(total);
  let o = 0;
  out.writeUInt32LE(0x46546c67, o); o += 4; // 'glTF'
  out.writeUInt32LE(2, o); o += 4;
  out.writeUInt32LE(total, o); o += 4;
  out.writeUInt32LE(json.length, o); o += 4;
  out.writeUInt32LE(0x4e4f534a, o); o += 4; // 'JSON'
  json.copy(out, o); o += json.length;
  out.writeUInt32LE(binLen, o); o += 4;
  out.writeUInt32LE(0x004e4942, o); o += 4; // 'BIN\0'
  Buffer.from(positions.buffer).copy(out, o); o += posBytes;
  Buffer.from(indices.buffer).copy(out, o); o += idxBytes;
  if (o !== total) throw new Error('GLB size mismatch');
  return out;
}

const statsA = check(A.pos, tris, 'A');
const statsB = check(B.pos, tris, 'B');
mkdirSync(outDir, { recursive: true });
const glbA = encodeGlb(A.pos, tris, 'creature_a');
const glbB = encodeGlb(B.pos, tris, 'creature_b');
writeFileSync(join(outDir, 'default_a.glb'), glbA);
writeFileSync(join(outDir, 'default_b.glb'), glbB);
const fmt = (s) => `${s.vertices} vertices, ${s.faces} triangles, area ${s.area.toFixed(4)}, ` +
  `volume ${s.volume.toFixed(4)}, min angle ${s.minAngleDeg.toFixed(1)} deg`;
console.log(`meshmatch: wrote ${join(outDir, 'default_a.glb')} (${glbA.length} bytes): ${fmt(statsA)}`);
console.log(`meshmatch: wrote ${join(outDir, 'default_b.glb')} (${glbB.length} bytes): ${fmt(statsB)}`);
