// meshmatch web page: loads meshes into the WebAssembly engine (running in a Web Worker), shows the
// mesh report, computes the Laplace-Beltrami spectrum and colors the mesh by an eigenfunction.
//
// Test hooks: window.__meshmatch (see `hook` below) and data-testid attributes in index.html.
import { Viewer } from './viewer.mjs';
import { colorEigenfunction, cssGradient } from './colormap.mjs';

const K_DEFAULT = 30;
const K_MAX = 300;
const MAX_UPLOADED = 3; // uploaded meshes kept in the selector (older ones are freed)
const DEFAULTS = [
  { key: 'A', url: 'assets/default_a.glb', label: 'A — creature, rest pose' },
  { key: 'B', url: 'assets/default_b.glb', label: 'B — creature, bent pose' },
];

const $ = (id) => document.getElementById(id);
const ui = {
  status: $('status'), build: $('build'), timing: $('timing'),
  errorBox: $('error-box'), errorKind: $('error-kind'), errorMessage: $('error-message'), errorClose: $('error-close'),
  shape: $('shape-select'), file: $('file-input'),
  k: $('k-input'), compute: $('compute'),
  progress: $('progress'), progressBar: $('progress-bar'), progressLabel: $('progress-label'),
  slider: $('eigen-slider'), eigenIndex: $('eigen-index'), eigenLabel: $('eigen-label'),
  legendBar: $('legend-bar'), legendMin: $('legend-min'), legendMax: $('legend-max'),
  eigenvalues: $('eigenvalues'), eigenCount: $('eigen-count'),
  report: $('report'), canvas: $('canvas'), resetView: $('reset-view'),
  caption: $('mesh-caption'), busy: $('busy'), busyLabel: $('busy-label'),
  dropOverlay: $('drop-overlay'),
};

/** Observable page state for tests and debugging. */
const hook = {
  state: 'idle',          // 'idle' | 'loading' | 'computing' | 'ready' | 'error'
  eigenvalues: [],        // eigenvalues shown (current mesh, current k)
  lastError: null,        // { kind, message } of the last failure, or null
  threaded: null,         // engine build: true = threaded, false = single-threaded
  meshName: null,         // file name of the mesh shown
  report: null,           // its mesh report
  k: K_DEFAULT,
  eigenIndex: 1,          // eigenfunction used for coloring
  seconds: null,          // engine time of the spectrum shown
  renders: 0,             // frames drawn so far
  errors: 0,              // failures shown so far
};
window.__meshmatch = hook;

let engineStartedResolve;
const engineStarted = new Promise((r) => { engineStartedResolve = r; }); // settles once createEngine is done
let mm = null;        // the meshmatch module
let engine = null;
let viewer = null;
const entries = new Map(); // key -> { key, name, label, id, report, geometry, spectra: Map(k -> Promise), uploaded }
let current = null;        // entry shown
let shown = null;          // spectrum result shown, or null
let uploadCount = 0;
// bookkeeping for the state
let latestLoad = 0;        // token of the newest file load
let pendingLoads = 0;       // file / default loads in flight
let spectrumPending = false;
let lastOutcome = 'ok';

// ------------------------------------------------------------------ state, errors, progress
function updateState() {
  hook.state = pendingLoads ? 'loading' : spectrumPending ? 'computing'
    : lastOutcome === 'error' ? 'error' : (current ? 'ready' : 'idle');
  document.body.dataset.state = hook.state;
  const busy = pendingLoads > 0 || spectrumPending;
  ui.busy.hidden = !busy;
  ui.busyLabel.textContent = pendingLoads ? 'reading mesh…' : 'computing spectrum…';
  ui.compute.disabled = !current || !engine;
}

function errorInfo(e) {
  const kind = (e && typeof e.kind === 'string' && e.kind) || 'internal';
  const message = (e && e.message) || String(e);
  return { kind, message };
}

function showError(e, context) {
  const info = errorInfo(e);
  hook.lastError = info;
  hook.errors++;
  lastOutcome = 'error';
  ui.errorKind.textContent = info.kind;
  ui.errorMessage.textContent = context ? `${context}: ${info.message}` : info.message;
  ui.errorBox.hidden = false;
  updateState();
}

function clearError() {
  ui.errorBox.hidden = true;
}

function succeeded() {
  lastOutcome = 'ok';
  updateState();
}

function setProgress(fraction, label) {
  ui.progress.hidden = false;
  if (fraction == null) {
    ui.progress.classList.add('indeterminate');
    ui.progress.removeAttribute('aria-valuenow');
  } else {
    const pct = Math.max(0, Math.min(100, fraction * 100));
    ui.progress.classList.remove('indeterminate');
    ui.progressBar.style.width = `${pct.toFixed(1)}%`;
    ui.progress.setAttribute('aria-valuenow', pct.toFixed(0));
  }
  ui.progressLabel.textContent = label ?? '';
}

function hideProgress() {
  ui.progress.hidden = true;
  ui.progress.classList.remove('indeterminate');
  ui.progressBar.style.width = '0%';
}

// ------------------------------------------------------------------ formatting
const fmtNum = (x, digits = 5) => {
  if (typeof x !== 'number') return String(x);
  if (Number.isInteger(x)) return x.toLocaleString('en-US');
  if (x === 0) return '0';
  const a = Math.abs(x);
  return a < 1e-3 || a >= 1e6 ? x.toExponential(digits - 2) : Number(x.toPrecision(digits)).toString();
};

const REPORT_ROWS = [
  ['vertices', 'vertices'], ['faces', 'faces'], ['edges', 'edges'], ['components', 'components'],
  ['genus', 'genus'], ['euler_characteristic', 'Euler characteristic'], ['manifold', 'manifold'],
  ['boundary_loops', 'boundary loops'], ['boundary_edges', 'boundary edges'],
  ['non_manifold_edges', 'non-manifold edges'], ['non_manifold_vertices', 'non-manifold vertices'],
  ['inconsistent_edges', 'inconsistently oriented edges'], ['degenerate_faces', 'degenerate faces'],
  ['unreferenced_vertices', 'unreferenced vertices'], ['welded_vertices', 'welded vertices'],
  ['area', 'surface area'], ['bbox_diagonal', 'bounding box diagonal'], ['mean_edge_length', 'mean edge length'],
];
const BAD_IF_NONZERO = new Set(['non_manifold_edges', 'non_manifold_vertices', 'inconsistent_edges', 'degenerate_faces']);
const WARN_IF_NONZERO = new Set(['boundary_loops', 'boundary_edges', 'unreferenced_vertices', 'welded_vertices']);

function renderReport(report) {
  const body = ui.report.tBodies[0];
  body.replaceChildren();
  if (!report) return;
  const known = new Set(REPORT_ROWS.map(([k]) => k));
  const rows = [...REPORT_ROWS, ...Object.keys(report).filter((k) => !known.has(k)).map((k) => [k, k.replaceAll('_', ' ')])];
  for (const [key, label] of rows) {
    if (!(key in report)) continue;
    const v = report[key];
    const tr = document.createElement('tr');
    tr.dataset.testid = `report-${key}`;
    tr.dataset.key = key;
    if (BAD_IF_NONZERO.has(key) && v) tr.className = 'bad';
    else if (WARN_IF_NONZERO.has(key) && v) tr.className = 'warn';
    else if (key === 'manifold' && v === false) tr.className = 'bad';
    else if (key === 'components' && v > 1) tr.className = 'warn';
    const a = document.createElement('td');
    a.textContent = label;
    const b = document.createElement('td');
    b.textContent = typeof v === 'boolean' ? (v ? 'yes' : 'no') : fmtNum(v);
    tr.append(a, b);
    body.append(tr);
  }
}

function renderCaption() {
  if (!current) { ui.caption.textContent = ''; return; }
  const r = current.report;
  ui.caption.replaceChildren();
  const strong = document.createElement('strong');
  strong.textContent = current.name;
  const small = document.createElement('small');
  small.textContent = `  ${fmtNum(r.vertices)} vertices · ${fmtNum(r.faces)} faces`;
  ui.caption.append(strong, small);
}

function renderBuild() {
  if (!engine) return;
  const t = hook.threaded;
  ui.build.textContent = t ? 'threaded WebAssembly build' : 'single-threaded WebAssembly build';
  ui.build.className = `build ${t ? 'threaded' : 'single'}`;
  ui.build.title = `crossOriginIsolated: ${window.crossOriginIsolated}`;
}

// ------------------------------------------------------------------ eigenvalues and coloring
function renderSpectrum() {
  const list = ui.eigenvalues;
  list.replaceChildren();
  if (!shown) {
    hook.eigenvalues = [];
    hook.seconds = null;
    ui.eigenCount.textContent = '';
    ui.slider.disabled = true;
    ui.eigenIndex.textContent = '–';
    ui.eigenLabel.textContent = 'compute a spectrum to color the mesh';
    ui.legendMin.textContent = '−max';
    ui.legendMax.textContent = '+max';
    return;
  }
  const ev = shown.eigenvalues;
  hook.eigenvalues = Array.from(ev);
  hook.seconds = shown.seconds;
  ui.eigenCount.textContent = `first ${ev.length}`;
  const frag = document.createDocumentFragment();
  for (let j = 0; j < ev.length; j++) {
    const li = document.createElement('li');
    li.dataset.index = String(j);
    const i = document.createElement('span');
    i.className = 'i';
    i.textContent = `λ${j}`;
    const v = document.createElement('span');
    v.textContent = fmtNum(ev[j], 7);
    li.append(i, v);
    frag.append(li);
  }
  list.append(frag);
  ui.slider.max = String(shown.k - 1);
  ui.slider.disabled = false;
  const j = Math.min(hook.eigenIndex, shown.k - 1);
  ui.slider.value = String(j);
  applyEigenfunction(j);
}

function applyEigenfunction(j) {
  if (!shown || !current) return;
  j = Math.max(0, Math.min(shown.k - 1, j | 0));
  hook.eigenIndex = j;
  ui.eigenIndex.textContent = `φ${j}`;
  ui.eigenLabel.textContent = `λ${j} = ${fmtNum(shown.eigenvalues[j], 7)}`;
  for (const li of ui.eigenvalues.querySelectorAll('li.selected')) li.classList.remove('selected');
  const li = ui.eigenvalues.children[j];
  if (li) {
    li.classList.add('selected');
    const box = ui.eigenvalues;
    if (li.offsetTop < box.scrollTop || li.offsetTop + li.offsetHeight > box.scrollTop + box.clientHeight) {
      box.scrollTop = li.offsetTop - box.clientHeight / 2;
    }
  }
  if (shown.eigenvectors && shown.eigenvectors.length === shown.n * shown.k) {
    const colors = current.geometry.getAttribute('color').array;
    const m = colorEigenfunction(shown.eigenvectors, shown.n, shown.k, j, colors);
    ui.legendMin.textContent = fmtNum(-m, 3);
    ui.legendMax.textContent = `+${fmtNum(m, 3)}`;
    viewer?.colorsChanged();
  }
}

function renderTiming() {
  const parts = [];
  if (current?.loadSeconds != null) parts.push(`load ${current.loadSeconds.toFixed(2)} s`);
  if (shown) {
    const comp = shown.components > 1 ? `, ${shown.components} components` : '';
    const limited = shown.k < hook.k ? ' (k limited by the vertex count)' : '';
    parts.push(`spectrum k=${shown.k}, n=${fmtNum(shown.n)}: ${shown.seconds.toFixed(2)} s${comp}${limited}`);
  }
  ui.timing.textContent = parts.join(' · ');
}

// ------------------------------------------------------------------ engine operations
function readK() {
  let k = Number.parseInt(ui.k.value, 10);
  if (!Number.isFinite(k) || k < 1) k = 1;
  if (k > K_MAX) k = K_MAX;
  ui.k.value = String(k);
  hook.k = k;
  return k;
}

/** Shows an entry, and its spectrum for the current k (computing it if needed). */
async function show(entry, fit = true) {
  current = entry;
  shown = null;
  ui.shape.value = entry.key;
  hook.meshName = entry.name;
  hook.report = entry.report;
  renderReport(entry.report);
  renderCaption();
  Viewer.resetColors(entry.geometry);
  viewer?.setGeometry(entry.geometry, fit);
  renderSpectrum();
  renderTiming();
  updateState();
  await computeSpectrum();
}

async function computeSpectrum() {
  const entry = current;
  if (!entry || !engine) return;
  const kWanted = hook.k;
  // At most n eigenpairs for tiny meshes.
  const k = Math.max(1, Math.min(kWanted, entry.report.vertices));
  let p = entry.spectra.get(k);
  const isCurrent = () => current === entry && hook.k === kWanted;
  spectrumPending = true; // (a cached promise settles at once)
  updateState();
  if (!p) {
    setProgress(0, `computing k=${k}… 0%`);
    p = engine.spectrum(entry.id, {
      k, vectors: true,
      onProgress: (f) => { if (isCurrent()) setProgress(f, `computing k=${k}… ${Math.round(f * 100)}%`); },
    });
    entry.spectra.set(k, p);
    p.catch(() => entry.spectra.delete(k));
  }
  try {
    const res = await p;
    if (!isCurrent()) return;
    spectrumPending = false;
    if (!pendingLoads) hideProgress();
    shown = res;
    renderSpectrum();
    renderTiming();
    succeeded();
  } catch (e) {
    if (!isCurrent()) return;
    spectrumPending = false;
    if (!pendingLoads) hideProgress();
    showError(e, `spectrum of ${entry.name}`);
  }
}

function addOption(entry, first = false) {
  const opt = document.createElement('option');
  opt.value = entry.key;
  opt.textContent = entry.label;
  if (first) ui.shape.prepend(opt); else ui.shape.append(opt);
  if (current) ui.shape.value = current.key; // prepend must not change the selection
  ui.shape.disabled = false;
}

async function loadEntry(key, name, label, bytes, uploaded) {
  const format = mm.formatFromName(name); // throws MeshmatchError kind 'unsupported'
  const t0 = performance.now();
  const { id, report } = await engine.loadMesh(bytes, format);
  let geometry;
  try {
    geometry = Viewer.makeGeometry(await engine.geometry(id));
  } catch (e) {
    engine.freeMesh(id).catch(() => {});
    throw e;
  }
  const loadSeconds = (performance.now() - t0) / 1000;
  return { key, name, label, id, report, geometry, spectra: new Map(), uploaded, loadSeconds };
}

function pruneUploaded() {
  const up = [...entries.values()].filter((e) => e.uploaded);
  while (up.length > MAX_UPLOADED) {
    const old = up.shift();
    if (old === current) continue;
    entries.delete(old.key);
    ui.shape.querySelector(`option[value="${CSS.escape(old.key)}"]`)?.remove();
    old.geometry.dispose();
    engine.freeMesh(old.id).catch(() => {});
  }
}

async function openFile(file) {
  await engineStarted;
  if (!engine) return; // the error box already says why
  const token = ++latestLoad;
  clearError();
  pendingLoads++;
  updateState();
  setProgress(null, `reading ${file.name}…`);
  let entry = null, failure = null;
  try {
    const bytes = new Uint8Array(await file.arrayBuffer());
    const key = `file-${++uploadCount}`;
    entry = await loadEntry(key, file.name, `file: ${file.name}`, bytes, true);
  } catch (e) {
    failure = e;
  } finally {
    pendingLoads--;
  }
  if (token !== latestLoad) { // a newer file was opened meanwhile: it wins
    if (entry) { entry.geometry.dispose(); engine.freeMesh(entry.id).catch(() => {}); }
    updateState();
    return;
  }
  if (failure) {
    if (!pendingLoads && !spectrumPending) hideProgress();
    showError(failure, `cannot open ${file.name}`);
    return;
  }
  entries.set(entry.key, entry);
  addOption(entry);
  pruneUploaded();
  await show(entry);
}

async function loadDefaults() {
  pendingLoads++;
  updateState();
  setProgress(null, 'loading default meshes…');
  let loaded;
  try {
    loaded = await Promise.all(DEFAULTS.map(async (d) => {
      const resp = await fetch(d.url);
      if (!resp.ok) throw { kind: 'io', message: `${d.url}: HTTP ${resp.status}` };
      const bytes = new Uint8Array(await resp.arrayBuffer());
      return loadEntry(d.key, d.url.split('/').pop(), d.label, bytes, false);
    }));
  } catch (e) {
    pendingLoads--;
    if (!pendingLoads && !spectrumPending) hideProgress();
    showError(errorWithKind(e, 'io'), 'default meshes');
    return;
  }
  pendingLoads--;
  // the defaults go first in the selector, even if a dropped file was added meanwhile
  for (const e of loaded.reverse()) {
    entries.set(e.key, e);
    addOption(e, true);
  }
  if (!current) await show(entries.get(DEFAULTS[0].key)); // a dropped file may already be shown
  else updateState();
}

function errorWithKind(e, kind) {
  if (e && typeof e.kind === 'string') return e;
  return { kind, message: (e && e.message) || String(e) };
}

// ------------------------------------------------------------------ UI wiring
function wireUi() {
  ui.legendBar.style.background = cssGradient();
  ui.errorClose.addEventListener('click', () => {
    clearError();
    if (lastOutcome === 'error') succeeded();
  });
  ui.shape.addEventListener('change', () => {
    const e = entries.get(ui.shape.value);
    if (e && e !== current) { clearError(); show(e); }
  });
  ui.file.addEventListener('change', () => {
    const f = ui.file.files?.[0];
    if (f) openFile(f);
    ui.file.value = '';
  });
  const recompute = () => { readK(); if (current) { clearError(); computeSpectrum(); } };
  ui.k.addEventListener('change', recompute);
  ui.compute.addEventListener('click', recompute);
  ui.slider.addEventListener('input', () => applyEigenfunction(Number(ui.slider.value)));
  ui.eigenvalues.addEventListener('click', (ev) => {
    const li = ev.target.closest('li');
    if (!li || !shown) return;
    ui.slider.value = li.dataset.index;
    applyEigenfunction(Number(li.dataset.index));
  });
  ui.resetView.addEventListener('click', () => viewer?.resetView());
  window.addEventListener('keydown', (ev) => {
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    const t = ev.target;
    if (t instanceof HTMLElement && (t.isContentEditable || /^(INPUT|SELECT|TEXTAREA)$/.test(t.tagName)) &&
        !(t instanceof HTMLInputElement && t.type === 'range')) return;
    if (ev.key === 'r' || ev.key === 'R') { viewer?.resetView(); ev.preventDefault(); }
  });

  // Drag and drop anywhere on the page.
  let depth = 0;
  const hasFiles = (ev) => Array.from(ev.dataTransfer?.types ?? []).includes('Files');
  window.addEventListener('dragenter', (ev) => {
    if (!hasFiles(ev)) return;
    ev.preventDefault();
    depth++;
    ui.dropOverlay.hidden = false;
  });
  window.addEventListener('dragover', (ev) => {
    if (!hasFiles(ev)) return;
    ev.preventDefault();
    ev.dataTransfer.dropEffect = 'copy';
  });
  window.addEventListener('dragleave', () => {
    depth = Math.max(0, depth - 1);
    if (depth === 0) ui.dropOverlay.hidden = true;
  });
  window.addEventListener('drop', (ev) => {
    ev.preventDefault();
    depth = 0;
    ui.dropOverlay.hidden = true;
    const f = ev.dataTransfer?.files?.[0];
    if (f) openFile(f);
  });
  window.addEventListener('pagehide', () => engine?.terminate());
}

async function main() {
  wireUi();
  updateState();
  try {
    viewer = new Viewer(ui.canvas, { onRender: () => { hook.renders++; } });
  } catch (e) {
    viewer = null;
    showError({ kind: 'webgl', message: `3D view unavailable (${(e && e.message) || e}); the rest of the page works` });
  }
  ui.canvas.addEventListener('webglcontextlost', (ev) => {
    ev.preventDefault();
    showError({ kind: 'webgl', message: 'the WebGL context was lost' });
  });
  ui.canvas.addEventListener('webglcontextrestored', () => viewer?.requestRender());
  try {
    mm = await import('./meshmatch/meshmatch.mjs');
    // ?threads=0 forces the single-threaded build, ?threads=1 the threaded one; default: auto.
    const q = new URLSearchParams(location.search).get('threads');
    const threads = q === '0' || q === 'false' ? false : q === '1' || q === 'true' ? true : 'auto';
    engine = await mm.createEngine({ threads });
  } catch (e) {
    engine = null;
    ui.build.textContent = 'engine failed to start';
    showError(errorWithKind(e, 'internal'), 'engine');
    return;
  } finally {
    engineStartedResolve();
  }
  hook.threaded = Boolean(engine.threaded);
  renderBuild();
  updateState();
  await loadDefaults();
}

main();
