// Shared helpers of the Node tests (not a test file itself).
import { execFileSync, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
export const nativeCli = path.join(root, 'build', 'native', 'meshmatch');
export const distDir = path.join(root, 'dist', 'meshmatch');
export const apiUrl = pathToFileURL(path.join(distDir, 'meshmatch.mjs')).href;
export const sharedData = path.resolve(root, '..', 'shared', 'data');
export const hasSharedData = fs.existsSync(sharedData);
export const sharedMissing = `../shared/data is absent (${sharedData}): shared-data tests skipped`;

export const api = await import(apiUrl);

/** Both builds, as createEngine({ threads }) arguments. */
export const BUILDS = [
  { name: 'st', threads: false },
  { name: 'mt', threads: true },
];

/** Runs the native CLI; returns its parsed stdout JSON or { error, kind, status }. */
export function cli(...args) {
  const r = spawnSync(nativeCli, args, { encoding: 'utf8', maxBuffer: 1 << 28 });
  if (r.status === 0) return JSON.parse(r.stdout);
  const last = r.stderr.trim().split('\n').pop();
  try {
    return { ...JSON.parse(last), status: r.status };
  } catch {
    // Not the documented {"error","kind"} line: the CLI crashed.
    return { error: r.stderr, kind: 'crash', status: r.status, signal: r.signal };
  }
}

export function tmpDir() {
  return fs.mkdtempSync(path.join(os.tmpdir(), 'meshmatch-test-'));
}

/**
 * A closed torus as OFF text: nu × nv vertices (nu around the big circle), 2·nu·nv
 * triangles, genus 1, one component. Radii R > r.
 */
export function torusOff(nu, nv, R = 1, r = 0.35) {
  const lines = ['OFF', `${nu * nv} ${2 * nu * nv} 0`];
  for (let i = 0; i < nu; ++i) {
    const u = (2 * Math.PI * i) / nu;
    for (let j = 0; j < nv; ++j) {
      const v = (2 * Math.PI * j) / nv;
      const x = (R + r * Math.cos(v)) * Math.cos(u);
      const y = (R + r * Math.cos(v)) * Math.sin(u);
      const z = r * Math.sin(v);
      lines.push(`${x.toPrecision(17)} ${y.toPrecision(17)} ${z.toPrecision(17)}`);
    }
  }
  const id = (i, j) => ((i + nu) % nu) * nv + ((j + nv) % nv);
  for (let i = 0; i < nu; ++i)
    for (let j = 0; j < nv; ++j) {
      lines.push(`3 ${id(i, j)} ${id(i + 1, j)} ${id(i + 1, j + 1)}`);
      lines.push(`3 ${id(i, j)} ${id(i + 1, j + 1)} ${id(i, j + 1)}`);
    }
  return lines.join('\n') + '\n';
}

export function utf8(s) {
  return new TextEncoder().encode(s);
}

/**
 * Eigenvalue agreement: |a − b| ≤ rel · max(|b|, λ₁) per entry, λ₁ = the first clearly
 * non-zero reference eigenvalue (the zero eigenvalues are round-off, ~1e-14, on both sides).
 */
export function assertEigenvaluesClose(assert, got, want, rel, what) {
  assert.equal(got.length, want.length, `${what}: length`);
  const scale = want.find((x) => Math.abs(x) > 1e-8 * Math.max(...want.map(Math.abs))) ?? 1;
  for (let j = 0; j < want.length; ++j) {
    const tol = rel * Math.max(Math.abs(want[j]), Math.abs(scale));
    assert.ok(Math.abs(got[j] - want[j]) <= tol,
      `${what}: eigenvalue ${j}: wasm ${got[j]} vs native ${want[j]} (|Δ| ${Math.abs(got[j] - want[j])} > ${tol})`);
  }
}

/** Lumped mass W_i = Σ_{faces ∋ i} area / 3, in float64 from float32 positions. */
export function lumpedMass(positions, indices) {
  const n = positions.length / 3;
  const W = new Float64Array(n);
  for (let f = 0; f < indices.length; f += 3) {
    const a = indices[f], b = indices[f + 1], c = indices[f + 2];
    const ux = positions[3 * b] - positions[3 * a], uy = positions[3 * b + 1] - positions[3 * a + 1],
      uz = positions[3 * b + 2] - positions[3 * a + 2];
    const vx = positions[3 * c] - positions[3 * a], vy = positions[3 * c + 1] - positions[3 * a + 1],
      vz = positions[3 * c + 2] - positions[3 * a + 2];
    const cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    const area = 0.5 * Math.sqrt(cx * cx + cy * cy + cz * cz);
    W[a] += area / 3;
    W[b] += area / 3;
    W[c] += area / 3;
  }
  return W;
}

export { execFileSync };
export { planarError, sliverSquare } from '../lib/sliver_square.mjs';

/**
 * The left–right mirror of every vertex (flat positions P, 3n): the index of the vertex nearest
 * to (x, y, −z). The default pair's creature is symmetric about z = 0, so a symmetric flip is a
 * valid match there and tests accept either.
 */
export function mirrorAboutZ(P) {
  const n = P.length / 3;
  const mirror = new Int32Array(n);
  for (let i = 0; i < n; ++i) {
    let best = Infinity;
    for (let j = 0; j < n; ++j) {
      const d = (P[3 * j] - P[3 * i]) ** 2 + (P[3 * j + 1] - P[3 * i + 1]) ** 2 + (P[3 * j + 2] + P[3 * i + 2]) ** 2;
      if (d < best) best = d, mirror[i] = j;
    }
  }
  return mirror;
}

/** The page's default pair (generated, ours to redistribute) and the matcher's stages in order. */
export const DEFAULT_A = path.join(root, 'web', 'assets', 'default_a.glb');
export const DEFAULT_B = path.join(root, 'web', 'assets', 'default_b.glb');
export const MATCH_STAGES = ['prepare', 'features', 'qap', 'pmf', 'align', 'refine'];

/** An assert.rejects / assert.throws predicate: a MeshmatchError of this kind. */
export const isKind = (kind) => (e) => {
  if (!(e instanceof api.MeshmatchError)) throw new Error(`expected a MeshmatchError, got ${e}`);
  if (e.kind !== kind) throw new Error(`expected kind ${kind}, got ${e.kind} (message: ${e.message})`);
  return true;
};
