// meshmatch web page: loads meshes into the WebAssembly engine (running in a Web Worker). Three
// tabs: Match (match.mjs: the automatic matcher of two meshes, thesis ch. 7.1, and the QAP solver
// panel), Shape (the mesh report, the Laplace-Beltrami spectrum and eigenfunction colours,
// geodesic distance fields and landmark bounds (ch. 3) from a clicked vertex) and Align A → B
// (the Green's-function alignment of two meshes (ch. 5) from clicked or example constraints,
// shown as a color transfer and as the source blended onto the target).
//
// Test hooks: window.__meshmatch (see `hook` below and match.mjs; plain data),
// window.__meshmatchTest (helpers: screen positions of vertices, the match data) and data-testid
// attributes in index.html.
import { Viewer } from './viewer.mjs';
import { createMatchUi } from './match.mjs';
import { colorEigenfunction, cssFieldGradient, cssGradient, positionColors } from './colormap.mjs';

const K_DEFAULT = 30;
const K_MAX = 300;
const GEO_COUNT_MAX = 2000;
const EXAMPLE_CONSTRAINTS = 6;
// Constraint pair colors (sRGB), cycled.
const PAIR_COLORS = [0xff4d4d, 0x4da6ff, 0xffd24d, 0x4dff88, 0xd24dff, 0xff9a4d, 0x4dffee, 0xff4dc4];
const LANDMARK_COLOR = 0xffffff;
const SOURCE_COLOR = 0xff3b30;
const PROBE_COLOR = 0x00e5ff;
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
  k: $('k-input'), compute: $('compute'), laplacian: $('laplacian'),
  progress: $('progress'), progressBar: $('progress-bar'), progressLabel: $('progress-label'),
  slider: $('eigen-slider'), eigenIndex: $('eigen-index'), eigenLabel: $('eigen-label'),
  legendBar: $('legend-bar'), legendMin: $('legend-min'), legendMax: $('legend-max'),
  eigenvalues: $('eigenvalues'), eigenCount: $('eigen-count'),
  report: $('report'), canvas: $('canvas'), resetView: $('reset-view'),
  caption: $('mesh-caption'), busy: $('busy'), busyLabel: $('busy-label'),
  dropOverlay: $('drop-overlay'), help: $('help'), viewport: $('viewport'),
  viewSingle: $('view-single'), viewPair: $('view-pair'), viewMatch: $('view-match'), matchView: $('match-view'),
  geoCount: $('geo-count'), geoMethod: $('geo-method'), geoLandmarks: $('geo-landmarks'), geoInfo: $('geo-info'),
  geoProgress: $('geo-progress'), geoProgressBar: $('geo-progress-bar'), geoProgressLabel: $('geo-progress-label'),
  geoMode: $('geo-mode'), geoReadout: $('geo-readout'),
  geoLegendBar: $('geo-legend-bar'), geoLegendMid: $('geo-legend-mid'), geoLegendMax: $('geo-legend-max'),
  alignSource: $('align-source'), alignTarget: $('align-target'), alignExample: $('align-example'),
  alignClear: $('align-clear'), alignConstraints: $('align-constraints'), alignK: $('align-k'),
  alignIterations: $('align-iterations'), alignEmbedding: $('align-embedding'), alignRun: $('align-run'),
  alignStatus: $('align-status'),
  alignProgress: $('align-progress'), alignProgressBar: $('align-progress-bar'), alignProgressLabel: $('align-progress-label'),
  alignResult: $('align-result'), alignView: $('align-view'), alignLambda: $('align-lambda'), alignLambdaOut: $('align-lambda-out'),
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
  laplacian: 'intrinsic', // the operator of the spectrum and the heat geodesics (select #laplacian)
  eigenIndex: 1,          // eigenfunction used for coloring
  seconds: null,          // engine time of the spectrum shown
  renders: 0,             // frames drawn so far
  errors: 0,              // failures shown so far
  view: 'match',          // the tab: 'match' (matcher) | 'single' (one shape) | 'pair' (alignment: source and target)
  colorMode: 'eigen',     // single view: 'eigen' (eigenfunction) | 'geodesic' (distance field / bounds)
  geodesic: {
    state: 'idle',        // 'idle' | 'computing' | 'ready' | 'error'
    landmarks: 0,         // landmarks of the shown mesh
    landmarkMethod: null, // their field method
    landmarkSeconds: null,
    progress: [],         // fractions reported by the last landmarks() call
    source: null,         // source vertex of the field shown
    method: null,         // its method
    fieldSeconds: null,
    mode: 'field',        // coloring: 'field' | 'lower' | 'upper' | 'gap'
    scale: null,          // value at the top of the legend
    probe: null,          // { vertex, distance, lower, upper } of the hovered / pinned point
    pinned: false,
  },
  align: {
    state: 'idle',        // 'idle' | 'running' | 'done' | 'error'
    source: null, target: null, // entry keys
    constraints: [],      // [[source vertex, target vertex], ...]
    pending: null,        // { side: 'source' | 'target', vertex } waiting for its partner
    progress: [],         // [{ iteration, energy }] of the last run
    result: null,         // { k, iterations, energy: [...], finalEnergy, meanError, seconds, spectraSeconds, vertices }
    view: 'transfer',     // 'transfer' | 'blend'
    lambda: 0,
  },
};
window.__meshmatch = hook;
window.__meshmatchTest = {
  /** Client coordinates of a vertex of a shown mesh (slot 0: the single mesh / the source, 1: the target). */
  screenOf: (slot, vertex) => viewer?.screenOf(slot, vertex) ?? null,
};

let engineStartedResolve;
const engineStarted = new Promise((r) => { engineStartedResolve = r; }); // settles once createEngine is done
let mm = null;        // the meshmatch module
let engine = null;
let viewer = null;
let matchUi = null;   // the Match tab (match.mjs)
let loadedForMatch = null; // entries being put into the match slots (never pruned)
const entries = new Map(); // key -> { key, name, label, id, report, geometry, spectra: Map(k -> Promise), uploaded }
let current = null;        // entry shown
let shown = null;          // spectrum result shown, or null
let uploadCount = 0;
// bookkeeping for the state
let latestLoad = 0;        // token of the newest file load
let pendingLoads = 0;       // file / default loads in flight
let spectrumPending = false;
let lastOutcome = 'ok';
let geoBusy = false;       // landmarks() in flight
let fieldsPending = 0;     // distance() / bounds() calls in flight
// The pair view: source and target entries, their display geometries, constraints, result.
const pair = {
  source: null, target: null,
  geomS: null, geomT: null, blend: null, builtFor: null,
  offsets: null,
  constraints: [], pending: null,
  result: null, running: false, token: 0,
  view: 'transfer', lambda: 0,
};

// ------------------------------------------------------------------ state, errors, progress
function updateState() {
  hook.state = pendingLoads ? 'loading' : spectrumPending ? 'computing'
    : lastOutcome === 'error' ? 'error' : (current ? 'ready' : 'idle');
  document.body.dataset.state = hook.state;
  const busy = pendingLoads > 0 || spectrumPending || geoBusy || fieldsPending > 0 || pair.running;
  ui.busy.hidden = !busy;
  ui.busyLabel.textContent = pendingLoads ? 'reading mesh…' : spectrumPending ? 'computing spectrum…'
    : geoBusy ? 'computing landmarks…' : pair.running ? 'aligning…' : 'computing distances…';
  ui.compute.disabled = !current || !engine;
  ui.geoLandmarks.disabled = !current || !engine || geoBusy;
  const havePair = Boolean(engine && pair.source && pair.target);
  ui.alignRun.disabled = !havePair || pair.running;
  ui.alignExample.disabled = !havePair || pair.running || pair.source.report.vertices !== pair.target.report.vertices;
  ui.alignClear.disabled = pair.running || (pair.constraints.length === 0 && !pair.pending);
  ui.alignSource.disabled = ui.alignTarget.disabled = !engine || entries.size === 0 || pair.running;
  ui.viewSingle.disabled = !current;
  ui.viewPair.disabled = !havePair;
  ui.alignView.disabled = !pair.result;
  ui.alignLambda.disabled = !pair.result;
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

// The progress bars of the geodesics and alignment cards.
function setBar(box, bar, labelEl, fraction, label) {
  box.hidden = false;
  if (fraction == null) {
    box.classList.add('indeterminate');
    box.removeAttribute('aria-valuenow');
  } else {
    const pct = Math.max(0, Math.min(100, fraction * 100));
    box.classList.remove('indeterminate');
    bar.style.width = `${pct.toFixed(1)}%`;
    box.setAttribute('aria-valuenow', pct.toFixed(0));
  }
  labelEl.textContent = label ?? '';
}
function hideBar(box, bar) {
  box.hidden = true;
  box.classList.remove('indeterminate');
  bar.style.width = '0%';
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
  ['vertices', 'vertices'], ['point_cloud', 'point cloud (meshed over its points)'], ['point_cloud_normals', 'point cloud normals used'], ['faces', 'faces'],
  ['edges', 'edges'], ['components', 'components'],
  ['genus', 'genus'], ['euler_characteristic', 'Euler characteristic'], ['manifold', 'manifold'],
  ['boundary_loops', 'boundary loops'], ['boundary_edges', 'boundary edges'],
  ['non_manifold_edges', 'non-manifold edges'], ['non_manifold_vertices', 'non-manifold vertices'],
  ['inconsistent_edges', 'inconsistently oriented edges'], ['degenerate_faces', 'degenerate faces'],
  ['unreferenced_vertices', 'unreferenced vertices'], ['welded_vertices', 'welded vertices'],
  ['area', 'surface area'], ['bbox_diagonal', 'bounding box diagonal'], ['mean_edge_length', 'mean edge length'],
];
const BAD_IF_NONZERO = new Set(['non_manifold_edges', 'non_manifold_vertices', 'inconsistent_edges', 'degenerate_faces']);
const WARN_IF_NONZERO = new Set(['point_cloud', 'boundary_loops', 'boundary_edges', 'unreferenced_vertices', 'welded_vertices']);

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
  if (hook.view === 'pair') {
    ui.caption.replaceChildren();
    if (!pair.source || !pair.target) return;
    const strong = document.createElement('strong');
    strong.textContent = `${pair.source.name} → ${pair.target.name}`;
    const small = document.createElement('small');
    small.textContent = pair.view === 'blend' && pair.result
      ? `  source triangulation blended onto the target, λ = ${pair.lambda.toFixed(2)}`
      : '  left: source · right: target';
    ui.caption.append(strong, small);
    return;
  }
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
    if (hook.view === 'single') viewer?.colorsChanged();
  }
}

function renderTiming() {
  const parts = [];
  if (current?.loadSeconds != null) parts.push(`load ${current.loadSeconds.toFixed(2)} s`);
  if (shown) {
    const comp = shown.components > 1 ? `, ${shown.components} components` : '';
    const limited = shown.k < hook.k ? ' (k limited by the vertex count)' : '';
    const lap = shown.laplacian;
    const op = lap ? ` · ${lap.kind === 'intrinsic' ? `intrinsic Delaunay, ${fmtNum(lap.flips)} flips${lap.tufted ? ', tufted cover' : ''}` : 'cotan'}` : '';
    parts.push(`spectrum k=${shown.k}, n=${fmtNum(shown.n)}: ${shown.seconds.toFixed(2)} s${comp}${limited}${op}`);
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
  if (hook.view !== 'match') setView('single', false); // the Match tab stays; the Shape tab shows it later
  hook.colorMode = 'eigen';
  Viewer.resetColors(entry.geometry);
  viewer?.setGeometry(entry.geometry, fit);
  renderCaption();
  renderGeodesics();
  updateSingleMarkers();
  renderSpectrum();
  renderTiming();
  updateState();
  await computeSpectrum();
}

async function computeSpectrum() {
  const entry = current;
  if (!entry || !engine) return;
  const kWanted = hook.k;
  const laplacian = hook.laplacian;
  // At most n eigenpairs for tiny meshes.
  const k = Math.max(1, Math.min(kWanted, entry.report.vertices));
  const key = `${k}:${laplacian}`;
  let p = entry.spectra.get(key);
  const isCurrent = () => current === entry && hook.k === kWanted && hook.laplacian === laplacian;
  spectrumPending = true; // (a cached promise settles at once)
  updateState();
  if (!p) {
    setProgress(0, `computing k=${k}… 0%`);
    p = engine.spectrum(entry.id, {
      k, vectors: true, laplacian,
      onProgress: (f) => { if (isCurrent()) setProgress(f, `computing k=${k}… ${Math.round(f * 100)}%`); },
    });
    entry.spectra.set(key, p);
    p.catch(() => entry.spectra.delete(key));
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
  const geo = { landmarks: null, landmarkMethod: null, landmarkSeconds: null, source: null, method: null,
    field: null, fieldSeconds: null, bounds: null, probe: null, pinned: false, token: 0 };
  return { key, name, label, id, report, geometry, spectra: new Map(), uploaded, loadSeconds, geo };
}

function pruneUploaded() {
  const up = [...entries.values()].filter((e) => e.uploaded);
  while (up.length > MAX_UPLOADED) {
    const old = up.shift();
    if (old === current || matchUi?.uses(old) || loadedForMatch?.includes(old) || old === pair.source || old === pair.target) continue;
    entries.delete(old.key);
    ui.shape.querySelector(`option[value="${CSS.escape(old.key)}"]`)?.remove();
    old.geometry.dispose();
    engine.freeMesh(old.id).catch(() => {});
  }
  refreshAlignOptions();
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
  refreshAlignOptions();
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
  refreshAlignOptions();
  // The automatic match of the default pair starts by itself (unless meshes were dropped meanwhile).
  if (matchUi && !matchUi.source && !matchUi.target) matchUi.setSlots(entries.get('A'), entries.get('B'));
  if (!current) await show(entries.get(DEFAULTS[0].key)); // a dropped file may already be shown
  else updateState();
}

/** Loads files into the engine and the mesh lists (for the Match tab); rejects after showing the error. */
async function loadFiles(files) {
  await engineStarted;
  if (!engine) throw new Error('no engine');
  pendingLoads++;
  updateState();
  const loaded = [];
  try {
    for (const file of files) {
      try {
        const bytes = new Uint8Array(await file.arrayBuffer());
        loaded.push(await loadEntry(`file-${++uploadCount}`, file.name, `file: ${file.name}`, bytes, true));
      } catch (e) {
        showError(e, `cannot open ${file.name}`);
        throw e;
      }
    }
  } catch (e) {
    for (const en of loaded) { en.geometry.dispose(); engine.freeMesh(en.id).catch(() => {}); }
    throw e;
  } finally {
    pendingLoads--;
    updateState();
  }
  for (const en of loaded) {
    entries.set(en.key, en);
    addOption(en);
  }
  loadedForMatch = loaded;
  pruneUploaded();
  loadedForMatch = null;
  refreshAlignOptions();
  succeeded();
  return loaded;
}

function errorWithKind(e, kind) {
  if (e && typeof e.kind === 'string') return e;
  return { kind, message: (e && e.message) || String(e) };
}

// ------------------------------------------------------------------ views
function setView(v, render = true) {
  const was = hook.view;
  hook.view = v;
  document.body.dataset.view = v;
  ui.viewport.dataset.view = v;
  ui.viewport.hidden = v === 'match';
  ui.matchView.hidden = v !== 'match';
  ui.viewMatch.setAttribute('aria-pressed', String(v === 'match'));
  ui.viewSingle.setAttribute('aria-pressed', String(v === 'single'));
  ui.viewPair.setAttribute('aria-pressed', String(v === 'pair'));
  if (v === 'match') {
    if (was !== 'match') matchUi?.activate();
    return;
  }
  ui.help.textContent = v === 'pair'
    ? 'drag: orbit · right-drag / shift-drag: pan · wheel: zoom · R: reset view · click a point on one mesh, then its partner on the other'
    : 'drag: orbit · right-drag / shift-drag: pan · wheel: zoom · R: reset view · click: distance field from a vertex · shift-click: pin a second point';
  if (render) renderCaption();
}

function showSingleView() {
  if (!current) return;
  setView('single');
  viewer?.setGeometry(current.geometry, true);
  viewer?.setSlotMaterial(0, hook.colorMode === 'geodesic' ? 'field' : 'vertex');
  viewer?.colorsChanged(0); // colours may have changed while another tab was shown
  updateSingleMarkers();
  renderCaption();
  updateState();
}

function onPick(hit, ev) {
  if (hook.view === 'pair') onPairPick(hit);
  else onSinglePick(hit, ev);
}

function onHover(hit) {
  if (hook.view !== 'single' || !current) return;
  const g = current.geo;
  if (!g.field || g.pinned || hook.colorMode !== 'geodesic') return;
  const v = hit ? hit.vertex : null;
  if (v === g.probe) return;
  g.probe = v;
  renderReadout();
  updateSingleMarkers();
}

const vertexPosition = (geometry, v) => {
  const p = geometry.getAttribute('position');
  return [p.getX(v), p.getY(v), p.getZ(v)];
};

// ------------------------------------------------------------------ geodesics (single view)
function renderGeodesics() {
  const g = current?.geo;
  const has = Boolean(g?.landmarks);
  ui.geoInfo.textContent = has
    ? `${g.landmarks.length} landmarks (${g.landmarkMethod}, ${g.landmarkSeconds.toFixed(2)} s)`
    : 'no landmarks yet';
  for (const opt of ui.geoMode.options) if (opt.value !== 'field') opt.disabled = !has;
  if (!has && ui.geoMode.value !== 'field') ui.geoMode.value = 'field';
  hook.geodesic.landmarks = has ? g.landmarks.length : 0;
  hook.geodesic.landmarkMethod = has ? g.landmarkMethod : null;
  hook.geodesic.landmarkSeconds = has ? g.landmarkSeconds : null;
  hook.geodesic.source = g?.field ? g.source : null;
  hook.geodesic.method = g?.field ? g.method : null;
  hook.geodesic.fieldSeconds = g?.field ? g.fieldSeconds : null;
  renderReadout();
}

function renderReadout() {
  const g = current?.geo;
  const el = ui.geoReadout;
  el.replaceChildren();
  hook.geodesic.pinned = Boolean(g?.pinned);
  if (!g || !g.field) {
    el.textContent = 'click the mesh to pick a source vertex';
    hook.geodesic.probe = null;
    return;
  }
  const line = (parts) => {
    const div = document.createElement('div');
    for (const [text, strong] of parts) {
      const s = document.createElement(strong ? 'strong' : 'span');
      s.textContent = text;
      div.append(s);
    }
    el.append(div);
  };
  line([['source ', false], [`v${g.source}`, true], [` · ${g.method} field ${(g.fieldSeconds * 1000).toFixed(1)} ms`, false]]);
  if (g.probe == null) {
    hook.geodesic.probe = null;
    line([['hover the mesh for distances (shift-click pins a point)', false]]);
    return;
  }
  const q = g.probe;
  const probe = { vertex: q, distance: g.field[q], lower: g.bounds ? g.bounds.lower[q] : null,
    upper: g.bounds ? g.bounds.upper[q] : null };
  hook.geodesic.probe = probe;
  const f = (x) => (x == null ? '–' : Number.isFinite(x) ? fmtNum(x, 4) : '∞');
  line([[g.pinned ? 'pinned ' : 'at ', false], [`v${q}`, true], [': distance ', false], [f(probe.distance), true]]);
  if (g.bounds) {
    line([['lower ', false], [f(probe.lower), true], [' · upper ', false], [f(probe.upper), true],
      [' · gap ', false], [f(probe.upper - probe.lower), true]]);
  } else {
    line([['compute landmarks for bounds', false]]);
  }
}

function updateSingleMarkers() {
  if (!viewer || hook.view !== 'single' || !current) return;
  const g = current.geo, geom = current.geometry;
  viewer.setMarkers(0, 'landmarks', g.landmarks ? Array.from(g.landmarks, (v) => vertexPosition(geom, v)) : null,
    LANDMARK_COLOR, 0.011);
  const geodesic = hook.colorMode === 'geodesic' && g.field;
  viewer.setMarkers(0, 'source', geodesic ? [vertexPosition(geom, g.source)] : null, SOURCE_COLOR, 0.022);
  viewer.setMarkers(0, 'probe', geodesic && g.probe != null ? [vertexPosition(geom, g.probe)] : null, PROBE_COLOR, 0.018);
}

function showEigenColors() {
  if (hook.colorMode === 'eigen') return;
  hook.colorMode = 'eigen';
  if (hook.view === 'single') {
    viewer?.setSlotMaterial(0, 'vertex');
    updateSingleMarkers();
  }
}

const maxFinite = (a) => {
  let m = 0;
  for (let i = 0; i < a.length; i++) if (a[i] > m && Number.isFinite(a[i])) m = a[i];
  return m;
};

function applyGeodesicColors() {
  const entry = current;
  const g = entry?.geo;
  if (!g || !g.field || !viewer || hook.view !== 'single') return;
  let mode = ui.geoMode.value;
  if (mode !== 'field' && !g.bounds) mode = 'field';
  const n = entry.report.vertices;
  let values, scale;
  if (mode === 'gap') {
    values = new Float64Array(n);
    for (let i = 0; i < n; i++) values[i] = g.bounds.upper[i] - g.bounds.lower[i];
    scale = maxFinite(values);
  } else {
    values = mode === 'field' ? g.field : mode === 'lower' ? g.bounds.lower : g.bounds.upper;
    // One scale for the field and both bounds, so that they compare by color.
    scale = Math.max(maxFinite(g.field), g.bounds ? maxFinite(g.bounds.upper) : 0);
  }
  const inv = scale > 0 ? 1 / scale : 0;
  const t = new Float32Array(n);
  for (let i = 0; i < n; i++) t[i] = Number.isFinite(values[i]) ? values[i] * inv : NaN;
  Viewer.setField(entry.geometry, t);
  hook.colorMode = 'geodesic';
  hook.geodesic.mode = mode;
  hook.geodesic.scale = scale;
  viewer.setSlotMaterial(0, 'field');
  viewer.colorsChanged(0);
  ui.geoLegendMid.textContent = fmtNum(scale / 2, 3);
  ui.geoLegendMax.textContent = fmtNum(scale, 3);
  updateSingleMarkers();
  renderReadout();
}

async function computeLandmarks() {
  const entry = current;
  if (!entry || !engine || geoBusy) return;
  let count = Number.parseInt(ui.geoCount.value, 10);
  if (!Number.isFinite(count) || count < 1) count = 1;
  count = Math.min(count, GEO_COUNT_MAX, entry.report.vertices);
  ui.geoCount.value = String(count);
  const method = ui.geoMethod.value;
  clearError();
  if (hook.view !== 'single') showSingleView(); // the landmarks are drawn on the shape
  geoBusy = true;
  hook.geodesic.state = 'computing';
  hook.geodesic.progress = [];
  updateState();
  setBar(ui.geoProgress, ui.geoProgressBar, ui.geoProgressLabel, 0, `${method} landmark fields 0/${count}`);
  try {
    const r = await engine.landmarks(entry.id, {
      count, method, laplacian: hook.laplacian,
      onProgress: (f) => {
        hook.geodesic.progress.push(f);
        setBar(ui.geoProgress, ui.geoProgressBar, ui.geoProgressLabel, f,
          `${method} landmark fields ${Math.round(f * count)}/${count}`);
      },
    });
    const g = entry.geo;
    g.landmarks = r.landmarks;
    g.landmarkMethod = r.method;
    g.landmarkSeconds = r.seconds + r.setupSeconds;
    g.bounds = null;
    if (g.field) g.bounds = await engine.bounds(entry.id, { from: g.source });
    hook.geodesic.state = 'ready';
    if (current === entry) {
      renderGeodesics();
      updateSingleMarkers();
      if (hook.colorMode === 'geodesic') applyGeodesicColors();
    }
  } catch (e) {
    hook.geodesic.state = 'error';
    showError(e, `landmarks on ${entry.name}`);
  } finally {
    geoBusy = false;
    hideBar(ui.geoProgress, ui.geoProgressBar);
    updateState();
  }
}

async function selectSource(entry, v) {
  const g = entry.geo;
  const token = ++g.token;
  const method = ui.geoMethod.value;
  fieldsPending++;
  hook.geodesic.state = 'computing';
  updateState();
  try {
    const d = await engine.distance(entry.id, { source: v, method, laplacian: hook.laplacian });
    const b = g.landmarks ? await engine.bounds(entry.id, { from: v }) : null;
    if (token !== g.token) return;
    g.source = v;
    g.method = method;
    g.field = d.distances;
    g.fieldSeconds = d.seconds;
    g.bounds = b;
    g.probe = null;
    g.pinned = false;
    hook.geodesic.state = 'ready';
    if (current === entry && hook.view === 'single') {
      renderGeodesics();
      applyGeodesicColors();
    }
  } catch (e) {
    if (token !== g.token) return;
    hook.geodesic.state = 'error';
    showError(e, `distances on ${entry.name}`);
  } finally {
    fieldsPending--;
    updateState();
  }
}

function onSinglePick(hit, ev) {
  if (!current || !engine) return;
  const g = current.geo;
  if (ev?.shiftKey && g.field && hook.colorMode === 'geodesic') {
    // Pin (or unpin, on the background) the second point.
    g.pinned = Boolean(hit);
    g.probe = hit ? hit.vertex : null;
    renderReadout();
    updateSingleMarkers();
    return;
  }
  if (!hit) return;
  clearError();
  selectSource(current, hit.vertex);
}

function wireGeodesics() {
  ui.geoLandmarks.addEventListener('click', () => computeLandmarks());
  ui.geoMode.addEventListener('change', () => {
    hook.geodesic.mode = ui.geoMode.value;
    if (current?.geo.field) applyGeodesicColors();
  });
  ui.geoMethod.addEventListener('change', () => {
    // Show the current source's field by the newly chosen method.
    if (current?.geo.field && hook.colorMode === 'geodesic') selectSource(current, current.geo.source);
  });
}

// ------------------------------------------------------------------ alignment (pair view)
function refreshAlignOptions() {
  // In the order of the shape selector (the defaults first).
  const list = [...ui.shape.options].map((o) => entries.get(o.value)).filter(Boolean);
  for (const [sel, role] of [[ui.alignSource, 'source'], [ui.alignTarget, 'target']]) {
    const keep = (role === 'source' ? pair.source : pair.target)?.key;
    sel.replaceChildren(...list.map((e) => {
      const o = document.createElement('option');
      o.value = e.key;
      o.textContent = e.label;
      return o;
    }));
    if (keep && entries.has(keep)) sel.value = keep;
  }
  let changed = false;
  if (!pair.source || !entries.has(pair.source.key)) {
    pair.source = entries.get('A') ?? list[0] ?? null;
    changed = true;
  }
  if (!pair.target || !entries.has(pair.target.key)) {
    pair.target = entries.get('B') ?? list[1] ?? list[0] ?? null;
    changed = true;
  }
  if (pair.source) ui.alignSource.value = pair.source.key;
  if (pair.target) ui.alignTarget.value = pair.target.key;
  if (changed) resetPair();
  matchUi?.refreshOptions();
  updateState();
}

function resetPair() {
  pair.constraints = [];
  pair.pending = null;
  pair.result = null;
  pair.builtFor = null;
  pair.view = 'transfer';
  pair.lambda = 0;
  ui.alignView.value = 'transfer';
  ui.alignLambda.value = '0';
  ui.alignLambdaOut.textContent = '0.00';
  ui.alignStatus.textContent = '';
  ui.alignResult.textContent = '';
  hook.align.state = 'idle';
  hook.align.progress = [];
  hook.align.result = null;
  hook.align.source = pair.source?.key ?? null;
  hook.align.target = pair.target?.key ?? null;
  renderConstraints();
  if (hook.view === 'pair') buildPairScene(true);
}

function renderConstraints() {
  const el = ui.alignConstraints;
  el.replaceChildren();
  hook.align.constraints = pair.constraints.map((c) => [...c]);
  hook.align.pending = pair.pending ? { ...pair.pending } : null;
  hook.align.view = pair.view;
  hook.align.lambda = pair.lambda;
  if (pair.constraints.length === 0 && !pair.pending) {
    el.textContent = 'no constraints: open the pair view and click a point on one mesh, then its partner on the other';
    return;
  }
  const head = document.createElement('div');
  head.textContent = `${pair.constraints.length} constraint${pair.constraints.length === 1 ? '' : 's'}`;
  el.append(head);
  const list = document.createElement('div');
  pair.constraints.forEach(([s, t], i) => {
    const sw = document.createElement('span');
    sw.className = 'swatch';
    sw.style.background = `#${PAIR_COLORS[i % PAIR_COLORS.length].toString(16).padStart(6, '0')}`;
    const txt = document.createElement('span');
    txt.textContent = `${s}↔${t}`;
    list.append(sw, txt);
  });
  if (pair.pending) {
    const p = document.createElement('span');
    p.textContent = `  · ${pair.pending.side} v${pair.pending.vertex}: now click its partner on the ${pair.pending.side === 'source' ? 'target' : 'source'}`;
    list.append(p);
  }
  el.append(list);
}

function colorSourceAndTarget() {
  const src = pair.source, tgt = pair.target;
  positionColors(src.geometry.getAttribute('position').array, pair.geomS.getAttribute('color').array);
  const cs = pair.geomS.getAttribute('color').array;
  const ct = pair.geomT.getAttribute('color').array;
  const r = pair.result;
  if (r && r.targetToSource.length === tgt.report.vertices) {
    // Color transfer: the target pulls the source's colors through the map back.
    const T = r.targetToSource;
    for (let j = 0; j < T.length; j++) {
      const i = T[j];
      ct[3 * j] = cs[3 * i]; ct[3 * j + 1] = cs[3 * i + 1]; ct[3 * j + 2] = cs[3 * i + 2];
    }
  } else {
    ct.set(Viewer.neutralColors(tgt.report.vertices));
  }
  if (pair.blend) pair.blend.getAttribute('color').array.set(cs);
  for (const g of [pair.geomS, pair.geomT, pair.blend]) if (g) g.getAttribute('color').needsUpdate = true;
}

function buildPairScene(fit) {
  if (!viewer || !pair.source || !pair.target) return;
  const key = `${pair.source.key}>${pair.target.key}`;
  if (pair.builtFor !== key) {
    pair.geomS = Viewer.derivedGeometry(pair.source.geometry);
    pair.geomT = Viewer.derivedGeometry(pair.target.geometry);
    pair.blend = Viewer.derivedGeometry(pair.source.geometry, { ownPositions: true });
    pair.offsets = Viewer.sideBySide(pair.source.geometry, pair.target.geometry);
    pair.builtFor = key;
    fit = true;
  }
  colorSourceAndTarget();
  if (pair.view === 'blend' && pair.result) {
    applyBlend();
    pair.blend.computeVertexNormals();
    const a = pair.source.geometry.boundingSphere, b = pair.target.geometry.boundingSphere;
    const center = [(a.center.x + b.center.x) / 2, (a.center.y + b.center.y) / 2, (a.center.z + b.center.z) / 2];
    const radius = a.center.distanceTo(b.center) / 2 + Math.max(a.radius, b.radius);
    viewer.setSlots([{ geometry: pair.blend }], fit, { center, radius });
  } else {
    viewer.setSlots([{ geometry: pair.geomS, offset: pair.offsets[0] }, { geometry: pair.geomT, offset: pair.offsets[1] }], fit);
    updatePairMarkers();
  }
  renderCaption();
}

function updatePairMarkers() {
  if (!viewer || hook.view !== 'pair' || pair.view === 'blend' && pair.result) return;
  const colors = pair.constraints.map((_, i) => PAIR_COLORS[i % PAIR_COLORS.length]);
  const gs = pair.source.geometry, gt = pair.target.geometry;
  viewer.setMarkers(0, 'constraints', pair.constraints.map(([s]) => vertexPosition(gs, s)), colors, 0.02);
  viewer.setMarkers(1, 'constraints', pair.constraints.map(([, t]) => vertexPosition(gt, t)), colors, 0.02);
  const p = pair.pending;
  viewer.setMarkers(0, 'pending', p && p.side === 'source' ? [vertexPosition(gs, p.vertex)] : null, 0xffffff, 0.026);
  viewer.setMarkers(1, 'pending', p && p.side === 'target' ? [vertexPosition(gt, p.vertex)] : null, 0xffffff, 0.026);
}

function showPairView() {
  if (!pair.source || !pair.target) return;
  setView('pair');
  buildPairScene(true);
  updateState();
}

function onPairPick(hit) {
  if (!hit || (pair.view === 'blend' && pair.result) || pair.running) return;
  const side = hit.slot === 0 ? 'source' : 'target';
  if (!pair.pending || pair.pending.side === side) {
    pair.pending = { side, vertex: hit.vertex };
  } else {
    const s = side === 'source' ? hit.vertex : pair.pending.vertex;
    const t = side === 'target' ? hit.vertex : pair.pending.vertex;
    pair.constraints.push([s, t]);
    pair.pending = null;
  }
  renderConstraints();
  updatePairMarkers();
  updateState();
}

// Farthest-point sampling (Euclidean) of `count` vertices, from vertex 0.
function farthestPoints(positions, count) {
  const n = positions.length / 3;
  const dist = new Float64Array(n).fill(Infinity);
  const out = [];
  let next = 0;
  for (let c = 0; c < Math.min(count, n); c++) {
    out.push(next);
    const x = positions[3 * next], y = positions[3 * next + 1], z = positions[3 * next + 2];
    let best = 0, bestD = -1;
    for (let i = 0; i < n; i++) {
      const d = Math.hypot(positions[3 * i] - x, positions[3 * i + 1] - y, positions[3 * i + 2] - z);
      if (d < dist[i]) dist[i] = d;
      if (dist[i] > bestD) { bestD = dist[i]; best = i; }
    }
    next = best;
  }
  return out;
}

function useExampleConstraints() {
  const src = pair.source, tgt = pair.target;
  if (!src || !tgt) return;
  if (src.report.vertices !== tgt.report.vertices) {
    showError({ kind: 'usage', message: 'example constraints need two meshes whose vertices correspond by index' }, 'align');
    return;
  }
  clearError();
  const ids = farthestPoints(src.geometry.getAttribute('position').array, EXAMPLE_CONSTRAINTS);
  pair.constraints = ids.map((i) => [i, i]);
  pair.pending = null;
  renderConstraints();
  if (hook.view !== 'pair') showPairView();
  else updatePairMarkers();
  updateState();
}

function meanIndexError(map, target) {
  // Mean |y_T(i) − y_i| / √area for meshes whose vertices correspond by index.
  const p = target.geometry.getAttribute('position').array;
  let s = 0;
  for (let i = 0; i < map.length; i++) {
    const j = map[i];
    s += Math.hypot(p[3 * j] - p[3 * i], p[3 * j + 1] - p[3 * i + 1], p[3 * j + 2] - p[3 * i + 2]);
  }
  return s / map.length / Math.sqrt(target.report.area);
}

async function runAlign() {
  const src = pair.source, tgt = pair.target;
  if (!engine || !src || !tgt || pair.running) return;
  clearError();
  if (pair.constraints.length === 0) {
    showError({ kind: 'usage', message: 'no constraints: click corresponding points in the pair view, or use the example constraints' }, 'align');
    return;
  }
  const readInt = (el, lo, hi, dflt) => {
    let v = Number.parseInt(el.value, 10);
    if (!Number.isFinite(v)) v = dflt;
    v = Math.max(lo, Math.min(hi, v));
    el.value = String(v);
    return v;
  };
  const k = readInt(ui.alignK, 3, Math.min(200, src.report.vertices, tgt.report.vertices), 20);
  const iterations = readInt(ui.alignIterations, 0, 200, 20);
  const embedding = ui.alignEmbedding.value;
  const token = ++pair.token;
  pair.running = true;
  hook.align.state = 'running';
  hook.align.progress = [];
  ui.alignStatus.textContent = '';
  if (hook.view !== 'pair') showPairView();
  updateState();
  setBar(ui.alignProgress, ui.alignProgressBar, ui.alignProgressLabel, null, `spectra (k=${k})…`);
  const t0 = performance.now();
  try {
    const r = await engine.align(src.id, tgt.id, {
      constraints: Int32Array.from(pair.constraints.flat()), k, iterations, embedding,  // (align's own operator default: cotan)
      onProgress: ({ iteration, energy }) => {
        hook.align.progress.push({ iteration, energy });
        setBar(ui.alignProgress, ui.alignProgressBar, ui.alignProgressLabel, iterations ? iteration / iterations : 1,
          `iteration ${iteration}/${iterations} · energy ${fmtNum(energy, 4)}`);
      },
    });
    if (token !== pair.token || src !== pair.source || tgt !== pair.target) return;
    const sameCount = src.report.vertices === tgt.report.vertices;
    const meanError = sameCount ? meanIndexError(r.sourceToTarget, tgt) : null;
    pair.result = r;
    hook.align.result = {
      k, iterations, embedding, energy: Array.from(r.energy), finalEnergy: r.energy[r.energy.length - 1],
      meanError, seconds: r.seconds, spectraSeconds: r.spectraSeconds, vertices: r.sourceToTarget.length,
      wallSeconds: (performance.now() - t0) / 1000,
    };
    hook.align.state = 'done';
    const lines = [
      `${pair.constraints.length} constraints, k=${k}, ${iterations} iterations (${embedding})`,
      `energy ${fmtNum(r.energy[0], 4)} → ${fmtNum(r.energy[r.energy.length - 1], 4)}`,
      `alignment ${r.seconds.toFixed(2)} s + spectra ${r.spectraSeconds.toFixed(2)} s`,
    ];
    if (meanError != null) lines.push(`mean error if vertex i ↔ i: ${fmtNum(meanError, 3)} (/√area)`);
    ui.alignResult.replaceChildren(...lines.map((l) => {
      const d = document.createElement('div');
      d.textContent = l;
      return d;
    }));
    ui.alignStatus.textContent = 'done';
    if (hook.view === 'pair') buildPairScene(false);
  } catch (e) {
    if (token !== pair.token) return;
    hook.align.state = 'error';
    ui.alignStatus.textContent = 'failed';
    showError(e, 'alignment');
  } finally {
    if (token === pair.token) {
      pair.running = false;
      hideBar(ui.alignProgress, ui.alignProgressBar);
    }
    updateState();
  }
}

function applyBlend() {
  const r = pair.result;
  if (!r || !pair.blend) return;
  const x = pair.source.geometry.getAttribute('position').array;
  const y = pair.target.geometry.getAttribute('position').array;
  const out = pair.blend.getAttribute('position').array;
  const l = pair.lambda, T = r.sourceToTarget;
  for (let i = 0; i < T.length; i++) {
    const j = T[i];
    out[3 * i] = (1 - l) * x[3 * i] + l * y[3 * j];
    out[3 * i + 1] = (1 - l) * x[3 * i + 1] + l * y[3 * j + 1];
    out[3 * i + 2] = (1 - l) * x[3 * i + 2] + l * y[3 * j + 2];
  }
  pair.blend.getAttribute('position').needsUpdate = true;
}

function setPairView(v) {
  const changed = pair.view !== v;
  pair.view = v;
  ui.alignView.value = v;
  hook.align.view = v;
  if (hook.view !== 'pair') showPairView();
  else buildPairScene(changed);
}

function wireAlign() {
  ui.viewSingle.addEventListener('click', () => showSingleView());
  ui.viewMatch.addEventListener('click', () => { setView('match'); updateState(); });
  ui.viewPair.addEventListener('click', () => showPairView());
  const pick = (sel, role) => sel.addEventListener('change', () => {
    const e = entries.get(sel.value);
    if (!e) return;
    if (role === 'source') pair.source = e; else pair.target = e;
    clearError();
    resetPair();
    updateState();
  });
  pick(ui.alignSource, 'source');
  pick(ui.alignTarget, 'target');
  ui.alignExample.addEventListener('click', () => useExampleConstraints());
  ui.alignClear.addEventListener('click', () => {
    pair.constraints = [];
    pair.pending = null;
    renderConstraints();
    updatePairMarkers();
    updateState();
  });
  ui.alignRun.addEventListener('click', () => runAlign());
  ui.alignView.addEventListener('change', () => setPairView(ui.alignView.value));
  ui.alignLambda.addEventListener('input', () => {
    pair.lambda = Number(ui.alignLambda.value);
    ui.alignLambdaOut.textContent = pair.lambda.toFixed(2);
    hook.align.lambda = pair.lambda;
    if (!pair.result) return;
    if (pair.view !== 'blend' || hook.view !== 'pair') {
      setPairView('blend');
    } else {
      applyBlend();
      viewer?.positionsChanged(0);
      renderCaption();
    }
  });
}

// ------------------------------------------------------------------ UI wiring
function wireUi() {
  ui.legendBar.style.background = cssGradient();
  ui.geoLegendBar.style.background = cssFieldGradient();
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
  ui.laplacian.addEventListener('change', () => {
    hook.laplacian = ui.laplacian.value === 'cotan' ? 'cotan' : 'intrinsic';
    recompute();
    // The current heat field follows the operator too.
    if (current?.geo.field && current.geo.method === 'heat' && hook.colorMode === 'geodesic') selectSource(current, current.geo.source);
  });
  ui.compute.addEventListener('click', recompute);
  ui.slider.addEventListener('input', () => {
    showEigenColors();
    applyEigenfunction(Number(ui.slider.value));
  });
  ui.eigenvalues.addEventListener('click', (ev) => {
    const li = ev.target.closest('li');
    if (!li || !shown) return;
    showEigenColors();
    ui.slider.value = li.dataset.index;
    applyEigenfunction(Number(li.dataset.index));
  });
  ui.resetView.addEventListener('click', () => viewer?.resetView());
  wireGeodesics();
  wireAlign();
  window.addEventListener('keydown', (ev) => {
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    const t = ev.target;
    if (t instanceof HTMLElement && (t.isContentEditable || /^(INPUT|SELECT|TEXTAREA)$/.test(t.tagName)) &&
        !(t instanceof HTMLInputElement && t.type === 'range')) return;
    if (ev.key === 'r' || ev.key === 'R') {
      if (hook.view === 'match') matchUi?.resetView(); else viewer?.resetView();
      ev.preventDefault();
      return;
    }
    if (hook.view === 'match' && matchUi?.handleKey(ev)) ev.preventDefault();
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
    const files = [...(ev.dataTransfer?.files ?? [])];
    if (!files.length) return;
    const t = ev.target instanceof Element ? ev.target : null;
    const inTools = Boolean(t?.closest('#viewport'));
    const inMatch = Boolean(t?.closest('#match-view'));
    if (matchUi && (files.length >= 2 || inMatch || (!inTools && hook.view === 'match'))) {
      // Two files: source and target. One: replaces the mesh of the view it lands on (else the selected slot).
      const pane = t?.closest('[data-slot]');
      const side = pane?.dataset.slot ?? matchUi.selected;
      if (hook.view !== 'match') { setView('match'); updateState(); }
      matchUi.openFiles(files, side);
      return;
    }
    openFile(files[0]);
  });
  window.addEventListener('pagehide', () => engine?.terminate());
}

async function main() {
  wireUi();
  setView('match');
  updateState();
  matchUi = createMatchUi({
    hook,
    engine: () => engine,
    entries: () => [...ui.shape.options].map((o) => entries.get(o.value)).filter(Boolean),
    entry: (key) => entries.get(key) ?? null,
    loadFiles,
    showError, clearError,
    isActive: () => hook.view === 'match',
    onChange: () => updateState(),
  });
  try {
    viewer = new Viewer(ui.canvas, { onRender: () => { hook.renders++; }, onPick, onHover,
      hoverActive: () => hook.view === 'single' && hook.colorMode === 'geodesic' && Boolean(current?.geo.field) && !current.geo.pinned,
    });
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
  matchUi.refreshOptions();
  updateState();
  await loadDefaults();
}

main();
