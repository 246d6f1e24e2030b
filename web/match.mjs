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
import { fmt } from './match/format.mjs';
import { renderSummary } from './match/summary.mjs';
import { createHypotheses } from './match/hypotheses.mjs';
import { createExports } from './match/exports.mjs';
import { createQapPanel } from './match/qap_panel.mjs';
import { createEdits } from './match/edits.mjs';
import { createOverlay } from './match/overlay.mjs';

export const STAGES = ['prepare', 'features', 'qap', 'pmf', 'align', 'refine'];
const RERUN_STAGES = new Set(['pmf', 'align', 'refine']);
const MAX_PROGRESS = 5000; // progress events kept in the hook

const FAST_NOTE = 'one feature-set run: ~0.7× the time (5k pair: 4.6 → 3.2 s natively, 6.5 → 4.1 s here threaded); accuracy on 42 benchmark pairs: under 0.25 geodesic error 0.987 → 0.983 of the points, mean error 3.7 → 4.0 % of √area';
// The "speed" setting: the match options of each choice and what the fast one costs, measured
// (bench/README "Speed": 45 held-out and fresh pairs of TOSCA, FAUST, SCAPE and SHREC'07).
export const SPEEDS = {
  precise: { options: {}, note: '' },
  fast: { options: { secondFeatureSet: false }, note: FAST_NOTE },
};

export function createMatchUi(ctx) {
  const $ = (id) => document.getElementById(id);
  const ui = {
    view: $('match-view'), panes: $('match-panes'), overlay: $('match-overlay'),
    paneS: $('pane-source'), paneT: $('pane-target'), canvasS: $('canvas-source'), canvasT: $('canvas-target'),
    captionS: $('caption-source'), captionT: $('caption-target'),
    selS: $('match-source'), selT: $('match-target'), slotS: $('slot-source'), slotT: $('slot-target'),
    fileS: $('match-file-source'), fileT: $('match-file-target'), files: $('match-files'),
    run: $('match-run'), cancel: $('match-cancel'), status: $('match-status'), stages: $('match-stages'),
    speed: $('match-speed'), speedNote: $('match-speed-note'),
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
    speed: null,          // the setting of the match shown ('precise' | 'fast'; rematches keep it)
    speedSetting: 'precise', // the speed select's value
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
    resultSpeed: 'precise',  // the speed setting the result shown was matched with
    geomS: null, geomT: null, builtFor: null,
    occlusion: new Map(), occlusionTimer: 0, overlayPending: false,
    exportUrls: [],
  };
  const qs = {
    running: false, abort: null, token: 0, datText: null, datName: null,
    live: { lower: [], upper: [], iteration: [] }, result: null, kind: null, pointsFor: null,
  };

  // The parts of this tab (hypotheses.mjs, exports.mjs, qap_panel.mjs, edits.mjs, overlay.mjs) reach the shell and each other
  // through m: getters, so the order of the declarations does not matter.
  const m = {
    get ctx() { return ctx; },
    get busy() { return busy; }, get correspondences() { return correspondences; },
    get currentResult() { return currentResult; }, get engine() { return engine; }, get hook() { return hook; },
    get isActive() { return isActive; }, get pairKey() { return pairKey; }, get pairsOf() { return pairsOf; },
    get qapPoints() { return qapPoints; }, get qs() { return qs; }, get rematch() { return rematch; },
    get renderMarkers() { return renderMarkers; }, get scheduleOcclusion() { return scheduleOcclusion; },
    get scheduleOverlay() { return scheduleOverlay; }, get score() { return score; },
    get select() { return select; }, get selectCorr() { return selectCorr; },
    get setHover() { return setHover; }, get st() { return st; }, get ui() { return ui; },
    get updateUi() { return updateUi; }, get viewerOf() { return viewerOf; }, get viewerS() { return viewerS; },
    get viewerT() { return viewerT; },
  };
  const { score, solutionInfo, pairsOf, renderSolutions, renderPlot } = createHypotheses(m);
  const { report, renderExports } = createExports(m);
  const { qapPoints, qapOptions, scheduleQapDraw, runQap, renderQapResult, openDat } = createQapPanel(m);
  const { correspondences, editsSig, editArgs, renderCorrespondences, renderMarkers, selectCorr, setHover, removeCorr, onPick } = createEdits(m);
  const { scheduleOverlay, scheduleOcclusion, computeOcclusion, drawOverlay } = createOverlay(m);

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
      u = await eng.match(st.source.id, st.target.id, { ...SPEEDS[st.resultSpeed ?? 'precise'].options, refine: false, onProgress, signal: job.abort.signal });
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
  const isActive = () => ctx.isActive();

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
      const speed = SPEEDS[ui.speed?.value] ? ui.speed.value : 'precise';
      const r = await eng.match(src.id, tgt.id, { ...SPEEDS[speed].options, onProgress: (p) => { if (token === st.token) onStageProgress(p); }, signal: abort.signal });
      hook.match.speed = speed;
      if (token !== st.token) { eng.freeMatch?.(r.id).catch(() => {}); return; }
      if (old && old.id !== r.id) eng.freeMatch?.(old.id).catch(() => {});
      st.result = r;
      st.resultSerial++;
      st.resultKind = 'match';
      st.resultEdits = null;
      st.resultFor = `${src.key}>${tgt.key}`;
      st.resultSpeed = speed;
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

  function renderResult() {
    const r = currentResult();
    renderSolutions(r);
    renderExports(r);
    renderPlot(r);
    renderRefinedNote();
    const wasOpen = ui.summary.querySelector('details')?.open ?? false;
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
      // the speed setting's effect: feature-set runs made, finalists given the final stage
      featureSets: r.featureSets?.length ?? 0,
      finalists: Array.from(r.finalCycle ?? []).filter((x) => Number.isFinite(x)).length,
      speed: st.resultSpeed,
    };
    // plain words first, the numbers in a "details" disclosure that stays open once opened
    renderSummary(ui.summary, r, { names: { source: st.source?.name ?? 'the source', target: st.target?.name ?? 'the target' }, wall: st.wall }).open = wasOpen;
    renderMarkers();
  }

  // ---------------------------------------------------------------- UI state
  function updateUi() {
    const eng = engine();
    const have = Boolean(eng && st.source && st.target);
    const r = currentResult();
    ui.run.disabled = !have || busy();
    ui.speed.disabled = busy();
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
  const renderSpeedNote = () => { ui.speedNote.textContent = SPEEDS[ui.speed.value]?.note ?? ''; hook.match.speedSetting = ui.speed.value; };
  ui.speed.addEventListener('change', renderSpeedNote);
  renderSpeedNote();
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
