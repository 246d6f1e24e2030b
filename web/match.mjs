// The matcher view of the web page (thesis ch. 7.1): two meshes side by side in two linked
// views, the automatic match (landmark geodesics → feature points → the isometry QAP with its
// certificate and k best solutions → PMF → Green's-function alignment) with one progress bar per
// stage, the correspondence as colour / checkerboard transfer (through the refine stage's
// vertex-to-point map, or the map before refinement: the "precise map" toggle) and as numbered
// sparse matches with lines between the views, the k best QAP solutions to choose from, user-added and removed
// correspondences, exports (CSV, JSON, report), the QAP bound curve, and the QAP solver panel
// (a QAPLIB .dat or the shape QAP of the two meshes, issue 4 item 7).
//
// createMatchUi(ctx) wires it up; app.mjs owns the engine, the mesh entries and the tabs.
// State for tests: window.__meshmatch.match and window.__meshmatch.qap (plain data).
import { Viewer } from './viewer.mjs';
import { positionColors } from './colormap.mjs';
import { drawBoundsPlot } from './plot.mjs';

export const STAGES = ['prepare', 'features', 'qap', 'pmf', 'align', 'refine'];
const RERUN_STAGES = new Set(['pmf', 'align', 'refine']);
// Correspondence colours (sRGB), by feature index: the same feature keeps its colour and number
// across QAP solutions; user-added pairs continue the sequence.
const COLORS = [0xff4d4d, 0x4da6ff, 0xffd24d, 0x4dff88, 0xd24dff, 0xff9a4d, 0x4dffee, 0xff4dc4,
  0xb3ff4d, 0x8c7bff, 0xffb3b3, 0x00c2a8, 0xe6e6e6, 0xc98f3e, 0x7fd1ff, 0xff7aa8, 0x9be37a, 0xffe08a,
  0xa0a0ff, 0xff6f3c];
const hex = (c) => `#${c.toString(16).padStart(6, '0')}`;
const NS = 'http://www.w3.org/2000/svg';
const MAX_PROGRESS = 5000; // progress events kept in the hook

const fmt = (x, digits = 4) => {
  if (typeof x !== 'number') return String(x);
  if (!Number.isFinite(x)) return x > 0 ? '∞' : x < 0 ? '−∞' : '–';
  if (Number.isInteger(x)) return x.toLocaleString('en-US');
  const a = Math.abs(x);
  if (a === 0) return '0';
  return a < 1e-3 || a >= 1e6 ? x.toExponential(digits - 1) : Number(x.toPrecision(digits)).toString();
};
const pct = (x) => `${(100 * x).toFixed(x < 0.001 ? 3 : 2)} %`;
const baseName = (name) => String(name || 'mesh').replace(/\.[^.]+$/, '').replace(/[^A-Za-z0-9_-]+/g, '_') || 'mesh';

const vertexPosition = (geometry, v) => {
  const p = geometry.getAttribute('position');
  return [p.getX(v), p.getY(v), p.getZ(v)];
};

/** Permutation p composed with q⁻¹ is an involution ≠ id: a swap of pairs (a symmetric flip?). */
function isPairSwap(p, q) {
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

export function createMatchUi(ctx) {
  const $ = (id) => document.getElementById(id);
  const ui = {
    view: $('match-view'), panes: $('match-panes'), overlay: $('match-overlay'),
    paneS: $('pane-source'), paneT: $('pane-target'), canvasS: $('canvas-source'), canvasT: $('canvas-target'),
    captionS: $('caption-source'), captionT: $('caption-target'),
    selS: $('match-source'), selT: $('match-target'), slotS: $('slot-source'), slotT: $('slot-target'),
    fileS: $('match-file-source'), fileT: $('match-file-target'), files: $('match-files'),
    run: $('match-run'), cancel: $('match-cancel'), status: $('match-status'), stages: $('match-stages'),
    summary: $('match-summary'), plot: $('match-plot'), solutions: $('solutions'),
    corrList: $('corr-list'), corrCount: $('corr-count'), corrPending: $('corr-pending'),
    rerun: $('match-rerun'), resetEdits: $('match-reset-edits'),
    exportCsv: $('export-csv'), exportJson: $('export-json'), exportReport: $('export-report'),
    display: $('match-display'), lines: $('match-lines'), link: $('match-link'), resetView: $('match-reset-view'),
    refined: $('match-refined'), refinedNote: $('match-refined-note'),
    busy: $('match-busy'), busyLabel: $('match-busy-label'),
    qapCard: $('qap-card'), qapFile: $('qap-file'), qapFileName: $('qap-file-name'), qapRelaxation: $('qap-relaxation'),
    qapExact: $('qap-exact'), qapKBest: $('qap-kbest'), qapTime: $('qap-time'), qapSolve: $('qap-solve'),
    qapCancel: $('qap-cancel'), qapPoints: $('qap-points'), qapShape: $('qap-shape'), qapLive: $('qap-live'),
    qapPlot: $('qap-plot'), qapResult: $('qap-result'), qapShow: $('qap-show'),
  };

  const hook = ctx.hook;
  hook.match = {
    state: 'idle',        // 'idle' | 'running' | 'done' | 'error' | 'cancelled'
    run: null,            // 'match' | 'rematch' (the running or last call)
    runs: 0,              // completed match / rematch calls
    source: null, target: null, // { key, name, vertices }
    selected: 'source',   // slot a single dropped / opened file replaces
    progress: [],         // [{ stage, fraction }] of the running / last call
    stages: {},           // stage -> { fraction, seconds, status: 'idle'|'running'|'done'|'kept' }
    result: null,         // summary of the match shown (see renderResult)
    correspondences: [],  // [{ number, source, target, origin: 'qap' | 'user', feature }]
    pending: null,        // source vertex waiting for its target partner
    selectedCorr: null,   // number of the selected correspondence
    hoverCorr: null,
    dirty: false,         // edits not yet applied (Re-run)
    edits: { added: [], removed: [] },
    exports: null,        // { csv, json, report } blob URLs
    display: 'both', lines: true, linked: true,
    // The "precise map (refined)" toggle: true shows the result's refined map (its vertex-to-point
    // map when it has one), false the map before refinement, computed on first use by a second
    // match with refine: false (then freed). shown: which map coloured the target; transfer:
    // 'points' (barycentric blend of the source colours at each target vertex's point) or
    // 'vertices' (the colour of one source vertex); unrefined: the state of that second match.
    refined: true, shown: null, transfer: null,
    unrefined: { state: 'idle', seconds: null },
    renders: 0,
    overlay: { lines: 0, markers: 0 },
  };
  hook.qap = {
    state: 'idle',        // 'idle' | 'running' | 'done' | 'error' | 'cancelled'
    kind: null,           // 'dat' | 'shape'
    file: null,
    progress: [],         // [{ phase, iteration, nodes, lowerBound, upperBound, seconds }]
    result: null,         // { n, lowerBound, upperBound, permutation, gap, certified, seconds, iterations, nodes, kBest }
    points: null,         // shape QAP: [[source vertex, target vertex], ...] (pair i ↔ permutation[i])
  };

  const st = {
    source: null, target: null, selected: 'source',
    result: null, resultFor: null, firstSeconds: null, wall: null,
    // result bookkeeping for the map before refinement: a serial per result shown, how it came
    // (match / rematch) and the edits it applied
    resultSerial: 0, resultKind: null, resultEdits: null,
    refined: true, unrefined: null,  // { serial, state, abort, targetToSource, targetToSourcePoints, ... }
    running: null, abort: null, token: 0,
    added: new Map(), removed: new Set(), appliedSig: '',
    pending: null, selectedCorr: null, hoverCorr: null,
    display: 'both', lines: true, linked: true,
    geomS: null, geomT: null, builtFor: null,
    occlusion: new Map(), occlusionTimer: 0, overlayPending: false,
    exportUrls: [],
  };
  const qs = {
    running: false, abort: null, token: 0, datText: null, datName: null,
    live: { lower: [], upper: [], iteration: [] }, result: null, kind: null, pointsFor: null,
  };

  // ---------------------------------------------------------------- viewers
  let viewerS = null, viewerT = null;
  const link = (from) => {
    if (!st.linked || !viewerS || !viewerT) return;
    (from === viewerS ? viewerT : viewerS).copyViewFrom(from);
  };
  try {
    const opts = (slot) => ({
      onRender: () => { hook.match.renders++; scheduleOverlay(); },
      onPick: (hit) => onPick(slot, hit),
      onViewChange: (v) => { link(v); scheduleOcclusion(); },
      hoverActive: () => false,
    });
    viewerS = new Viewer(ui.canvasS, opts('source'));
    viewerT = new Viewer(ui.canvasT, opts('target'));
  } catch (e) {
    viewerS = viewerT = null;
    ctx.showError({ kind: 'webgl', message: `3D views unavailable (${(e && e.message) || e}); the rest of the page works` });
  }
  for (const c of [ui.canvasS, ui.canvasT]) {
    c.addEventListener('webglcontextlost', (ev) => { ev.preventDefault(); ctx.showError({ kind: 'webgl', message: 'the WebGL context was lost' }); });
  }
  const viewerOf = (side) => (side === 'source' ? viewerS : viewerT);

  // ---------------------------------------------------------------- helpers
  const engine = () => ctx.engine();
  const busy = () => Boolean(st.running);
  const pairKey = () => (st.source && st.target ? `${st.source.key}>${st.target.key}` : null);
  const currentResult = () => (st.result && st.resultFor === pairKey() ? st.result : null);

  function setBar(box, fraction, label, status) {
    const bar = box.querySelector('.progress-bar');
    const lab = box.querySelector('.progress-label');
    box.classList.toggle('done', status === 'done' || status === 'kept');
    box.classList.toggle('running', status === 'running');
    box.classList.toggle('failed', status === 'failed');
    const p = Math.max(0, Math.min(100, (fraction ?? 0) * 100));
    bar.style.width = `${p.toFixed(1)}%`;
    box.setAttribute('aria-valuenow', p.toFixed(0));
    lab.textContent = label ?? '';
  }
  const stageBox = (stage) => ui.stages.querySelector(`[data-testid=stage-${stage}]`);

  function renderStages() {
    for (const s of STAGES) {
      const info = hook.match.stages[s] ?? { fraction: 0, status: 'idle', seconds: null };
      let label = '';
      if (info.status === 'running') label = `${Math.round(info.fraction * 100)} %`;
      else if (info.status === 'done' && info.off) label = 'off';
      else if (info.status === 'done') label = info.seconds != null ? `${info.seconds.toFixed(2)} s` : 'done';
      else if (info.status === 'kept') label = info.seconds != null ? `kept (${info.seconds.toFixed(2)} s)` : 'kept';
      else if (info.status === 'failed') label = 'stopped';
      setBar(stageBox(s), info.status === 'idle' ? 0 : info.status === 'running' || info.status === 'failed' ? info.fraction : 1,
        label, info.status);
    }
  }

  function resetStages(kind) {
    hook.match.stages = {};
    for (const s of STAGES) {
      const kept = kind === 'rematch' && !RERUN_STAGES.has(s);
      hook.match.stages[s] = { fraction: kept ? 1 : 0, status: kept ? 'kept' : 'idle',
        seconds: kept ? st.firstSeconds?.[s] ?? null : null };
    }
    renderStages();
  }

  function onStageProgress({ stage, fraction }) {
    const idx = STAGES.indexOf(stage);
    if (idx < 0) return;
    if (hook.match.progress.length < MAX_PROGRESS) hook.match.progress.push({ stage, fraction });
    for (let i = 0; i < idx; i++) {
      const s = hook.match.stages[STAGES[i]];
      if (s.status === 'running' || s.status === 'idle') { s.status = 'done'; s.fraction = 1; }
    }
    const s = hook.match.stages[stage];
    s.status = 'running';
    s.fraction = Math.max(0, Math.min(1, Number(fraction) || 0));
    ui.busyLabel.textContent = `${stage} ${Math.round(s.fraction * 100)} %`;
    renderStages();
  }

  // ---------------------------------------------------------------- slots
  function slotInfo(e) {
    return e ? { key: e.key, name: e.name, vertices: e.report.vertices } : null;
  }

  function refreshOptions() {
    const list = ctx.entries();
    for (const [sel, side] of [[ui.selS, 'source'], [ui.selT, 'target']]) {
      const keep = st[side]?.key;
      sel.replaceChildren(...list.map((e) => {
        const o = document.createElement('option');
        o.value = e.key;
        o.textContent = e.label;
        o.title = e.label;
        return o;
      }));
      if (keep) sel.value = keep;
    }
    // a freed entry cannot stay in a slot
    for (const side of ['source', 'target']) {
      if (st[side] && !list.includes(st[side])) st[side] = null;
    }
    updateUi();
  }

  /** Puts meshes into the slots (null: keep); starts the automatic match when both are set. */
  function setSlots(source, target, { run = true } = {}) {
    const before = pairKey();
    if (source) st.source = source;
    if (target) st.target = target;
    if (pairKey() !== before) {
      // a new pair: whatever ran or was shown belongs to the old one
      cancelRun();
      dropResult();
      st.added.clear();
      st.removed.clear();
      st.appliedSig = '';
      st.pending = null;
      st.selectedCorr = null;
      resetStages('match');
      hook.match.state = 'idle';
      hook.match.progress = [];
      ui.status.textContent = '';
    }
    hook.match.source = slotInfo(st.source);
    hook.match.target = slotInfo(st.target);
    if (st.source) ui.selS.value = st.source.key;
    if (st.target) ui.selT.value = st.target.key;
    buildViews();
    updateUi();
    if (run && st.source && st.target && pairKey() !== before) startMatch();
  }

  function dropResult() {
    const r = st.result;
    st.result = null;
    st.resultFor = null;
    st.firstSeconds = null;
    st.resultSerial++;
    st.resultKind = null;
    st.resultEdits = null;
    stopUnrefined();
    hook.match.result = null;
    if (r && engine()) engine().freeMatch?.(r.id).catch(() => {});
    renderResult();
  }

  function select(side) {
    st.selected = side;
    hook.match.selected = side;
    ui.paneS.classList.toggle('selected', side === 'source');
    ui.paneT.classList.toggle('selected', side === 'target');
    ui.slotS.classList.toggle('selected', side === 'source');
    ui.slotT.classList.toggle('selected', side === 'target');
  }

  function uses(entry) {
    return entry === st.source || entry === st.target;
  }

  // ---------------------------------------------------------------- views and colours
  function buildViews() {
    if (!viewerS || !viewerT) return;
    const key = pairKey() ?? `${st.source?.key ?? '-'}>${st.target?.key ?? '-'}`;
    let fit = false;
    if (st.builtFor !== key) {
      const oldS = st.geomS?.sourceKey, oldT = st.geomT?.sourceKey;
      if (st.source && oldS !== st.source.key) {
        st.geomS = Viewer.derivedGeometry(st.source.geometry);
        st.geomS.sourceKey = st.source.key;
        viewerS.setSlots([{ geometry: st.geomS }], true);
        fit = true;
      }
      if (st.target && oldT !== st.target.key) {
        st.geomT = Viewer.derivedGeometry(st.target.geometry);
        st.geomT.sourceKey = st.target.key;
        viewerT.setSlots([{ geometry: st.geomT }], true);
        fit = true;
      }
      st.builtFor = key;
      st.occlusion.clear();
    }
    applyColors();
    if (fit && st.linked && st.geomS && st.geomT) viewerT.copyViewFrom(viewerS);
    renderCaptions();
    renderMarkers();
  }

  function applyColors() {
    if (!viewerS || !viewerT) return;
    const r = currentResult();
    const mode = st.display;
    if (st.geomS && st.source) {
      const pos = st.source.geometry.getAttribute('position').array;
      const cs = st.geomS.getAttribute('color').array;
      if (mode === 'plain') cs.set(Viewer.neutralColors(st.source.report.vertices));
      else positionColors(pos, cs);
      Viewer.setCheckerCoords(st.geomS, pos, null);
      st.geomS.getAttribute('color').needsUpdate = true;
      viewerS.setSlotMaterial(0, mode === 'both' ? 'checker' : mode === 'checker' ? 'checker-plain' : 'vertex');
      viewerS.colorsChanged(0);
    }
    if (st.geomT && st.target) {
      const ct = st.geomT.getAttribute('color').array;
      const n = st.target.report.vertices;
      const shown = shownMap(r);
      const T = shown?.targetToSource;
      hook.match.shown = null;
      hook.match.transfer = null;
      if (r && T && T.length === n && mode !== 'plain') {
        // Colour transfer: the target pulls the source's colours through targetToSource, or,
        // with a vertex-to-point map, blends them at each target vertex's point on a source
        // triangle (barycentric coordinates of its corners): smooth where the target is coarser.
        const cs = st.geomS.getAttribute('color').array;
        const I = st.source.geometry.getIndex()?.array;
        const P = shown.points;
        const usePoints = Boolean(P && I && P.faces.length === n && P.barycentric.length === 3 * n);
        if (usePoints) {
          const F = P.faces, W = P.barycentric, nf = I.length / 3;
          for (let j = 0; j < n; j++) {
            const f = F[j];
            if (f < 0 || f >= nf) {  // (not expected) the vertex image instead
              const i = T[j];
              ct[3 * j] = cs[3 * i]; ct[3 * j + 1] = cs[3 * i + 1]; ct[3 * j + 2] = cs[3 * i + 2];
              continue;
            }
            const a = 3 * I[3 * f], b = 3 * I[3 * f + 1], c = 3 * I[3 * f + 2];
            const wa = W[3 * j], wb = W[3 * j + 1], wc = W[3 * j + 2];
            for (let k = 0; k < 3; k++) ct[3 * j + k] = wa * cs[a + k] + wb * cs[b + k] + wc * cs[c + k];
          }
        } else {
          for (let j = 0; j < n; j++) {
            const i = T[j];
            ct[3 * j] = cs[3 * i]; ct[3 * j + 1] = cs[3 * i + 1]; ct[3 * j + 2] = cs[3 * i + 2];
          }
        }
        Viewer.setCheckerCoords(st.geomT, st.source.geometry.getAttribute('position').array, T,
          usePoints ? { faces: P.faces, barycentric: P.barycentric, indices: I } : null);
        viewerT.setSlotMaterial(0, mode === 'both' ? 'checker' : mode === 'checker' ? 'checker-plain' : 'vertex');
        hook.match.shown = shown.refined ? 'refined' : 'unrefined';
        hook.match.transfer = usePoints ? 'points' : 'vertices';
      } else {
        ct.set(Viewer.neutralColors(n));
        viewerT.setSlotMaterial(0, 'vertex');
      }
      st.geomT.getAttribute('color').needsUpdate = true;
      viewerT.colorsChanged(0);
    }
  }

  // ---------------------------------------------------------------- the map before refinement (the toggle)
  // The engine keeps no unrefined maps, so "off" runs the match once more with refine: false (and
  // the same solution and edits, by rematch, where the result shown came from one), keeps its
  // maps here and frees it in the worker. Lazy (only when the toggle is off), cached per result,
  // cancelled by any new match / rematch; until it is there the refined map stays on view.
  /** The map the target is coloured through: { targetToSource, points, refined }, or null. */
  function shownMap(r) {
    if (!r) return null;
    const u = st.unrefined;
    if (!st.refined && u && u.serial === st.resultSerial && u.state === 'done')
      return { targetToSource: u.targetToSource, points: null, refined: false };  // (its points are its vertex images)
    // (a result of a match with refine off is its own "before")
    return { targetToSource: r.targetToSource, points: r.targetToSourcePoints ?? null, refined: r.refinement?.method !== 'none' };
  }

  function stopUnrefined() {
    const u = st.unrefined;
    if (u?.state === 'running') {
      // Without SharedArrayBuffer an abort recreates the worker, which loses the result shown
      // (rematch would fail): let it finish there and drop its answer instead.
      if (engine()?.sharedCancel !== false) u.abort.abort();
      u.state = 'dropped';
    }
    st.unrefined = null;
    renderRefinedNote();
  }

  async function ensureUnrefined() {
    const r = currentResult();
    const eng = engine();
    if (!r || !eng || st.refined || busy() || r.refinement?.method === 'none') { renderRefinedNote(); return; }
    const have = st.unrefined;
    if (have && have.serial === st.resultSerial && (have.state === 'running' || have.state === 'done')) return;
    const serial = st.resultSerial, key = pairKey();
    const job = { serial, state: 'running', abort: new AbortController(), progress: null };
    st.unrefined = job;
    const mine = () => st.unrefined === job;
    const onProgress = (p) => { if (mine()) { job.progress = p; renderRefinedNote(); } };
    renderRefinedNote();
    const t0 = performance.now();
    let u = null;
    try {
      u = await eng.match(st.source.id, st.target.id, { refine: false, onProgress, signal: job.abort.signal });
      if (!mine()) return;
      // The same hypothesis and edits as the result shown (the refine stage never changes the
      // choice, so a plain match normally picks the same one; a rematch's result needs rematch).
      if (st.resultKind === 'rematch' || u.chosen !== r.chosen) {
        const e = st.resultEdits ?? { added: new Int32Array(0), removed: new Int32Array(0) };
        u = await eng.rematch(u.id, { solution: r.chosen, added: e.added, removed: e.removed, onProgress, signal: job.abort.signal });
        if (!mine()) return;
      }
      Object.assign(job, {
        state: 'done', targetToSource: u.targetToSource, targetToSourcePoints: u.targetToSourcePoints,
        sourceToTarget: u.sourceToTarget, chosen: u.chosen, seconds: (performance.now() - t0) / 1000,
      });
      if (key === pairKey() && serial === st.resultSerial) applyColors();
    } catch (e) {
      if (!mine()) return;
      job.state = e?.kind === 'cancelled' ? 'cancelled' : 'error';
      if (job.state === 'error') ctx.showError(e, 'the map before refinement (match with refine off)');
    } finally {
      if (u) eng.freeMatch?.(u.id).catch(() => {});
      if (mine()) { renderRefinedNote(); updateUi(); }
    }
  }

  function renderRefinedNote() {
    const r = currentResult();
    const u = st.unrefined;
    let text = '';
    if (r && r.refinement?.method === 'none') text = 'refine stage off: vertex-to-vertex map';
    else if (r && !st.refined) {
      if (u?.state === 'running') {
        const p = u.progress;
        text = `before refinement: matching again… ${p ? `${p.stage} ${Math.round(p.fraction * 100)} %` : ''}`;
      } else if (u?.state === 'done') text = 'before refinement: vertex map';
      else if (u?.state === 'error') text = 'before refinement: failed (see the error box)';
      else if (u?.state === 'cancelled') text = 'before refinement: cancelled';
    }
    ui.refinedNote.textContent = text;
    ui.refinedNote.title = u?.state === 'done' && !st.refined
      ? `the align stage's vertex-to-vertex map, from a second match with refine off (${u.seconds.toFixed(1)} s in the engine worker)` : text;
    hook.match.refined = st.refined;
    hook.match.unrefined = { state: u ? u.state : 'idle', seconds: u?.seconds ?? null };
  }

  function renderCaptions() {
    const cap = (el, e, side) => {
      el.replaceChildren();
      if (!e) { el.textContent = `${side}: drop a mesh or point cloud here`; return; }
      const strong = document.createElement('strong');
      strong.textContent = e.name;
      const small = document.createElement('small');
      small.textContent = e.report.point_cloud
        ? `  ${side} · point cloud of ${fmt(e.report.vertices)} points, meshed over them${e.report.point_cloud_normals ? ' with their normals' : ''}`
        : `  ${side} · ${fmt(e.report.vertices)} vertices`;
      el.append(strong, small);
    };
    cap(ui.captionS, st.source, 'source');
    cap(ui.captionT, st.target, 'target');
  }

  // ---------------------------------------------------------------- correspondences
  /** The sparse correspondences shown: the chosen solution's pairs, minus removed, plus added. */
  function correspondences() {
    const r = currentResult();
    const out = [];
    let nFeatures = 0;
    if (r && r.solutions.length) {
      const perm = r.solutions[r.chosen]?.permutation ?? r.solutions[0].permutation;
      nFeatures = perm.length;
      for (let i = 0; i < perm.length; i++) {
        if (perm[i] < 0) continue;  // the partial QAM leaves some source features unmatched
        const s = r.sourceFeatures[i], t = r.targetFeatures[perm[i]];
        if (st.removed.has(s) || st.added.has(s)) continue;
        out.push({ number: i + 1, source: s, target: t, origin: 'qap', feature: i });
      }
    }
    let k = nFeatures;
    for (const [s, t] of st.added) out.push({ number: ++k, source: s, target: t, origin: 'user', feature: null });
    return out;
  }

  const editsSig = () => JSON.stringify([[...st.added].sort((a, b) => a[0] - b[0]), [...st.removed].sort((a, b) => a - b)]);
  const editArgs = () => ({
    added: Int32Array.from([...st.added].flat()),
    removed: Int32Array.from(st.removed),
  });

  function renderCorrespondences() {
    const list = correspondences();
    hook.match.correspondences = list.map((c) => ({ ...c }));
    hook.match.pending = st.pending;
    hook.match.selectedCorr = st.selectedCorr;
    hook.match.hoverCorr = st.hoverCorr;
    hook.match.dirty = Boolean(currentResult()) && editsSig() !== st.appliedSig;
    hook.match.edits = { added: [...st.added].map(([s, t]) => [s, t]), removed: [...st.removed] };
    ui.corrCount.textContent = list.length ? `${list.length}` : '';
    ui.corrList.replaceChildren(...list.map((c) => {
      const li = document.createElement('li');
      li.dataset.number = String(c.number);
      li.dataset.testid = `corr-${c.number}`;
      li.className = `${c.origin}${c.number === st.selectedCorr ? ' selected' : ''}${c.number === st.hoverCorr ? ' hover' : ''}`;
      const sw = document.createElement('span');
      sw.className = 'badge';
      sw.style.background = hex(COLORS[(c.number - 1) % COLORS.length]);
      sw.textContent = String(c.number);
      const txt = document.createElement('span');
      txt.className = 'pair';
      txt.textContent = `v${c.source} ↔ v${c.target}`;
      const origin = document.createElement('span');
      origin.className = 'origin';
      origin.textContent = c.origin === 'qap' ? 'QAP' : 'added';
      const rm = document.createElement('button');
      rm.type = 'button';
      rm.className = 'remove';
      rm.dataset.testid = `corr-remove-${c.number}`;
      rm.title = 'Remove this correspondence';
      rm.setAttribute('aria-label', `remove correspondence ${c.number}`);
      rm.textContent = '×';
      rm.disabled = busy();
      rm.addEventListener('click', (ev) => { ev.stopPropagation(); removeCorr(c.number); });
      li.addEventListener('click', () => selectCorr(c.number === st.selectedCorr ? null : c.number));
      li.addEventListener('mouseenter', () => setHover(c.number));
      li.addEventListener('mouseleave', () => setHover(null));
      li.append(sw, txt, origin, rm);
      return li;
    }));
    if (st.pending != null) {
      ui.corrPending.textContent = `source v${st.pending}: now click its partner on the target (Esc cancels)`;
    } else if (hook.match.dirty) {
      ui.corrPending.textContent = 'edited: Re-run to update the map';
    } else {
      ui.corrPending.textContent = '';
    }
    ui.rerun.classList.toggle('attention', hook.match.dirty);
    return list;
  }

  function renderMarkers() {
    const list = renderCorrespondences();
    if (!viewerS || !viewerT) return;
    const colors = list.map((c) => COLORS[(c.number - 1) % COLORS.length]);
    if (st.source && st.geomS) {
      const g = st.source.geometry;
      viewerS.setMarkers(0, 'corr', list.map((c) => vertexPosition(g, c.source)), colors, 0.017);
      viewerS.setMarkers(0, 'pending', st.pending != null ? [vertexPosition(g, st.pending)] : null, 0xffffff, 0.026);
    }
    if (st.target && st.geomT) {
      const g = st.target.geometry;
      viewerT.setMarkers(0, 'corr', list.map((c) => vertexPosition(g, c.target)), colors, 0.017);
    }
    const q = qapPoints();
    if (st.source && st.geomS) viewerS.setMarkers(0, 'qap', q ? q.map(([s]) => vertexPosition(st.source.geometry, s)) : null, 0xffffff, 0.012);
    if (st.target && st.geomT) viewerT.setMarkers(0, 'qap', q ? q.map(([, t]) => vertexPosition(st.target.geometry, t)) : null, 0xffffff, 0.012);
    scheduleOcclusion();
    scheduleOverlay();
  }

  function selectCorr(number) {
    st.selectedCorr = number;
    renderCorrespondences();
    scheduleOverlay();
  }
  function setHover(number) {
    if (st.hoverCorr === number) return;
    st.hoverCorr = number;
    for (const li of ui.corrList.children) li.classList.toggle('hover', Number(li.dataset.number) === number);
    hook.match.hoverCorr = number;
    scheduleOverlay();
  }

  function removeCorr(number) {
    if (busy()) return;
    const c = correspondences().find((x) => x.number === number);
    if (!c) return;
    if (c.origin === 'user') st.added.delete(c.source);
    else st.removed.add(c.source);
    if (st.selectedCorr === number) st.selectedCorr = null;
    if (st.hoverCorr === number) st.hoverCorr = null;
    renderMarkers();
    updateUi();
  }

  function onPick(side, hit) {
    select(side);
    if (!hit || busy() || !st.source || !st.target) return;
    if (side === 'source') {
      st.pending = hit.vertex;
    } else if (st.pending != null) {
      st.added.set(st.pending, hit.vertex);
      st.pending = null;
    } else {
      ui.corrPending.textContent = 'click the source point first, then its partner here';
      return;
    }
    st.selectedCorr = null;
    renderMarkers();
    updateUi();
  }

  // ---------------------------------------------------------------- overlay: numbered markers and lines
  function scheduleOverlay() {
    if (st.overlayPending) return;
    st.overlayPending = true;
    requestAnimationFrame(() => { st.overlayPending = false; drawOverlay(); });
  }
  // Occlusion tests raycast the meshes: done once the camera rests, not every frame.
  function scheduleOcclusion() {
    clearTimeout(st.occlusionTimer);
    st.occlusionTimer = setTimeout(() => { computeOcclusion(); drawOverlay(); }, 140);
  }
  function computeOcclusion() {
    st.occlusion.clear();
    if (!viewerS || !viewerT || !isActive()) return;
    const pts = [];
    for (const c of correspondences()) pts.push(['source', c.source], ['target', c.target]);
    for (const [s, t] of qapPoints() ?? []) pts.push(['source', s], ['target', t]);
    if (st.pending != null) pts.push(['source', st.pending]);
    for (const [side, v] of pts) {
      const k = `${side}:${v}`;
      if (st.occlusion.has(k)) continue;
      const entry = side === 'source' ? st.source : st.target;
      if (!entry) continue;
      st.occlusion.set(k, viewerOf(side).occluded(0, vertexPosition(entry.geometry, v)));
    }
  }
  const isActive = () => ctx.isActive();

  function drawOverlay() {
    const svg = ui.overlay;
    svg.replaceChildren();
    hook.match.overlay = { lines: 0, markers: 0 };
    if (!viewerS || !viewerT || !st.source || !st.target || !isActive()) return;
    const box = svg.getBoundingClientRect();
    if (box.width < 2 || box.height < 2) return;
    svg.setAttribute('viewBox', `0 0 ${box.width} ${box.height}`);
    const rectS = ui.paneS.getBoundingClientRect(), rectT = ui.paneT.getBoundingClientRect();
    const local = (side, v) => {
      const entry = side === 'source' ? st.source : st.target;
      const p = viewerOf(side).project(0, vertexPosition(entry.geometry, v));
      if (!p || !p.inFront) return null;
      const r = side === 'source' ? rectS : rectT;
      const inside = p.x >= r.left && p.x <= r.right && p.y >= r.top && p.y <= r.bottom;
      return { x: p.x - box.left, y: p.y - box.top, inside, hidden: st.occlusion.get(`${side}:${v}`) === true };
    };
    const el = (name, attrs) => {
      const e = document.createElementNS(NS, name);
      for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
      return e;
    };
    const gLines = el('g', { class: 'lines' });
    const gMarks = el('g', { class: 'marks' });
    svg.append(gLines, gMarks);
    const badge = (p, number, color, side, cls, label) => {
      const g = el('g', { class: `mark ${cls}${p.hidden ? ' occluded' : ''}`, transform: `translate(${p.x.toFixed(1)},${p.y.toFixed(1)})` });
      g.dataset.testid = `marker-${side}-${label}`;
      g.dataset.number = String(number);
      g.append(el('circle', { r: 8.5, fill: color }));
      const t = el('text', { 'text-anchor': 'middle', dy: '0.35em' });
      t.textContent = label;
      g.append(t);
      gMarks.append(g);
      hook.match.overlay.markers++;
      return g;
    };
    const list = correspondences();
    for (const c of list) {
      const color = hex(COLORS[(c.number - 1) % COLORS.length]);
      const ps = local('source', c.source), pt = local('target', c.target);
      const hi = c.number === st.hoverCorr || c.number === st.selectedCorr;
      const cls = `${c.origin}${hi ? ' hi' : ''}${c.number === st.selectedCorr ? ' sel' : ''}`;
      if (st.lines && ps && pt && ps.inside && pt.inside) {
        gLines.append(el('line', { x1: ps.x, y1: ps.y, x2: pt.x, y2: pt.y, stroke: color,
          class: `${cls}${ps.hidden || pt.hidden ? ' occluded' : ''}` }));
        hook.match.overlay.lines++;
      }
      for (const [p, side] of [[ps, 'source'], [pt, 'target']]) {
        if (!p || !p.inside) continue;
        const g = badge(p, c.number, color, side, cls, String(c.number));
        g.addEventListener('mouseenter', () => setHover(c.number));
        g.addEventListener('mouseleave', () => setHover(null));
        g.addEventListener('pointerdown', (ev) => ev.stopPropagation());
        g.addEventListener('click', (ev) => { ev.stopPropagation(); selectCorr(c.number === st.selectedCorr ? null : c.number); });
      }
    }
    // shape-QAP points (QAP panel): diamonds Q1, Q2, … with the partner's number
    const q = qapPoints();
    if (q) {
      q.forEach(([s, t], i) => {
        const color = hex(COLORS[i % COLORS.length]);
        for (const [p, side] of [[local('source', s), 'source'], [local('target', t), 'target']]) {
          if (!p || !p.inside) continue;
          const g = el('g', { class: `mark qapmark${p.hidden ? ' occluded' : ''}`, transform: `translate(${p.x.toFixed(1)},${p.y.toFixed(1)})` });
          g.dataset.testid = `qap-marker-${side}-${i + 1}`;
          g.append(el('rect', { x: -7, y: -7, width: 14, height: 14, fill: color, transform: 'rotate(45)' }));
          const tx = el('text', { 'text-anchor': 'middle', dy: '0.35em' });
          tx.textContent = `${i + 1}`;
          g.append(tx);
          gMarks.append(g);
          hook.match.overlay.markers++;
        }
      });
    }
    if (st.pending != null) {
      const p = local('source', st.pending);
      if (p && p.inside) gMarks.append(el('circle', { cx: p.x, cy: p.y, r: 11, class: 'pending-ring' }));
    }
  }

  // ---------------------------------------------------------------- running the matcher
  function cancelRun() {
    if (st.abort) st.abort.abort();
    st.abort = null;
  }

  async function startMatch() {
    const eng = engine();
    if (!eng || !st.source || !st.target) return;
    if (typeof eng.match !== 'function') {
      ctx.showError({ kind: 'unsupported', message: 'this engine build has no matcher (rebuild dist/meshmatch with scripts/build_wasm.sh)' }, 'match');
      return;
    }
    cancelRun();
    const src = st.source, tgt = st.target;
    const old = st.result;
    const { token, abort } = beginRun('match', 'matching…');
    const t0 = performance.now();
    try {
      const r = await eng.match(src.id, tgt.id, { onProgress: (p) => { if (token === st.token) onStageProgress(p); }, signal: abort.signal });
      if (token !== st.token) { eng.freeMatch?.(r.id).catch(() => {}); return; }
      if (old && old.id !== r.id) eng.freeMatch?.(old.id).catch(() => {});
      st.result = r;
      st.resultSerial++;
      st.resultKind = 'match';
      st.resultEdits = null;
      st.resultFor = `${src.key}>${tgt.key}`;
      st.firstSeconds = { ...r.seconds };
      st.wall = (performance.now() - t0) / 1000;
      st.added.clear();
      st.removed.clear();
      st.appliedSig = editsSig();
      st.pending = null;
      st.selectedCorr = null;
      endRunDone(r, 'match', `done in ${st.wall.toFixed(1)} s`);
    } catch (e) {
      if (token !== st.token) return;
      if (endRunFailed(e, 'cancelled')) ctx.showError(e, `match ${src.name} → ${tgt.name}`);
    } finally {
      if (token === st.token) { st.running = null; st.abort = null; }
      updateUi();
    }
  }

  /** Common start of a match / rematch: a new token and AbortController, state and stage bars reset. */
  function beginRun(kind, status) {
    const token = ++st.token;
    const abort = new AbortController();
    stopUnrefined();  // a second match for the toggle would only delay this one
    st.abort = abort;
    st.running = kind;
    hook.match.state = 'running';
    hook.match.run = kind;
    hook.match.progress = [];
    resetStages(kind);
    ui.status.textContent = status;
    ctx.clearError();
    updateUi();
    return { token, abort };
  }

  /** Common end of a successful match / rematch. */
  function endRunDone(r, kind, status) {
    finishStages(r, kind);
    hook.match.state = 'done';
    hook.match.runs++;
    ui.status.textContent = status;
    renderResult();
    applyColors();
    // the toggle shows the map before refinement: compute it for this result (after the run's finally)
    setTimeout(() => { if (!st.refined) ensureUnrefined(); }, 0);
  }

  /** Common end of a failed match / rematch; returns true for an error (false: cancelled). */
  function endRunFailed(e, cancelledStatus) {
    failStages();
    // the result shown stays; the toggle may want its map before refinement again
    setTimeout(() => { if (!st.refined) ensureUnrefined(); }, 0);
    const cancelled = e?.kind === 'cancelled';
    hook.match.state = cancelled ? 'cancelled' : 'error';
    ui.status.textContent = cancelled ? cancelledStatus : 'failed';
    return !cancelled;
  }

  async function rematch(solution) {
    const eng = engine();
    const r0 = currentResult();
    if (!eng || !r0 || busy()) return;
    const { token, abort } = beginRun('rematch', solution !== r0.chosen ? `solution #${solution + 1}…` : 're-running…');
    renderCorrespondences();
    const sig = editsSig();
    const t0 = performance.now();
    const key = st.resultFor;
    const edits = editArgs();
    try {
      const r = await eng.rematch(r0.id, { solution, ...edits,
        onProgress: (p) => { if (token === st.token) onStageProgress(p); }, signal: abort.signal });
      if (token !== st.token || key !== pairKey()) return;
      if (r.id !== r0.id) eng.freeMatch?.(r0.id).catch(() => {});
      st.result = r;
      st.resultSerial++;
      st.resultKind = 'rematch';
      st.resultEdits = edits;
      st.wall = (performance.now() - t0) / 1000;
      st.appliedSig = sig;
      st.selectedCorr = null;
      endRunDone(r, 'rematch', `re-run in ${st.wall.toFixed(1)} s`);
    } catch (e) {
      if (token !== st.token) return;
      if (!endRunFailed(e, 'cancelled (the previous map is kept)')) finishStages(st.result, 'rematch', true);
      // (a match is lost when the engine worker was restarted, e.g. by a cancel without SharedArrayBuffer)
      else ctx.showError(e, e?.kind === 'usage' ? 're-run (press Match again)' : 're-run');
    } finally {
      if (token === st.token) { st.running = null; st.abort = null; }
      updateUi();
      renderMarkers();
    }
  }

  function finishStages(r, kind, keepOnly = false) {
    for (const s of STAGES) {
      const info = hook.match.stages[s];
      if (keepOnly) { if (info.status !== 'failed') continue; }
      const ranNow = kind === 'match' || RERUN_STAGES.has(s);
      info.status = ranNow && !keepOnly ? 'done' : 'kept';
      info.fraction = 1;
      info.seconds = ranNow && !keepOnly ? r?.seconds?.[s] ?? null : st.firstSeconds?.[s] ?? null;
      info.off = s === 'refine' && r?.refinement?.method === 'none';
    }
    renderStages();
  }
  function failStages() {
    for (const s of STAGES) {
      const info = hook.match.stages[s];
      if (info.status === 'running') info.status = 'failed';
    }
    renderStages();
  }

  // ---------------------------------------------------------------- the result: summary, strip, plot, exports
  // A hypothesis's verification score, or null (not verified: its QAP cost is too far above the cheapest).
  const score = (a, i) => (a && Number.isFinite(a[i]) ? a[i] : null);

  function solutionInfo(r) {
    const best = r.solutions[0]?.permutation;
    return r.solutions.map((s, i) => {
      let differs = 0;
      for (let j = 0; j < s.permutation.length; j++) if (s.permutation[j] !== best[j]) differs++;
      return {
        index: i, cost: s.cost, differs, flip: i > 0 && isPairSwap(s.permutation, best), permutation: Array.from(s.permutation),
        flippedFrom: s.flippedFrom ?? -1, orientation: score(r.orientation, i), distortion: score(r.distortion, i), curvature: score(r.curvature, i),
        finalDistortion: score(r.finalDistortion, i), finalCurvature: score(r.finalCurvature, i), finalCurvatureBack: score(r.finalCurvatureBack, i),
        finalCycle: score(r.finalCycle, i), finalOrientation: score(r.finalOrientation, i),
        earlyCycle: score(r.earlyCycle, i), earlyOrientation: score(r.earlyOrientation, i),
      };
    });
  }

  function renderResult() {
    const r = currentResult();
    renderSolutions(r);
    renderExports(r);
    renderPlot(r);
    renderRefinedNote();
    ui.summary.replaceChildren();
    if (!r) {
      hook.match.result = null;
      renderMarkers();
      return;
    }
    const sols = solutionInfo(r);
    hook.match.result = {
      id: r.id, chosen: r.chosen, solutions: sols,
      sparse: pairsOf(r.sparse), dense: r.dense.length / 2,
      sourceFeatures: Array.from(r.sourceFeatures), targetFeatures: Array.from(r.targetFeatures),
      seconds: { ...r.seconds }, wallSeconds: st.wall,
      qap: { lowerBound: r.qap.lowerBound, upperBound: r.qap.upperBound, gap: r.qap.gap, certified: r.qap.certified,
        nodes: r.qap.nodes, searchSeconds: r.qap.searchSeconds, historyLength: r.qap.history?.lower?.length ?? 0 },
      vertices: { source: r.sourceToTarget.length, target: r.targetToSource.length },
      trilateration: r.trilateration ? { ...r.trilateration } : null,
      components: r.components ? { source: { ...r.components.source }, target: { ...r.components.target } } : null,
      refinement: r.refinement ? { ...r.refinement } : null,
      points: { source: r.sourceToTargetPoints?.faces.length ?? 0, target: r.targetToSourcePoints?.faces.length ?? 0 },
    };
    const line = (...parts) => {
      const d = document.createElement('div');
      for (const [t, strong] of parts) {
        const s = document.createElement(strong ? 'strong' : 'span');
        s.textContent = t;
        d.append(s);
      }
      ui.summary.append(d);
      return d;
    };
    const n = r.sourceFeatures.length;
    line(['solution ', false], [`#${r.chosen + 1}`, true], [` of ${r.solutions.length} · ${n} feature points`, false]);
    line(['QAP lower ', false], [fmt(r.qap.lowerBound), true], [' · upper ', false], [fmt(r.qap.upperBound), true],
      [' · gap ', false], [pct(r.qap.gap), true], [r.qap.certified ? ' · certified optimal' : ' · not certified', !r.qap.certified],
      [` · ${fmt(r.qap.nodes)} search nodes in ${r.qap.searchSeconds.toFixed(2)} s`, false]);
    if (r.featureSets?.length === 2) {
      const [f0, f1] = r.featureSets;
      line(['feature points spaced at ', false], [`${f0.neighbourhood} and ${f1.neighbourhood}`, false], [' of the diameter: kept ', false],
        [r.featureSet === 1 ? 'the denser set' : 'the first set', true],
        [` (curvature agreement ${fmt(f0.curvature)} / ${fmt(f1.curvature)}, distortion ${fmt(f0.distortion)} / ${fmt(f1.distortion)}; the denser set is kept only if better in both and keeps the orientation)`, false]);
    }
    // The PMF (match option pmf, off by default) grows the sparse matches before the alignment.
    const grown = r.dense.length > r.sparse.length ? ` → ${r.dense.length / 2} PMF matches` : ' matches';
    line([`${r.sparse.length / 2} sparse${grown} → dense map (${fmt(r.sourceToTarget.length)} + ${fmt(r.targetToSource.length)} vertices)`, false]);
    for (const [side, c, total] of [['source', r.components?.source, r.sourceToTarget.length], ['target', r.components?.target, r.targetToSource.length]]) {
      const piece = c?.simplifiedFrom > 0 ? c.simplifiedFrom : c?.verticesMatched;
      if (c && (c.count > 1 || piece + (c.verticesWelded ?? 0) < total))
        line([`${side}: `, false], [c.count > 1 ? `${c.count} components` : 'vertices in no face', true],
          [` · matched the largest (${pct(c.areaMatched)} of the area, ${fmt(piece)} of ${fmt(total)} vertices); the rest follow their nearest points`, false]);
      if (c?.simplifiedFrom > 0)
        line([`${side}: `, false], [`simplified from ${fmt(c.simplifiedFrom)} to ${fmt(c.verticesMatched)} vertices`, true],
          [c.upsampled > 0 ? ` for matching; the map is interpolated over it on ${fmt(c.upsampled)} of the others` : ' for matching; the others follow their nearest kept vertex', false]);
      if (c?.verticesWelded > 0)
        line([`${side}: `, false], [`${fmt(c.verticesWelded)} coincident vertices`, true], [' welded, joining pieces that only touched there', false]);
      if (c?.facesReoriented > 0)
        line([`${side}: `, false], [`${fmt(c.facesReoriented)} faces`, true], [' were wound against their neighbours and turned before matching', false]);
    }
    if (r.trilateration?.anchors > 0)
      line(['trilaterated from ', false], [`${r.trilateration.anchors} landmarks`, true], [` · ${pct(r.trilateration.moved)} of the points moved`, false]);
    const rf = r.refinement;
    if (rf?.method === 'spectral-upsampling') {
      // The error proxy: the two-way bijectivity error (mean distance of a point to its image's
      // image, √area units; lower is better), before and after the stage.
      line(['refined both ways by ', false], ['spectral upsampling', true],
        [` (${rf.iterations} levels up to ${rf.k} eigenfunctions) in ${rf.seconds.toFixed(2)} s · bijectivity error `, false],
        [`${fmt(rf.errorProxyBefore, 2)} → ${fmt(rf.errorProxyAfter, 2)}`, true],
        [` · ${pct(rf.moved)} of the vertex images moved · every vertex maps to a point on a triangle`, false]).dataset.testid = 'match-refinement';
    } else if (rf) {
      line(['not refined', true], [' (refine off): vertex-to-vertex maps', false]).dataset.testid = 'match-refinement';
    }
    line(['engine ', false], [`${r.seconds.total.toFixed(2)} s`, true], [` · wall ${st.wall.toFixed(2)} s`, false]);
    renderMarkers();
  }

  function pairsOf(flat) {
    const out = [];
    for (let i = 0; i + 1 < flat.length; i += 2) out.push([flat[i], flat[i + 1]]);
    return out;
  }

  function renderSolutions(r) {
    ui.solutions.replaceChildren();
    if (!r) {
      const d = document.createElement('div');
      d.className = 'solutions-empty';
      d.textContent = st.running ? 'matching… the k best QAP solutions appear here' : 'the k best QAP solutions appear here after a match';
      ui.solutions.append(d);
      return;
    }
    const head = document.createElement('div');
    head.className = 'solutions-head';
    const flips = r.solutions.filter((s) => (s.flippedFrom ?? -1) >= 0).length;
    head.textContent = `${r.solutions.length - flips} best QAP solutions${flips ? ` + ${flips} symmetric flip${flips === 1 ? '' : 's'}` : ''}`;
    ui.solutions.append(head);
    const best = r.solutions[0]?.cost ?? 0;
    for (const s of solutionInfo(r)) {
      const b = document.createElement('button');
      b.type = 'button';
      b.className = 'solution';
      b.dataset.testid = `solution-${s.index}`;
      b.setAttribute('aria-pressed', String(s.index === r.chosen));
      b.disabled = busy();
      const scores = [s.distortion !== null ? `distortion ${fmt(s.distortion)}` : '', s.curvature !== null ? `curvature agreement ${fmt(s.curvature)}` : '',
        s.orientation !== null ? `orientation ${fmt(s.orientation)}` : '',
        s.finalCycle !== null ? `finalist: final map cycle error ${fmt(s.finalCycle)}, orientation ${fmt(s.finalOrientation)}, distortion ${fmt(s.finalDistortion)}, curvature agreement ${fmt(s.finalCurvature)} / ${fmt(s.finalCurvatureBack)} (both ways)`
          : s.earlyCycle !== null ? `finalist stopped after its alignment (could not win): cycle error ${fmt(s.earlyCycle)}, orientation ${fmt(s.earlyOrientation)}` : ''].filter(Boolean).join(', ') ||
        (r.distortion?.length ? 'not verified: QAP cost more than twice the cheapest' : '');
      b.title = (s.index === r.chosen ? 'the map shown uses this solution' : 'use this solution (re-runs PMF and the alignment)') + (scores ? ` — ${scores}` : '');
      const top = document.createElement('div');
      top.className = 'sol-top';
      const rank = document.createElement('span');
      rank.className = 'rank';
      rank.textContent = `#${s.index + 1}`;
      const cost = document.createElement('span');
      cost.className = 'cost';
      cost.textContent = `cost ${fmt(s.cost)}`;
      top.append(rank, cost);
      if (s.index === 0 && r.qap.certified) {
        const badge = document.createElement('span');
        badge.className = 'certified';
        badge.dataset.testid = 'certified-badge';
        badge.textContent = '✓ certified';
        badge.title = `lower bound ${fmt(r.qap.lowerBound)} = cost: proven optimal`;
        top.append(badge);
      }
      const bottom = document.createElement('div');
      bottom.className = 'sol-bottom';
      const mirror = s.orientation !== null && s.orientation <= -0.5 ? ' · mirror image?' : '';
      bottom.textContent = s.flippedFrom >= 0 ? `#${s.flippedFrom + 1} flipped by the source's symmetry${mirror}`
        : s.index === 0 ? `best${mirror}`
          : `+${pct(best ? (s.cost - best) / Math.abs(best) : 0)} · ${s.differs} feature${s.differs === 1 ? '' : 's'} differ${s.differs === 1 ? 's' : ''}${s.flip ? ' · symmetric flip?' : ''}${mirror}`;
      b.append(top, bottom);
      b.addEventListener('click', () => { if (s.index !== r.chosen || hook.match.dirty) rematch(s.index); });
      ui.solutions.append(b);
    }
  }

  function renderPlot(r) {
    const h = r?.qap?.history;
    if (h && h.lower?.length) {
      drawBoundsPlot(ui.plot, h, { caption: `${r.sourceFeatures.length} points` });
    } else if (r) {
      // no iteration history reported: the final bounds only
      drawBoundsPlot(ui.plot, { lower: [r.qap.lowerBound], upper: [r.qap.upperBound] }, { caption: 'final bounds' });
    } else {
      drawBoundsPlot(ui.plot, null);
    }
  }

  function report(r) {
    const src = st.source, tgt = st.target;
    return {
      format: 'meshmatch match report',
      source: { name: src.name, vertices: src.report.vertices, faces: src.report.faces },
      target: { name: tgt.name, vertices: tgt.report.vertices, faces: tgt.report.faces },
      engine: { threaded: Boolean(engine()?.threaded) },
      stages: { ...r.seconds },
      firstRunStages: st.firstSeconds ? { ...st.firstSeconds } : null,
      wallSeconds: st.wall,
      qap: {
        featurePoints: r.sourceFeatures.length,
        lowerBound: r.qap.lowerBound, upperBound: r.qap.upperBound, gap: r.qap.gap, certified: r.qap.certified,
        nodes: r.qap.nodes, searchSeconds: r.qap.searchSeconds,
        solutions: r.solutions.map((s, i) => ({
          cost: s.cost, permutation: Array.from(s.permutation), flippedFrom: s.flippedFrom ?? -1,
          distortion: score(r.distortion, i), orientation: score(r.orientation, i), curvature: score(r.curvature, i),
          finalDistortion: score(r.finalDistortion, i), finalCurvature: score(r.finalCurvature, i), finalCurvatureBack: score(r.finalCurvatureBack, i),
          finalCycle: score(r.finalCycle, i), finalOrientation: score(r.finalOrientation, i),
          earlyCycle: score(r.earlyCycle, i), earlyOrientation: score(r.earlyOrientation, i),
        })),
        history: r.qap.history ? { iteration: Array.from(r.qap.history.iteration ?? []), lower: Array.from(r.qap.history.lower ?? []),
          upper: Array.from(r.qap.history.upper ?? []) } : null,
      },
      chosenSolution: r.chosen,
      featureSets: (r.featureSets ?? []).map((f) => ({ ...f })),
      featureSet: r.featureSet ?? 0,
      features: { source: Array.from(r.sourceFeatures), target: Array.from(r.targetFeatures) },
      edits: { added: [...st.added].map(([s, t]) => [s, t]), removed: [...st.removed] },
      sparseMatches: r.sparse.length / 2,
      denseMatches: r.dense.length / 2,
      trilateration: r.trilateration ? { ...r.trilateration } : null,
      components: r.components ? { source: { ...r.components.source }, target: { ...r.components.target } } : null,
      refinement: r.refinement ? { ...r.refinement } : null,
    };
  }

  function renderExports(r) {
    for (const u of st.exportUrls) URL.revokeObjectURL(u);
    st.exportUrls = [];
    const links = [ui.exportCsv, ui.exportJson, ui.exportReport];
    if (!r || !st.source || !st.target) {
      for (const a of links) { a.removeAttribute('href'); a.classList.add('disabled'); a.setAttribute('aria-disabled', 'true'); }
      hook.match.exports = null;
      return;
    }
    const S = r.sourceToTarget;
    const parts = ['source_vertex,target_vertex\n'];
    const CH = 8192;
    for (let i = 0; i < S.length; i += CH) {
      let s = '';
      const end = Math.min(S.length, i + CH);
      for (let j = i; j < end; j++) s += `${j},${S[j]}\n`;
      parts.push(s);
    }
    const rep = report(r);
    // (+ the vertex-to-point maps: per vertex a face of the other mesh and 3 barycentric weights)
    const points = (p) => (p ? { faces: Array.from(p.faces), barycentric: Array.from(p.barycentric) } : null);
    const json = JSON.stringify({ sourceToTarget: Array.from(S), targetToSource: Array.from(r.targetToSource),
      sourceToTargetPoints: points(r.sourceToTargetPoints), targetToSourcePoints: points(r.targetToSourcePoints),
      sparse: pairsOf(r.sparse), report: rep });
    const name = `${baseName(st.source.name)}_to_${baseName(st.target.name)}`;
    const make = (a, blob, file) => {
      const u = URL.createObjectURL(blob);
      st.exportUrls.push(u);
      a.href = u;
      a.download = file;
      a.classList.remove('disabled');
      a.removeAttribute('aria-disabled');
      return u;
    };
    hook.match.exports = {
      csv: make(ui.exportCsv, new Blob(parts, { type: 'text/csv' }), `${name}.map.csv`),
      json: make(ui.exportJson, new Blob([json], { type: 'application/json' }), `${name}.map.json`),
      report: make(ui.exportReport, new Blob([JSON.stringify(rep, null, 2)], { type: 'application/json' }), `${name}.report.json`),
    };
  }

  // ---------------------------------------------------------------- QAP panel (issue 4 item 7)
  function qapPoints() {
    if (!ui.qapShow.checked || qs.kind !== 'shape' || !qs.result || qs.pointsFor !== pairKey()) return null;
    return hook.qap.points;
  }

  function qapOptions() {
    const int = (el, lo, hi, d) => {
      let v = Number.parseInt(el.value, 10);
      if (!Number.isFinite(v)) v = d;
      v = Math.max(lo, Math.min(hi, v));
      el.value = String(v);
      return v;
    };
    const o = {
      relaxation: ui.qapRelaxation.value,
      kBest: int(ui.qapKBest, 1, 20, 3),
      timeLimit: int(ui.qapTime, 1, 600, 30),
    };
    if (ui.qapExact.value === 'yes') o.exact = true;
    else if (ui.qapExact.value === 'no') o.exact = false;
    return { o, points: int(ui.qapPoints, 3, 20, 10) };
  }

  let qapDrawPending = false;
  function scheduleQapDraw() {
    if (qapDrawPending) return;
    qapDrawPending = true;
    requestAnimationFrame(() => {
      qapDrawPending = false;
      drawBoundsPlot(ui.qapPlot, qs.live.lower.length ? qs.live : null, { caption: 'live' });
    });
  }

  async function runQap(kind) {
    const eng = engine();
    if (!eng || qs.running) return;
    if (typeof eng.qap !== 'function') {
      ctx.showError({ kind: 'unsupported', message: 'this engine build has no QAP solver (rebuild dist/meshmatch)' }, 'QAP');
      return;
    }
    if (kind === 'dat' && qs.datText == null) return;
    if (kind === 'shape' && !(st.source && st.target)) return;
    const { o, points } = qapOptions();
    const token = ++qs.token;
    const abort = new AbortController();
    qs.abort = abort;
    qs.running = true;
    qs.live = { lower: [], upper: [], iteration: [] };
    hook.qap.state = 'running';
    hook.qap.kind = kind;
    hook.qap.progress = [];
    ui.qapLive.textContent = 'starting…';
    ctx.clearError();
    updateUi();
    scheduleQapDraw();
    const onProgress = (p) => {
      if (token !== qs.token) return;
      if (hook.qap.progress.length < 20000) hook.qap.progress.push({ ...p });
      qs.live.lower.push(p.lowerBound);
      qs.live.upper.push(p.upperBound);
      qs.live.iteration.push(p.iteration);
      ui.qapLive.textContent = `${p.phase} · iteration ${p.iteration}${p.nodes ? ` · ${fmt(p.nodes)} nodes` : ''} · lower ${fmt(p.lowerBound, 6)} · upper ${fmt(p.upperBound, 6)} · ${p.seconds.toFixed(1)} s`;
      scheduleQapDraw();
    };
    const key = pairKey();
    try {
      const r = kind === 'dat'
        ? await eng.qap(qs.datText, { ...o, onProgress, signal: abort.signal })
        : await eng.shapeQap(st.source.id, st.target.id, { ...o, points, onProgress, signal: abort.signal });
      if (token !== qs.token) return;
      qs.result = r;
      qs.kind = kind;
      qs.pointsFor = kind === 'shape' ? key : null;
      hook.qap.state = 'done';
      hook.qap.result = {
        n: r.n, lowerBound: r.lowerBound, upperBound: r.upperBound, permutation: Array.from(r.permutation),
        gap: r.gap, certified: r.certified, seconds: r.seconds, iterations: r.iterations, nodes: r.nodes,
        kBest: r.kBest.map((s) => ({ cost: s.cost, permutation: Array.from(s.permutation) })),
        historyLength: r.history?.lower?.length ?? 0,
      };
      hook.qap.points = kind === 'shape' && r.sourcePoints
        ? Array.from(r.sourcePoints, (s, i) => [s, r.targetPoints[r.permutation[i]]]) : null;
      renderQapResult(r, kind);
      const h = r.history && r.history.lower?.length ? r.history : qs.live;
      drawBoundsPlot(ui.qapPlot, h.lower.length ? h : null, { caption: `n = ${r.n}` });
      ui.qapLive.textContent = `done: ${r.iterations} iterations${r.nodes ? `, ${fmt(r.nodes)} nodes` : ''}, ${r.seconds.toFixed(2)} s`;
      if (kind === 'shape') renderMarkers();
    } catch (e) {
      if (token !== qs.token) return;
      if (e?.kind === 'cancelled') {
        hook.qap.state = 'cancelled';
        ui.qapLive.textContent = 'cancelled';
      } else {
        hook.qap.state = 'error';
        ui.qapLive.textContent = 'failed';
        ctx.showError(e, kind === 'dat' ? `QAP ${qs.datName}` : 'shape QAP');
      }
    } finally {
      if (token === qs.token) { qs.running = false; qs.abort = null; }
      updateUi();
    }
  }

  function renderQapResult(r, kind) {
    const el = ui.qapResult;
    el.replaceChildren();
    const line = (...parts) => {
      const d = document.createElement('div');
      for (const [t, strong] of parts) {
        const s = document.createElement(strong ? 'strong' : 'span');
        s.textContent = t;
        d.append(s);
      }
      el.append(d);
    };
    line([kind === 'dat' ? `${qs.datName}: ` : 'shape QAP: ', false], ['n = ', false], [String(r.n), true],
      [r.certified ? ' · certified optimal' : ' · not certified', true]);
    line(['lower ', false], [fmt(r.lowerBound, 8), true], [' · upper ', false], [fmt(r.upperBound, 8), true], [' · gap ', false], [pct(r.gap), true]);
    const perm = Array.from(r.permutation);
    line(['permutation ', false], [`[${perm.slice(0, 40).join(', ')}${perm.length > 40 ? ', …' : ''}]`, true]);
    if (r.kBest.length > 1) line([`k best: ${r.kBest.map((s) => fmt(s.cost, 6)).join(' · ')}`, false]);
    if (kind === 'shape') line([`${r.n} points per mesh, shown as numbered diamonds in the match view`, false]);
  }

  async function openDat(file) {
    try {
      qs.datText = await file.text();
      qs.datName = file.name;
      hook.qap.file = file.name;
      ui.qapFileName.textContent = `${file.name} (${fmt(file.size)} bytes)`;
    } catch (e) {
      ctx.showError({ kind: 'io', message: `cannot read ${file.name}: ${e?.message ?? e}` }, 'QAP');
    }
    updateUi();
  }

  // ---------------------------------------------------------------- UI state
  function updateUi() {
    const eng = engine();
    const have = Boolean(eng && st.source && st.target);
    const r = currentResult();
    ui.run.disabled = !have || busy();
    ui.run.textContent = r ? 'Match again' : 'Match';
    ui.cancel.disabled = !busy();
    ui.selS.disabled = ui.selT.disabled = !eng || ctx.entries().length === 0;
    // the sidebar cuts long names short: the full label on hover
    for (const sel of [ui.selS, ui.selT]) sel.title = sel.selectedOptions[0]?.textContent ?? '';
    ui.rerun.disabled = !r || busy();
    ui.resetEdits.disabled = busy() || (st.added.size === 0 && st.removed.size === 0 && st.pending == null);
    ui.busy.hidden = !busy();
    if (!busy()) ui.busyLabel.textContent = 'matching…';
    for (const b of ui.solutions.querySelectorAll('button.solution')) b.disabled = busy();
    for (const b of ui.corrList.querySelectorAll('button.remove')) b.disabled = busy();
    ui.qapSolve.disabled = !eng || qs.running || qs.datText == null;
    ui.qapShape.disabled = !have || qs.running;
    ui.qapCancel.disabled = !qs.running;
    ui.qapShow.disabled = !(qs.kind === 'shape' && qs.result);
    ui.refined.disabled = Boolean(r && r.refinement?.method === 'none');
    hook.match.display = st.display;
    hook.match.lines = st.lines;
    hook.match.linked = st.linked;
    if (!r && !busy() && ui.solutions.querySelector('.solution')) renderSolutions(null);
    ctx.onChange();
  }

  // ---------------------------------------------------------------- wiring
  ui.selS.addEventListener('change', () => { const e = ctx.entry(ui.selS.value); if (e) { ctx.clearError(); setSlots(e, null); } });
  ui.selT.addEventListener('change', () => { const e = ctx.entry(ui.selT.value); if (e) { ctx.clearError(); setSlots(null, e); } });
  const pickFile = (input, side) => input.addEventListener('change', () => {
    const f = input.files?.[0];
    input.value = '';
    if (f) openFiles([f], side);
  });
  pickFile(ui.fileS, 'source');
  pickFile(ui.fileT, 'target');
  ui.files.addEventListener('change', () => {
    const fs = [...(ui.files.files ?? [])];
    ui.files.value = '';
    if (fs.length) openFiles(fs, st.selected);
  });
  ui.slotS.addEventListener('click', (ev) => { if (ev.target === ui.slotS || ev.target.classList.contains('slot-tag')) select('source'); });
  ui.slotT.addEventListener('click', (ev) => { if (ev.target === ui.slotT || ev.target.classList.contains('slot-tag')) select('target'); });
  ui.paneS.addEventListener('pointerdown', () => select('source'));
  ui.paneT.addEventListener('pointerdown', () => select('target'));
  ui.run.addEventListener('click', () => startMatch());
  ui.cancel.addEventListener('click', () => cancelRun());
  ui.rerun.addEventListener('click', () => { const r = currentResult(); if (r) rematch(r.chosen); });
  ui.resetEdits.addEventListener('click', () => {
    st.added.clear();
    st.removed.clear();
    st.pending = null;
    st.selectedCorr = null;
    renderMarkers();
    updateUi();
  });
  ui.display.addEventListener('change', () => { st.display = ui.display.value; applyColors(); updateUi(); });
  ui.refined.addEventListener('change', () => {
    st.refined = ui.refined.checked;
    applyColors();
    renderRefinedNote();
    if (!st.refined) ensureUnrefined();
    updateUi();
  });
  ui.lines.addEventListener('change', () => { st.lines = ui.lines.checked; scheduleOverlay(); updateUi(); });
  ui.link.addEventListener('change', () => {
    st.linked = ui.link.checked;
    if (st.linked && viewerS && viewerT) viewerT.copyViewFrom(viewerS);
    updateUi();
  });
  ui.resetView.addEventListener('click', () => resetView());
  for (const a of [ui.exportCsv, ui.exportJson, ui.exportReport]) {
    a.addEventListener('click', (ev) => { if (!a.getAttribute('href')) ev.preventDefault(); });
  }
  ui.qapFile.addEventListener('change', () => {
    const f = ui.qapFile.files?.[0];
    ui.qapFile.value = '';
    if (f) openDat(f);
  });
  ui.qapSolve.addEventListener('click', () => runQap('dat'));
  ui.qapShape.addEventListener('click', () => runQap('shape'));
  ui.qapCancel.addEventListener('click', () => qs.abort?.abort());
  ui.qapShow.addEventListener('change', () => renderMarkers());
  window.addEventListener('resize', () => scheduleOverlay());

  /** Loads files and puts them into the slots: two (or more) → source and target; one → `side`. */
  async function openFiles(files, side) {
    ctx.clearError();
    const wanted = files.length >= 2 ? files.slice(0, 2) : files.slice(0, 1);
    let loaded;
    try {
      loaded = await ctx.loadFiles(wanted);
    } catch {
      return; // the error box says why; the slots keep their meshes
    }
    if (!loaded) return;
    if (loaded.length === 1) select(side === 'target' ? 'target' : 'source');
    if (loaded.length >= 2) setSlots(loaded[0], loaded[1]);
    else if (side === 'target') setSlots(null, loaded[0]);
    else setSlots(loaded[0], null);
  }

  function resetView() {
    viewerS?.resetView();
    viewerT?.resetView();
    if (st.linked && viewerS && viewerT) viewerT.copyViewFrom(viewerS);
  }

  /** Keyboard: Esc cancels a pending pick / selection, Delete removes the selected pair. Returns true when handled. */
  function handleKey(ev) {
    if (ev.key === 'Escape') {
      if (st.pending != null || st.selectedCorr != null) {
        st.pending = null;
        st.selectedCorr = null;
        renderMarkers();
        updateUi();
        return true;
      }
      return false;
    }
    if ((ev.key === 'Delete' || ev.key === 'Backspace') && st.selectedCorr != null) {
      removeCorr(st.selectedCorr);
      return true;
    }
    return false;
  }

  function activate() {
    viewerS?.resize();
    viewerT?.resize();
    st.occlusion.clear();
    scheduleOcclusion();
    scheduleOverlay();
  }

  select('source');
  resetStages('match');
  renderResult();
  drawBoundsPlot(ui.qapPlot, null);
  renderCaptions();

  window.__meshmatchTest = Object.assign(window.__meshmatchTest ?? {}, {
    /** Client coordinates of a visible vertex in the source / target view, or null. */
    matchScreenOf: (side, vertex) => viewerOf(side)?.screenOf(0, vertex) ?? null,
    /** The map shown and both meshes' positions (plain arrays), or null. */
    matchData: () => {
      const r = currentResult();
      if (!r) return null;
      return {
        sourceToTarget: Array.from(r.sourceToTarget), targetToSource: Array.from(r.targetToSource),
        sparse: Array.from(r.sparse), dense: Array.from(r.dense),
        targetToSourcePoints: r.targetToSourcePoints
          ? { faces: Array.from(r.targetToSourcePoints.faces), barycentric: Array.from(r.targetToSourcePoints.barycentric) } : null,
        sourceIndices: Array.from(st.source.geometry.getIndex()?.array ?? []),
        sourcePositions: Array.from(st.source.geometry.getAttribute('position').array),
        targetPositions: Array.from(st.target.geometry.getAttribute('position').array),
        targetIndices: Array.from(st.target.geometry.getIndex()?.array ?? []),
      };
    },
    /** The target view's vertex colours (what the transfer wrote), or null. */
    matchTargetColors: () => (st.geomT ? Array.from(st.geomT.getAttribute('color').array) : null),
  });

  return { setSlots, refreshOptions, uses, handleKey, resetView, activate, openFiles, select,
    get selected() { return st.selected; }, get source() { return st.source; }, get target() { return st.target; },
    busy: () => busy() || qs.running };
}
