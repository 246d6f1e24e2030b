// Diverging "cool to warm" colormap (K. Moreland, 2009), sampled at 9 control points (sRGB 0..255)
// and interpolated linearly. lut() returns a 256-entry Float32Array of linear-sRGB RGB triples, ready
// for a three.js vertex color attribute (three.js treats vertex colors as linear).

const STOPS = [
  [59, 76, 192], [98, 130, 234], [141, 176, 254], [184, 208, 249], [221, 221, 221],
  [245, 196, 173], [244, 154, 123], [222, 96, 77], [180, 4, 38],
];

export const SIZE = 256;

/** sRGB color at t in [0,1], as [r,g,b] in 0..255. */
export function coolwarmSRGB(t) {
  const x = Math.min(1, Math.max(0, t)) * (STOPS.length - 1);
  const i = Math.min(STOPS.length - 2, Math.floor(x));
  const f = x - i;
  const a = STOPS[i], b = STOPS[i + 1];
  return [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f];
}

const toLinear = (c) => {
  const s = c / 255;
  return s <= 0.04045 ? s / 12.92 : Math.pow((s + 0.055) / 1.055, 2.4);
};

let cached = null;
export function lut() {
  if (cached) return cached;
  cached = new Float32Array(SIZE * 3);
  for (let i = 0; i < SIZE; i++) {
    const [r, g, b] = coolwarmSRGB(i / (SIZE - 1));
    cached[i * 3] = toLinear(r);
    cached[i * 3 + 1] = toLinear(g);
    cached[i * 3 + 2] = toLinear(b);
  }
  return cached;
}

/** CSS linear-gradient() string of the colormap, for the legend. */
export function cssGradient() {
  const parts = [];
  for (let i = 0; i <= 16; i++) {
    const [r, g, b] = coolwarmSRGB(i / 16).map(Math.round);
    parts.push(`rgb(${r}, ${g}, ${b}) ${(i / 16) * 100}%`);
  }
  return `linear-gradient(90deg, ${parts.join(', ')})`;
}

/**
 * Colors column j of a vertex-major n*k matrix, symmetric around 0: value v maps to
 * t = 0.5 + 0.5 * v / max|column|. Writes linear RGB into out (Float32Array, 3n). Returns max|column|.
 */
export function colorEigenfunction(vectors, n, k, j, out) {
  const table = lut();
  let m = 0;
  for (let i = 0; i < n; i++) {
    const v = Math.abs(vectors[i * k + j]);
    if (v > m) m = v;
  }
  const scale = m > 0 ? 0.5 / m : 0;
  for (let i = 0; i < n; i++) {
    const t = 0.5 + vectors[i * k + j] * scale;
    const idx = Math.min(SIZE - 1, Math.max(0, Math.round(t * (SIZE - 1)))) * 3;
    out[i * 3] = table[idx];
    out[i * 3 + 1] = table[idx + 1];
    out[i * 3 + 2] = table[idx + 2];
  }
  return m;
}

// ------------------------------------------------------------------ sequential map for distances
// Viridis (van der Walt & Smith, matplotlib; CC0), 9 control points, sRGB 0..255.
const VIRIDIS = [
  [68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
  [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37],
];

/** Viridis sRGB color at t in [0,1], as [r,g,b] in 0..255. */
export function viridisSRGB(t) {
  const x = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
  const f = x - i;
  const a = VIRIDIS[i], b = VIRIDIS[i + 1];
  return [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f];
}

/** CSS gradient of the distance colormap. */
export function cssFieldGradient() {
  const parts = [];
  for (let i = 0; i <= 16; i++) {
    const [r, g, b] = viridisSRGB(i / 16).map(Math.round);
    parts.push(`rgb(${r}, ${g}, ${b}) ${(i / 16) * 100}%`);
  }
  return `linear-gradient(90deg, ${parts.join(', ')})`;
}

// The 1D texture of scalar fields (viewer.mjs): texture coordinate u in [0, 1]. The first
// FIELD_GRAY of u is gray (unreachable vertices), the rest maps t in [0, 1] linearly, with a dark
// isoline every 1 / FIELD_ISOLINES of t.
export const FIELD_ISOLINES = 20;
const FIELD_GRAY = 0.02;
const FIELD_TEXELS = 2048;
export const FIELD_UNREACHABLE_U = FIELD_GRAY / 2;
/** Texture coordinate of a value t (clamped to [0, 1]). */
export const fieldU = (t) => FIELD_GRAY + (1 - FIELD_GRAY) * Math.min(1, Math.max(0, t));

let fieldTex = null;
/** RGBA bytes (sRGB), FIELD_TEXELS × 1. */
export function fieldTextureRGBA() {
  if (fieldTex) return fieldTex;
  fieldTex = new Uint8Array(FIELD_TEXELS * 4);
  for (let i = 0; i < FIELD_TEXELS; i++) {
    const u = (i + 0.5) / FIELD_TEXELS;
    let rgb;
    if (u < FIELD_GRAY) rgb = [110, 110, 110];
    else {
      const t = (u - FIELD_GRAY) / (1 - FIELD_GRAY);
      rgb = viridisSRGB(t);
      const s = t * FIELD_ISOLINES;
      const d = Math.abs(s - Math.round(s)) / FIELD_ISOLINES; // distance to the nearest isoline, in t
      if (t > 0.002 && d < 0.0028) rgb = rgb.map((c) => c * 0.3);
    }
    fieldTex[i * 4] = Math.round(rgb[0]);
    fieldTex[i * 4 + 1] = Math.round(rgb[1]);
    fieldTex[i * 4 + 2] = Math.round(rgb[2]);
    fieldTex[i * 4 + 3] = 255;
  }
  return fieldTex;
}

/**
 * Smooth per-vertex colors from positions (normalized bounding-box coordinates → RGB, softened
 * towards mid-gray so the shading stays readable). Writes linear RGB into out (3n).
 */
export function positionColors(positions, out) {
  const n = positions.length / 3;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; i++) for (let c = 0; c < 3; c++) {
    const x = positions[3 * i + c];
    if (x < lo[c]) lo[c] = x;
    if (x > hi[c]) hi[c] = x;
  }
  for (let i = 0; i < n; i++) for (let c = 0; c < 3; c++) {
    const t = hi[c] > lo[c] ? (positions[3 * i + c] - lo[c]) / (hi[c] - lo[c]) : 0.5;
    out[3 * i + c] = toLinear(255 * (0.12 + 0.82 * t));
  }
  return out;
}
