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
import { createGeodesics } from './app/geodesics.mjs';
import { createAlignTab } from './app/align_tab.mjs';
import { createEnsembleTab } from './app/ensemble_tab.mjs';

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
  viewEnsemble: $('view-ensemble'), ensFiles: $('ens-files'), ensList: $('ens-list'), ensIterations: $('ens-iterations'), ensConsistency: $('ens-consistency'),
  ensRun: $('ens-run'), ensCancel: $('ens-cancel'), ensProgress: $('ens-progress'), ensResult: $('ens-result'),
  ensShow: $('ens-show'), ensSample: $('ens-sample'), ensZero: $('ens-zero'), ensSliders: $('ens-sliders'),
  ensPlot: $('ens-plot'), ensExportGlb: $('ens-export-glb'), ensExportJson: $('ens-export-json'),
  ensParts: $('ens-parts'), ensDemo: $('ens-demo'), ensPartsPanel: $('ens-parts-panel'), ensPartsFiles: $('ens-parts-files'),
  ensPaintInput: $('ens-paint-input'), ensPaintType: $('ens-paint-type'), ensPaintRadius: $('ens-paint-radius'),
  ensPaint: $('ens-paint'), ensUndo: $('ens-undo'), ensExportLabels: $('ens-export-labels'), ensPartsStatus: $('ens-parts-status'),
  ensPartsResult: $('ens-parts-result'), ensPartsShow: $('ens-parts-show'), ensSwaps: $('ens-swaps'),
  ensPartsSample: $('ens-parts-sample'), ensPartsZero: $('ens-parts-zero'), ensPartSliders: $('ens-part-sliders'),
  ensMeasureType: $('ens-measure-type'), ensPartsPlot: $('ens-parts-plot'), ensAssemblyInfo: $('ens-assembly-info'),
  ensExportAssembly: $('ens-export-assembly'), ensExportPartsModel: $('ens-export-parts-model'),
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

// The parts of this tab (geodesics.mjs, align_tab.mjs) reach the shell and each other
// through m: getters, so the order of the declarations does not matter.
const m = {
  get EXAMPLE_CONSTRAINTS() { return EXAMPLE_CONSTRAINTS; }, get GEO_COUNT_MAX() { return GEO_COUNT_MAX; },
  get LANDMARK_COLOR() { return LANDMARK_COLOR; }, get PAIR_COLORS() { return PAIR_COLORS; },
  get PROBE_COLOR() { return PROBE_COLOR; }, get SOURCE_COLOR() { return SOURCE_COLOR; },
  get clearError() { return clearError; }, get current() { return current; }, get engine() { return engine; },
  get entries() { return entries; },
  get fieldsPending() { return fieldsPending; }, set fieldsPending(v) { fieldsPending = v; },
  get fmtNum() { return fmtNum; }, get geoBusy() { return geoBusy; }, set geoBusy(v) { geoBusy = v; },
  get hideBar() { return hideBar; }, get hook() { return hook; }, get matchUi() { return matchUi; },
  get pair() { return pair; }, get renderCaption() { return renderCaption; }, get setBar() { return setBar; },
  get setView() { return setView; }, get showError() { return showError; },
  get showSingleView() { return showSingleView; }, get ui() { return ui; },
  get updateState() { return updateState; }, get vertexPosition() { return vertexPosition; },
  get viewer() { return viewer; }, get mm() { return mm; },
};
const { renderGeodesics, renderReadout, updateSingleMarkers, showEigenColors, applyGeodesicColors, computeLandmarks, selectSource, onSinglePick, wireGeodesics } = createGeodesics(m);
const { wireEnsemble, ensembleReady } = createEnsembleTab(m);
const { refreshAlignOptions, resetPair, renderConstraints, colorSourceAndTarget, buildPairScene, updatePairMarkers, showPairView, onPairPick, useExampleConstraints, runAlign, applyBlend, setPairView, wireAlign } = createAlignTab(m);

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
  if (hook.view === 'ensemble') {
    ui.caption.textContent = 'ensemble: the mean shape morphed by the sliders, or an input with the colours of the first';
    return;
  }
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
  ui.viewEnsemble.setAttribute('aria-pressed', String(v === 'ensemble'));
  if (v === 'match') {
    if (was !== 'match') matchUi?.activate();
    return;
  }
  ui.help.textContent = v === 'ensemble'
    ? 'drag: orbit · right-drag / shift-drag: pan · wheel: zoom · R: reset view · the sliders morph the mean along each mode'
    : v === 'pair'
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
  else if (hook.view === 'single') onSinglePick(hit, ev);  // not on the Ensemble tab's meshes (a click there paints or nothing)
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
  wireEnsemble();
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
  ensembleReady();
  updateState();
  await loadDefaults();
}

main();
