// Helpers of the Match tab (web/match.mjs and web/match/*.mjs): colours, number formatting,
// file names, vertex positions, and the symmetric-flip test of two feature matchings.
// Correspondence colours (sRGB), by feature index: the same feature keeps its colour and number
// across QAP solutions; user-added pairs continue the sequence.
export const COLORS = [0xff4d4d, 0x4da6ff, 0xffd24d, 0x4dff88, 0xd24dff, 0xff9a4d, 0x4dffee, 0xff4dc4,
  0xb3ff4d, 0x8c7bff, 0xffb3b3, 0x00c2a8, 0xe6e6e6, 0xc98f3e, 0x7fd1ff, 0xff7aa8, 0x9be37a, 0xffe08a,
  0xa0a0ff, 0xff6f3c];
export const hex = (c) => `#${c.toString(16).padStart(6, '0')}`;
export const NS = 'http://www.w3.org/2000/svg';

export const fmt = (x, digits = 4) => {
  if (typeof x !== 'number') return String(x);
  if (!Number.isFinite(x)) return x > 0 ? '∞' : x < 0 ? '−∞' : '–';
  if (Number.isInteger(x)) return x.toLocaleString('en-US');
  const a = Math.abs(x);
  if (a === 0) return '0';
  return a < 1e-3 || a >= 1e6 ? x.toExponential(digits - 1) : Number(x.toPrecision(digits)).toString();
};
export const pct = (x) => `${(100 * x).toFixed(x < 0.001 ? 3 : 2)} %`;
export const baseName = (name) => String(name || 'mesh').replace(/\.[^.]+$/, '').replace(/[^A-Za-z0-9_-]+/g, '_') || 'mesh';

export const vertexPosition = (geometry, v) => {
  const p = geometry.getAttribute('position');
  return [p.getX(v), p.getY(v), p.getZ(v)];
};

/** Permutation p composed with q⁻¹ is an involution ≠ id: a swap of pairs (a symmetric flip?). */
export function isPairSwap(p, q) {
  // p, q: source feature → target feature (−1: not matched). On the features matched by both,
  // the relabelling of target features σ: q(i) ↦ p(i) must be a product of swaps (σ∘σ = id
  // where defined) that moves something — the typical left/right flip.
  const sigma = new Map();
  for (let i = 0; i < p.length; i++) if (p[i] >= 0 && q[i] >= 0) sigma.set(q[i], p[i]);
  let moved = 0;
  for (const [a, b] of sigma) {
    if (sigma.has(b) && sigma.get(b) !== a) return false;
    if (a !== b) moved++;
  }
  return moved > 0;
}

/**
 * Appends a line of text runs to `parent`: parts are [text, strong] pairs (strong: bold);
 * tag 'div' (a line of a readout) or 'p'. Returns the element.
 */
export function appendLine(parent, parts, tag = 'div') {
  const d = document.createElement(tag);
  for (const [t, strong] of parts) {
    const s = document.createElement(strong ? 'strong' : 'span');
    s.textContent = t;
    d.append(s);
  }
  parent.append(d);
  return d;
}
