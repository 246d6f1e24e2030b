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
