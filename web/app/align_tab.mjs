// The Align A → B tab (thesis ch. 5): the Green's-function alignment of two meshes from clicked
// or example constraints, shown as a colour transfer and as the source blended onto the target.
// Part of the page shell (web/app.mjs): m is its context.
import { positionColors } from '../colormap.mjs';
import { Viewer } from '../viewer.mjs';

export function createAlignTab(m) {
  const { ui, hook, pair, entries } = m;  // the shell's state (objects, never reassigned)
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
    m.matchUi?.refreshOptions();
    m.updateState();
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
      sw.style.background = `#${m.PAIR_COLORS[i % m.PAIR_COLORS.length].toString(16).padStart(6, '0')}`;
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
    if (!m.viewer || !pair.source || !pair.target) return;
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
      m.viewer.setSlots([{ geometry: pair.blend }], fit, { center, radius });
    } else {
      m.viewer.setSlots([{ geometry: pair.geomS, offset: pair.offsets[0] }, { geometry: pair.geomT, offset: pair.offsets[1] }], fit);
      updatePairMarkers();
    }
    m.renderCaption();
  }

  function updatePairMarkers() {
    if (!m.viewer || hook.view !== 'pair' || pair.view === 'blend' && pair.result) return;
    const colors = pair.constraints.map((_, i) => m.PAIR_COLORS[i % m.PAIR_COLORS.length]);
    const gs = pair.source.geometry, gt = pair.target.geometry;
    m.viewer.setMarkers(0, 'constraints', pair.constraints.map(([s]) => m.vertexPosition(gs, s)), colors, 0.02);
    m.viewer.setMarkers(1, 'constraints', pair.constraints.map(([, t]) => m.vertexPosition(gt, t)), colors, 0.02);
    const p = pair.pending;
    m.viewer.setMarkers(0, 'pending', p && p.side === 'source' ? [m.vertexPosition(gs, p.vertex)] : null, 0xffffff, 0.026);
    m.viewer.setMarkers(1, 'pending', p && p.side === 'target' ? [m.vertexPosition(gt, p.vertex)] : null, 0xffffff, 0.026);
  }

  function showPairView() {
    if (!pair.source || !pair.target) return;
    m.setView('pair');
    buildPairScene(true);
    m.updateState();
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
    m.updateState();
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
      m.showError({ kind: 'usage', message: 'example constraints need two meshes whose vertices correspond by index' }, 'align');
      return;
    }
    m.clearError();
    const ids = farthestPoints(src.geometry.getAttribute('position').array, m.EXAMPLE_CONSTRAINTS);
    pair.constraints = ids.map((i) => [i, i]);
    pair.pending = null;
    renderConstraints();
    if (hook.view !== 'pair') showPairView();
    else updatePairMarkers();
    m.updateState();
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
    if (!m.engine || !src || !tgt || pair.running) return;
    m.clearError();
    if (pair.constraints.length === 0) {
      m.showError({ kind: 'usage', message: 'no constraints: click corresponding points in the pair view, or use the example constraints' }, 'align');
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
    m.updateState();
    m.setBar(ui.alignProgress, ui.alignProgressBar, ui.alignProgressLabel, null, `spectra (k=${k})…`);
    const t0 = performance.now();
    try {
      const r = await m.engine.align(src.id, tgt.id, {
        constraints: Int32Array.from(pair.constraints.flat()), k, iterations, embedding,  // (align's own operator default: cotan)
        onProgress: ({ iteration, energy }) => {
          hook.align.progress.push({ iteration, energy });
          m.setBar(ui.alignProgress, ui.alignProgressBar, ui.alignProgressLabel, iterations ? iteration / iterations : 1,
            `iteration ${iteration}/${iterations} · energy ${m.fmtNum(energy, 4)}`);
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
        `energy ${m.fmtNum(r.energy[0], 4)} → ${m.fmtNum(r.energy[r.energy.length - 1], 4)}`,
        `alignment ${r.seconds.toFixed(2)} s + spectra ${r.spectraSeconds.toFixed(2)} s`,
      ];
      if (meanError != null) lines.push(`mean error if vertex i ↔ i: ${m.fmtNum(meanError, 3)} (/√area)`);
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
      m.showError(e, 'alignment');
    } finally {
      if (token === pair.token) {
        pair.running = false;
        m.hideBar(ui.alignProgress, ui.alignProgressBar);
      }
      m.updateState();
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
    ui.viewSingle.addEventListener('click', () => m.showSingleView());
    ui.viewMatch.addEventListener('click', () => { m.setView('match'); m.updateState(); });
    ui.viewPair.addEventListener('click', () => showPairView());
    const pick = (sel, role) => sel.addEventListener('change', () => {
      const e = entries.get(sel.value);
      if (!e) return;
      if (role === 'source') pair.source = e; else pair.target = e;
      m.clearError();
      resetPair();
      m.updateState();
    });
    pick(ui.alignSource, 'source');
    pick(ui.alignTarget, 'target');
    ui.alignExample.addEventListener('click', () => useExampleConstraints());
    ui.alignClear.addEventListener('click', () => {
      pair.constraints = [];
      pair.pending = null;
      renderConstraints();
      updatePairMarkers();
      m.updateState();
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
        m.viewer?.positionsChanged(0);
        m.renderCaption();
      }
    });
  }

  return { refreshAlignOptions, resetPair, renderConstraints, colorSourceAndTarget, buildPairScene, updatePairMarkers, showPairView, onPairPick, useExampleConstraints, runAlign, applyBlend, setPairView, wireAlign };
}
