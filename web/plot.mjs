// Small SVG plot of QAP bounds over the solver's iterations: the lower bound (valid for every
// dual point, thesis Eq. 6.15) rises, the upper bound (best permutation found, Eq. 6.20 / 6.3.4)
// falls; where they meet within the cost granularity the solution is certified optimal.
const NS = 'http://www.w3.org/2000/svg';
const W = 300, H = 130, L = 46, R = 8, T = 10, B = 22;

const el = (name, attrs = {}, text = null) => {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (text != null) e.textContent = text;
  return e;
};

const fmt = (x) => {
  if (!Number.isFinite(x)) return '–';
  const a = Math.abs(x);
  if (a === 0) return '0';
  if (a >= 1e5 || a < 1e-2) return x.toExponential(2);
  return Number(x.toPrecision(4)).toString();
};

/**
 * Draws lower/upper bound curves into an <svg>. history: { lower, upper, iteration? } (array-likes of
 * equal length; non-finite values are skipped). The x axis is the step index (progress report
 * order: the relaxation's iterations, then the search); `caption` goes below the axis.
 * Returns the number of points drawn.
 */
export function drawBoundsPlot(svg, history, { caption = '', optimum = null } = {}) {
  svg.replaceChildren();
  svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
  svg.setAttribute('preserveAspectRatio', 'none');
  const n = history ? Math.min(history.lower?.length ?? 0, history.upper?.length ?? 0) : 0;
  svg.append(el('rect', { x: L, y: T, width: W - L - R, height: H - T - B, class: 'plot-frame' }));
  if (n === 0) {
    svg.append(el('text', { x: (L + W - R) / 2, y: H / 2, class: 'plot-empty', 'text-anchor': 'middle' }, 'no bounds yet'));
    svg.dataset.points = '0';
    return 0;
  }
  let lo = Infinity, hi = -Infinity;
  for (let i = 0; i < n; i++) {
    for (const v of [history.lower[i], history.upper[i]]) {
      if (Number.isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
    }
  }
  if (optimum != null && Number.isFinite(optimum)) { lo = Math.min(lo, optimum); hi = Math.max(hi, optimum); }
  if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
  if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) { const d = Math.max(1e-9, Math.abs(hi) * 0.05 || 1); lo -= d; hi += d; }
  const pad = (hi - lo) * 0.06;
  lo -= pad; hi += pad;
  const sx = (i) => L + (n === 1 ? (W - L - R) / 2 : (i / (n - 1)) * (W - L - R));
  const sy = (v) => T + (1 - (v - lo) / (hi - lo)) * (H - T - B);
  const line = (arr, cls) => {
    let d = '';
    let pen = false;
    for (let i = 0; i < n; i++) {
      const v = arr[i];
      if (!Number.isFinite(v)) { pen = false; continue; }
      d += `${pen ? 'L' : 'M'}${sx(i).toFixed(1)},${sy(v).toFixed(1)}`;
      pen = true;
    }
    if (d) svg.append(el('path', { d, class: cls }));
    if (n <= 3) { // too few points for a curve: dots
      for (let i = 0; i < n; i++) {
        if (Number.isFinite(arr[i])) svg.append(el('circle', { cx: sx(i), cy: sy(arr[i]), r: 3, class: `${cls} dot` }));
      }
    }
  };
  if (optimum != null && Number.isFinite(optimum)) {
    svg.append(el('line', { x1: L, x2: W - R, y1: sy(optimum), y2: sy(optimum), class: 'plot-optimum' }));
  }
  line(history.upper, 'plot-upper');
  line(history.lower, 'plot-lower');
  // axes: y range, x = step
  svg.append(el('text', { x: L - 4, y: T + 8, 'text-anchor': 'end', class: 'plot-tick' }, fmt(hi)));
  svg.append(el('text', { x: L - 4, y: H - B, 'text-anchor': 'end', class: 'plot-tick' }, fmt(lo)));
  const it = history.iteration;
  const xl = it && it.length >= n ? `iteration ${it[0]}…${it[n - 1]}` : n === 1 ? '' : `${n} steps`;
  svg.append(el('text', { x: L, y: H - 6, class: 'plot-tick' }, caption && xl ? `${caption} · ${xl}` : caption || xl));
  const lastL = history.lower[n - 1], lastU = history.upper[n - 1];
  svg.append(el('text', { x: W - R - 3, y: T + 9, 'text-anchor': 'end', class: 'plot-tick' },
    `lower ${fmt(lastL)} · upper ${fmt(lastU)}`));
  svg.dataset.points = String(n);
  return n;
}
