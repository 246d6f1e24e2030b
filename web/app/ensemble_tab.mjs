// The Ensemble tab (thesis ch. 4.3): 3–20 meshes → engine.ensemble → the mean shape with one
// slider per mode (±3σ) morphing it live, a random sample, the three measures against the
// number of modes (the matcher's maps before, the optimized ones after), each input with the
// colours of the first carried over by the ensemble's maps, and the model as GLB and JSON. With
// "part-based" on, the part half (parts_panel.mjs): labels, painting, synthesis, swaps.
// Part of the page shell (web/app.mjs): m is its context.
import { positionColors } from '../colormap.mjs';
import { Viewer } from '../viewer.mjs';
import { createPartsPanel } from './parts_panel.mjs';

const MIN_MESHES = 3, MAX_MESHES = 20;
const SVG = 'http://www.w3.org/2000/svg';

export function createEnsembleTab(m) {
  const { ui, hook } = m;
  const st = {
    files: [],        // [{ name, bytes }]
    ids: [],          // the engine's ids of the meshes of the last run
    model: null,      // the engine's EnsembleModel
    inputs: [],       // per input { name, positions, indices }
    lambda: [],       // slider values (units of σ)
    geometry: null,   // the mean's geometry (positions morphed in place)
    urls: [],
    running: null,    // AbortController while building
  };
  hook.ensemble = { state: 'idle', files: 0, modes: 0, shown: 'mean', compactness: null, initialCompactness: null, error: null };

  function setState(s) {
    hook.ensemble.state = s;
    ui.ensRun.disabled = !m.engine || st.files.length < MIN_MESHES || st.running !== null;
    ui.ensCancel.hidden = st.running === null;
  }

  // File objects (meshes, and .parts files matched to them by name), or { name, bytes, labels }
  // entries (the demo assemblies).
  async function openFiles(fileList) {
    const all = [...fileList];
    const isParts = (f) => /\.parts$/i.test(f.name);
    const files = all.filter((f) => !isParts(f)), labelFiles = all.filter(isParts);
    if (files.length < MIN_MESHES || files.length > MAX_MESHES) {
      m.showError({ kind: 'usage', message: `the ensemble needs ${MIN_MESHES} to ${MAX_MESHES} meshes; ${files.length} chosen` }, 'ensemble');
      return;
    }
    parts.stopPainting();
    // (a File has a bytes() method in recent browsers: tell the two kinds apart by Blob)
    st.files = await Promise.all(files.map(async (f) => (f instanceof Blob ? { name: f.name, bytes: new Uint8Array(await f.arrayBuffer()), labels: null }
      : { name: f.name, bytes: f.bytes, labels: f.labels ?? null })));
    hook.ensemble.files = st.files.length;
    ui.ensList.replaceChildren(...st.files.map((f, i) => {
      const li = document.createElement('li');
      li.textContent = `${i === 0 ? 'hub: ' : ''}${f.name} (${(f.bytes.length / 1024).toFixed(0)} KB)`;
      return li;
    }));
    ui.ensProgress.textContent = `${st.files.length} meshes: press “Build the shape space”`;
    if (labelFiles.length) {
      await parts.attachLabelFiles(labelFiles);
      if (!ui.ensParts.checked) { ui.ensParts.checked = true; ui.ensParts.dispatchEvent(new Event('change')); }
    }
    parts.renderList();
    parts.refreshPaintList();
    parts.refreshStatus();
    setState('chosen');
  }

  async function freeOld() {
    const ids = st.ids;
    st.ids = [];
    for (const id of ids) await m.engine.freeMesh(id).catch(() => {});
  }

  async function run() {
    if (!m.engine || st.files.length < MIN_MESHES || st.running) return;
    m.clearError();
    const ctl = new AbortController();
    st.running = ctl;
    setState('running');
    const t0 = performance.now();
    try {
      await freeOld();
      st.inputs = [];
      for (const [i, f] of st.files.entries()) {
        ui.ensProgress.textContent = `reading ${f.name} (${i + 1} of ${st.files.length})…`;
        const mesh = await m.engine.loadMesh(f.bytes.slice(), m.mm.formatFromName(f.name));
        st.ids.push(mesh.id);
        const g = await m.engine.geometry(mesh.id);
        st.inputs.push({ name: f.name, positions: g.positions, indices: g.indices });
      }
      // (the field untouched: the engine's defaults, 60 iterations, 30 for the part-based space)
      const iterations = ui.ensIterations.value === ui.ensIterations.defaultValue ? undefined
        : Math.max(0, Math.min(200, Math.round(Number(ui.ensIterations.value) || 0)));
      const onProgress = ({ stage, fraction }) => { ui.ensProgress.textContent = `${stage} ${(100 * fraction).toFixed(0)} %…`; };
      // initial maps: consistent over the hub and 4 neighbours each (the engine's default), from
      // the hub only, or consistent over all pairs (with parts the hub stays the first mesh: every
      // pair through the ring)
      const mode = ui.ensConsistency?.value ?? 'neighbours';
      if (parts.enabled()) {
        const labels = parts.labelsForRun();
        const ring = mode === 'all' ? { syncNeighbours: 1000 } : mode === 'hub' ? { syncNeighbours: 0 } : {};
        const model = await m.engine.ensemble(st.ids, { parts: labels, ...ring, iterations, signal: ctl.signal, onProgress });
        st.model = null;
        hook.ensemble.synchronization = Array.from(model.synchronization ?? []);
        ui.ensProgress.textContent = `${st.files.length} meshes, ${model.types.length} part types, ${model.docks.length} docking rules in ` +
          `${((performance.now() - t0) / 1000).toFixed(1)} s (match ${model.seconds.match.toFixed(1)} s, optimize ${model.seconds.optimize.toFixed(1)} s)` +
          (mode === 'hub' ? '; from the hub only' : `; consistent, ${model.matches} matches`);
        hook.ensemble.modes = 0;
        parts.showModel(model);
        st.running = null;
        setState('ready');
        return;
      }
      parts.reset();
      const initial = mode === 'all' ? { hub: 'auto' } : mode === 'hub' ? { syncNeighbours: 0 } : {};
      const model = await m.engine.ensemble(st.ids, { ...initial, iterations, signal: ctl.signal, onProgress });
      st.model = model;
      hook.ensemble.hub = model.hub;
      hook.ensemble.synchronization = Array.from(model.synchronization ?? []);
      ui.ensProgress.textContent = `${st.files.length} meshes, ${model.vertices} points, ${model.modes} modes in ` +
        `${((performance.now() - t0) / 1000).toFixed(1)} s (match ${model.seconds.match.toFixed(1)} s, optimize ${model.seconds.optimize.toFixed(1)} s)` +
        (mode === 'all' ? `; all pairs, hub ${st.files[model.hub]?.name ?? model.hub}` : mode === 'neighbours' ? `; consistent, ${model.matches} matches` : '; from the hub only');
      showModel();
      setState('ready');
    } catch (e) {
      hook.ensemble.error = e?.kind ?? 'internal';
      ui.ensProgress.textContent = e?.kind === 'cancelled' ? 'cancelled' : '';
      if (e?.kind !== 'cancelled') m.showError(e, 'ensemble');
      st.running = null;
      setState(e?.kind === 'cancelled' ? 'cancelled' : 'error');
      return;
    }
    st.running = null;
    setState('ready');
  }

  function showModel() {
    const M = st.model;
    hook.ensemble.modes = M.modes;
    hook.ensemble.compactness = [...M.compactness];
    hook.ensemble.initialCompactness = [...M.initial.compactness];
    ui.ensResult.hidden = false;
    ui.ensPartsResult.hidden = true;
    // sliders
    st.lambda = new Array(M.modes).fill(0);
    ui.ensSliders.replaceChildren(...Array.from({ length: M.modes }, (_, k) => {
      const row = document.createElement('label');
      row.className = 'ens-slider';
      const s = document.createElement('input');
      Object.assign(s, { type: 'range', min: '-3', max: '3', step: '0.05', value: '0' });
      s.dataset.testid = `ens-mode-${k}`;
      s.setAttribute('data-testid', `ens-mode-${k}`);
      s.setAttribute('aria-label', `mode ${k + 1}`);
      const out = document.createElement('span');
      out.className = 'ens-value';
      out.textContent = '0.00σ';
      s.addEventListener('input', () => {
        st.lambda[k] = Number(s.value);
        out.textContent = `${st.lambda[k].toFixed(2)}σ`;
        if (hook.ensemble.shown !== 'mean') showInput('mean');
        morph();
      });
      row.append(`mode ${k + 1} (σ ${M.sigma[k].toPrecision(3)})`, s, out);
      return row;
    }));
    // what to show
    ui.ensShow.replaceChildren(new Option('the model (mean + modes)', 'mean'),
      ...st.inputs.map((inp, j) => new Option(`input ${j}: ${inp.name}${j === 0 ? ' (colours)' : ' (colours carried over)'}`, String(j))));
    ui.ensShow.value = 'mean';
    showInput('mean');
    plotMeasures();
    exports();
  }

  function morph() {
    const M = st.model, g = st.geometry;
    if (!M || !g) return;
    const p = g.getAttribute('position').array;
    p.set(M.mean);
    for (let k = 0; k < M.modes; ++k) {
      const l = st.lambda[k];
      if (!l) continue;
      const v = M.modeVectors[k];
      for (let i = 0; i < p.length; ++i) p[i] += l * v[i];
    }
    hook.ensemble.lambda = [...st.lambda];
    m.viewer?.positionsChanged(0);
  }

  // The colours of input 0 (from its positions) carried to input j by the ensemble's map 0 → j:
  // each hit vertex averages the colours sent to it; the others take a hit neighbour's (rings).
  function carriedColours(j) {
    const M = st.model, src = st.inputs[0], dst = st.inputs[j];
    const c0 = positionColors(src.positions, new Float32Array(src.positions.length));
    if (j === 0) return c0;
    const n = dst.positions.length / 3, out = new Float32Array(3 * n), count = new Uint32Array(n);
    const map = M.maps[j];
    for (let v = 0; v < map.length; ++v) {
      const w = map[v];
      for (let c = 0; c < 3; ++c) out[3 * w + c] += c0[3 * v + c];
      count[w]++;
    }
    for (let w = 0; w < n; ++w) if (count[w]) for (let c = 0; c < 3; ++c) out[3 * w + c] /= count[w];
    const nb = Array.from({ length: n }, () => []);
    const I = dst.indices;
    for (let f = 0; f < I.length; f += 3)
      for (let c = 0; c < 3; ++c) nb[I[f + c]].push(I[f + (c + 1) % 3], I[f + (c + 2) % 3]);
    let front = [];
    for (let w = 0; w < n; ++w) if (count[w]) front.push(w);
    while (front.length) {
      const next = [];
      for (const w of front) for (const u of nb[w]) if (!count[u]) {
        count[u] = 1;
        for (let c = 0; c < 3; ++c) out[3 * u + c] = out[3 * w + c];
        next.push(u);
      }
      front = next;
    }
    return out;
  }

  function showInput(which) {
    const M = st.model;
    if (!M) return;
    hook.ensemble.shown = which;
    ui.ensShow.value = which;
    let geometry;
    if (which === 'mean') {
      geometry = Viewer.makeGeometry({ positions: new Float32Array(M.mean), indices: M.faces });
      positionColors(M.mean, geometry.getAttribute('color').array);
      st.geometry = geometry;
    } else {
      const j = Number(which), inp = st.inputs[j];
      geometry = Viewer.makeGeometry({ positions: inp.positions.slice(), indices: inp.indices });
      geometry.getAttribute('color').array.set(carriedColours(j));
      st.geometry = null;
    }
    if (m.hook.view !== 'ensemble') m.setView('ensemble');
    m.viewer?.setGeometry(geometry, true);
    m.viewer?.setSlotMaterial(0, 'vertex');
    m.viewer?.colorsChanged(0);
    if (which === 'mean') morph();
  }

  function sample() {
    const M = st.model;
    if (!M) return;
    const gauss = () => Math.sqrt(-2 * Math.log(1 - Math.random())) * Math.cos(2 * Math.PI * Math.random());
    const sliders = ui.ensSliders.querySelectorAll('input[type=range]');
    for (let k = 0; k < M.modes; ++k) {
      st.lambda[k] = Math.max(-3, Math.min(3, gauss()));
      sliders[k].value = String(st.lambda[k]);
      sliders[k].nextSibling.textContent = `${st.lambda[k].toFixed(2)}σ`;
    }
    if (hook.ensemble.shown !== 'mean') showInput('mean');
    morph();
  }

  function resetSliders() {
    const sliders = ui.ensSliders.querySelectorAll('input[type=range]');
    st.lambda.fill(0);
    sliders.forEach((s) => { s.value = '0'; s.nextSibling.textContent = '0.00σ'; });
    if (hook.ensemble.shown !== 'mean') showInput('mean');
    morph();
  }

  // Three small charts: compactness, generalization, specificity against the number of modes,
  // before (dashed) and after (solid) the optimization.
  function plotMeasures() { plotInto(ui.ensPlot, st.model, null); }

  // The three charts of a model's measures (M.initial dashed, M solid) into svg; the polylines'
  // test ids are ens-plot-<key>-<before|after>, with `tag` inserted after ens-plot- when given.
  function plotInto(svg, M, tag) {
    svg.replaceChildren();
    const W = 100, H = 80, pad = 12;
    const charts = [['compactness', '↑'], ['generalization', '↓'], ['specificity', '↓']];
    charts.forEach(([key, better], c) => {
      const a = M.initial[key], b = M[key];
      const all = [...a, ...b];
      const lo = Math.min(...all), hi = Math.max(...all), d = a.length;
      const x = (i) => c * W + pad + (d > 1 ? (i / (d - 1)) * (W - 2 * pad) : (W - 2 * pad) / 2);
      const y = (v) => H - pad - (hi > lo ? ((v - lo) / (hi - lo)) * (H - 2 * pad) : (H - 2 * pad) / 2);
      const line = (vals, cls) => {
        const p = document.createElementNS(SVG, 'polyline');
        p.setAttribute('points', Array.from(vals, (v, i) => `${x(i).toFixed(1)},${y(v).toFixed(1)}`).join(' '));
        p.setAttribute('class', cls);
        p.setAttribute('data-testid', tag ? `ens-plot-${tag}-${key}-${cls}` : `ens-plot-${key}-${cls}`);
        svg.append(p);
      };
      line(a, 'before');
      line(b, 'after');
      const t = document.createElementNS(SVG, 'text');
      t.setAttribute('x', String(c * W + W / 2));
      t.setAttribute('y', '9');
      t.setAttribute('text-anchor', 'middle');
      t.textContent = `${key} ${better}`;
      svg.append(t);
    });
    const leg = document.createElementNS(SVG, 'text');
    leg.setAttribute('x', '150');
    leg.setAttribute('y', String(H + 8));
    leg.setAttribute('text-anchor', 'middle');
    leg.textContent = 'x: modes 1 … N−1 · dashed: the matcher’s maps · solid: optimized';
    svg.append(leg);
  }

  function exports() {
    for (const u of st.urls) URL.revokeObjectURL(u);
    st.urls = [];
    const M = st.model;
    const json = JSON.stringify({
      shapes: st.inputs.map((i) => i.name), hub: M.hub, vertices: M.vertices, modes: M.modes,
      sigma: [...M.sigma], coefficients: Array.from({ length: st.inputs.length }, (_, i) => [...M.coefficients.subarray(i * M.modes, (i + 1) * M.modes)]),
      compactness: [...M.compactness], generalization: [...M.generalization], specificity: [...M.specificity],
      energy: [...M.energy], seconds: M.seconds,
      initial: { compactness: [...M.initial.compactness], generalization: [...M.initial.generalization], specificity: [...M.initial.specificity] },
    });
    for (const [a, blob] of [[ui.ensExportGlb, new Blob([M.glb], { type: 'model/gltf-binary' })],
      [ui.ensExportJson, new Blob([json], { type: 'application/json' })]]) {
      const u = URL.createObjectURL(blob);
      st.urls.push(u);
      a.href = u;
      a.classList.remove('disabled');
      a.removeAttribute('aria-disabled');
    }
    hook.ensemble.exports = { glb: M.glb.length, json: json.length };
  }

  const parts = createPartsPanel(m, st, plotInto, openFiles);

  function wire() {
    parts.wire();
    ui.ensFiles.addEventListener('change', () => { openFiles(ui.ensFiles.files); ui.ensFiles.value = ''; });
    ui.ensRun.addEventListener('click', () => run());
    ui.ensCancel.addEventListener('click', () => st.running?.abort());
    ui.ensShow.addEventListener('change', () => showInput(ui.ensShow.value));
    ui.ensSample.addEventListener('click', () => sample());
    ui.ensZero.addEventListener('click', () => resetSliders());
    ui.viewEnsemble.addEventListener('click', () => {
      m.setView('ensemble');
      if (st.model) showInput(hook.ensemble.shown);
      else parts.showCurrent();
      m.updateState();
    });
  }

  return { wireEnsemble: wire, ensembleReady: () => setState(hook.ensemble.state), openEnsembleFiles: openFiles };
}
