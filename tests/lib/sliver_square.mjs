// A planar test mesh of obtuse slivers, shared by the CLI, Node and browser tests.

/**
 * The unit square (z = 0) as rows d = 1/nx apart, every other row shifted by d/2, rows
 * d/ratio apart, zipped into triangles: obtuse caps everywhere for ratio > 2 (the cotan
 * weights turn negative). Same mesh as tests/core/shapes.h sliver_square. Returns
 * { off, positions } (positions: [x, y] per vertex).
 */
export function sliverSquare(nx, ratio) {
  const d = 1 / nx, h = d / ratio, ny = Math.round(1 / h);
  const V = [], F = [], rows = [];
  for (let j = 0; j <= ny; ++j) {
    const y = j / ny, row = [];
    if (j % 2) {
      row.push(V.length); V.push([0, y]);
      for (let i = 0; i < nx; ++i) { row.push(V.length); V.push([(i + 0.5) * d, y]); }
      row.push(V.length); V.push([1, y]);
    } else {
      for (let i = 0; i <= nx; ++i) { row.push(V.length); V.push([i * d, y]); }
    }
    rows.push(row);
  }
  for (let j = 0; j < ny; ++j) {
    const a = rows[j], b = rows[j + 1];
    let i = 0, k = 0;
    while (i + 1 < a.length || k + 1 < b.length) {
      if (k + 1 === b.length || (i + 1 < a.length && V[a[i + 1]][0] <= V[b[k + 1]][0])) F.push([a[i], a[++i], b[k]]);
      else { F.push([a[i], b[k + 1], b[k]]); ++k; }
    }
  }
  const lines = ['OFF', `${V.length} ${F.length} 0`, ...V.map(([x, y]) => `${x.toPrecision(17)} ${y.toPrecision(17)} 0`),
    ...F.map((t) => `3 ${t.join(' ')}`)];
  return { off: lines.join('\n') + '\n', positions: V };
}

/** Mean |d − e|/e against the Euclidean distances e from `source`, over e > 5 % of the largest. */
export function planarError(positions, distances, source) {
  const [sx, sy] = positions[source];
  const e = positions.map(([x, y]) => Math.hypot(x - sx, y - sy));
  const mx = Math.max(...e);
  let s = 0, n = 0;
  for (let i = 0; i < e.length; ++i) if (e[i] > 0.05 * mx) { s += Math.abs(distances[i] - e[i]) / e[i]; ++n; }
  return s / n;
}
