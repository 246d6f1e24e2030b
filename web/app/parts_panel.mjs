// The part-based half of the Ensemble tab (thesis §4.4): part labels per mesh (from .parts files,
// the demo assemblies, or painted with a brush, with undo), engine.ensemble with parts, then an
// assembly synthesized from the part shape spaces (engine.synthesize): one slider per part and
// mode (±3σ), a part swap control per docking site (any part type the collection docked there),
// "sample a random assembly", the measures of a part type before / after, each input with its
// optimized segmentation, exports of the assembly (GLB), the part model (JSON) and painted labels.
// Created by the Ensemble tab (ensemble_tab.mjs), which owns the files and the run.
import { Viewer } from '../viewer.mjs';

const SVG = 'http://www.w3.org/2000/svg';
const MAX_SLIDER_MODES = 3;  // sliders per part (the first modes)
// part type → colour (cycled)
const PALETTE = [[0.62, 0.66, 0.74], [0.95, 0.55, 0.25], [0.30, 0.70, 0.95], [0.45, 0.80, 0.40], [0.90, 0.35, 0.55],
  [0.95, 0.85, 0.30], [0.60, 0.45, 0.90], [0.35, 0.85, 0.80], [0.85, 0.50, 0.85], [0.55, 0.55, 0.30]];
export const partColour = (t) => PALETTE[((t % PALETTE.length) + PALETTE.length) % PALETTE.length];

// Vertex colours from face labels (each vertex takes the label of a face it is in: the last).
function labelColours(indices, labels, nv) {
  const c = new Float32Array(3 * nv);
  for (let f = 0; f < labels.length; ++f) {
    const col = partColour(labels[f]);
    for (let k = 0; k < 3; ++k) c.set(col, 3 * indices[3 * f + k]);
  }
  return c;
}

export function createPartsPanel(m, st, plotInto, openFiles) {
  const { ui, hook } = m;
  const ps = {
    model: null,       // the engine's PartEnsembleModel
    layout: null,      // { input, replace: [], params: {} } of the shown assembly
    assembly: null,    // the last synthesis
    painting: null,    // { file, geometry, stroke } while the brush is on
    undo: [],          // strokes: [{ file, faces: Int32Array, before: Int32Array }]
    pending: 0, again: false,
    urls: [],
  };
  hook.ensemble.parts = { enabled: false, labelled: 0, painted: 0, undo: 0, types: 0, docks: 0, synth: 0, shown: null,
    layout: null, assembly: null, error: null };

  const enabled = () => ui.ensParts.checked;
  // per file: the sum of its labels (for tests: painting and undo change it and back)
  const checksum = () => { hook.ensemble.parts.checksum = st.files.map((f) => (f.labels ? f.labels.reduce((a, b) => a + b, 0) : null)); };
  const labelled = () => st.files.filter((f) => f.labels).length;

  function status(text) { ui.ensPartsStatus.textContent = text; }
  function refreshStatus() {
    hook.ensemble.parts.labelled = labelled();
    checksum();
    if (!enabled()) return;
    const missing = st.files.filter((f) => !f.labels).map((f) => f.name);
    status(st.files.length === 0 ? 'open 3–20 meshes (with their .parts), or the demo assemblies'
      : missing.length ? `no part labels yet: ${missing.join(', ')} — open their .parts or paint them`
        : `${st.files.length} meshes, all with part labels: press “Build the shape space”`);
  }

  function setEnabled(on) {
    ui.ensParts.checked = on;
    hook.ensemble.parts.enabled = on;
    ui.ensPartsPanel.hidden = !on;
    if (!on) stopPainting();
    refreshPaintList();
    refreshStatus();
  }

  // -------------------------------------------------------------- labels from files
  function parseLabels(text, name) {
    const out = [];
    text.split('\n').forEach((line, i) => {
      const t = line.trim();
      if (!t || t.startsWith('#')) return;
      if (!/^\d+$/.test(t) || Number(t) > 255) throw Object.assign(new Error(`${name}: line ${i + 1} is not a part type 0 … 255: '${t.slice(0, 20)}'`), { kind: 'parse' });
      out.push(Number(t));
    });
    return Int32Array.from(out);
  }
  const stem = (name) => name.replace(/\.[^.]*$/, '');
  // .parts files given with the meshes or later: matched to a mesh by name
  async function attachLabelFiles(files) {
    for (const f of files) {
      const target = st.files.find((x) => stem(x.name) === stem(f.name));
      if (!target) {
        m.showError({ kind: 'usage', message: `${f.name}: no mesh named ${stem(f.name)}.* among the ensemble's meshes` }, 'ensemble');
        continue;
      }
      try {
        target.labels = parseLabels(await f.text(), f.name);
        target.painted = false;
      } catch (e) {
        m.showError({ kind: e.kind ?? 'parse', message: e.message }, 'ensemble');
      }
    }
    renderList();
    refreshStatus();
  }

  function renderList() {
    ui.ensList.querySelectorAll('li').forEach((li, i) => {
      const f = st.files[i];
      if (!f) return;
      li.dataset.labels = f.labels ? (f.painted ? 'painted' : 'file') : 'none';
      li.title = f.labels ? `${f.labels.length} face labels (${f.painted ? 'painted' : 'from a file'})` : 'no part labels';
    });
  }

  // -------------------------------------------------------------- the demo assemblies
  async function loadDemo() {
    const { demoAssemblies } = await import('./part_demo.mjs');
    const demo = demoAssemblies();
    const enc = new TextEncoder();
    await openFiles(demo.map((a) => ({ name: a.name, bytes: enc.encode(a.off), labels: Int32Array.from(a.labels) })));
    setEnabled(true);
  }

  // -------------------------------------------------------------- painting
  function refreshPaintList() {
    const keep = ui.ensPaintInput.value;
    ui.ensPaintInput.replaceChildren(...st.files.map((f, i) => new Option(`paint ${i}: ${f.name}`, String(i))));
    if (keep && Number(keep) < st.files.length) ui.ensPaintInput.value = keep;
  }

  async function paintGeometry(file) {
    if (file.geometry) return file.geometry;
    const mesh = await m.engine.loadMesh(file.bytes.slice(), m.mm.formatFromName(file.name));
    try {
      const g = await m.engine.geometry(mesh.id);
      file.geometry = { positions: g.positions, indices: g.indices };
    } finally {
      await m.engine.freeMesh(mesh.id).catch(() => {});
    }
    return file.geometry;
  }

  async function startPainting() {
    const file = st.files[Number(ui.ensPaintInput.value)];
    if (!file || !m.engine) { ui.ensPaint.checked = false; return; }
    const g = await paintGeometry(file);
    const nf = g.indices.length / 3;
    if (!file.labels || file.labels.length !== nf) file.labels = new Int32Array(nf);
    const geometry = Viewer.makeGeometry({ positions: g.positions.slice(), indices: g.indices });
    geometry.getAttribute('color').array.set(labelColours(g.indices, file.labels, g.positions.length / 3));
    // face centroids for the brush, and the size it is relative to
    const P = g.positions, I = g.indices, cen = new Float32Array(3 * nf);
    for (let f = 0; f < nf; ++f)
      for (let c = 0; c < 3; ++c) cen[3 * f + c] = (P[3 * I[3 * f] + c] + P[3 * I[3 * f + 1] + c] + P[3 * I[3 * f + 2] + c]) / 3;
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let v = 0; v < P.length; v += 3) for (let c = 0; c < 3; ++c) { lo[c] = Math.min(lo[c], P[v + c]); hi[c] = Math.max(hi[c], P[v + c]); }
    const diag = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    ps.painting = { file, geometry, centroids: cen, diag, stroke: null };
    hook.ensemble.parts.shown = `paint:${st.files.indexOf(file)}`;
    if (m.hook.view !== 'ensemble') m.setView('ensemble');
    m.viewer?.setGeometry(geometry, true);
    m.viewer?.setSlotMaterial(0, 'vertex');
    m.viewer?.colorsChanged(0);
    if (m.viewer) m.viewer.controls.enabled = false;
    ui.ensPaint.checked = true;
    refreshStatus();
  }

  function stopPainting() {
    if (ps.painting && m.viewer) m.viewer.controls.enabled = true;
    ps.painting = null;
    ui.ensPaint.checked = false;
  }

  // Paints the faces whose centroid lies within the brush of the point under the pointer.
  function paintAt(x, y) {
    const P = ps.painting;
    if (!P || !m.viewer) return;
    const hit = m.viewer.pick(x, y);
    if (!hit) return;
    const type = Math.max(0, Math.min(255, Math.round(Number(ui.ensPaintType.value) || 0)));
    const r2 = (Number(ui.ensPaintRadius.value) * P.diag) ** 2;
    const [hx, hy, hz] = hit.point, c = P.centroids, L = P.file.labels;
    const stroke = P.stroke;
    let changed = false;
    for (let f = 0; f < L.length; ++f) {
      const d = (c[3 * f] - hx) ** 2 + (c[3 * f + 1] - hy) ** 2 + (c[3 * f + 2] - hz) ** 2;
      if (d > r2 || L[f] === type) continue;
      if (!stroke.before.has(f)) stroke.before.set(f, L[f]);
      L[f] = type;
      changed = true;
    }
    if (!changed) return;
    P.file.painted = true;
    const g = P.file.geometry;
    P.geometry.getAttribute('color').array.set(labelColours(g.indices, L, g.positions.length / 3));
    m.viewer.colorsChanged(0);
    hook.ensemble.parts.painted = [...st.files].reduce((s, f) => s + (f.painted ? 1 : 0), 0);
    checksum();
  }

  function wirePainting() {
    const el = ui.canvas;
    el.addEventListener('pointerdown', (ev) => {
      if (!ps.painting || ev.button !== 0) return;
      ps.painting.stroke = { before: new Map() };
      el.setPointerCapture?.(ev.pointerId);
      paintAt(ev.clientX, ev.clientY);
    });
    el.addEventListener('pointermove', (ev) => {
      if (!ps.painting?.stroke || !(ev.buttons & 1)) return;
      paintAt(ev.clientX, ev.clientY);
    });
    const end = () => {
      const P = ps.painting;
      if (!P?.stroke) return;
      if (P.stroke.before.size) {
        ps.undo.push({ file: P.file, faces: Int32Array.from(P.stroke.before.keys()), before: Int32Array.from(P.stroke.before.values()) });
        exportLabels(P.file);
      }
      P.stroke = null;
      ui.ensUndo.disabled = ps.undo.length === 0;
      hook.ensemble.parts.undo = ps.undo.length;
      renderList();
      refreshStatus();
    };
    el.addEventListener('pointerup', end);
    el.addEventListener('pointercancel', end);
  }

  function undo() {
    const s = ps.undo.pop();
    if (!s) return;
    for (let k = 0; k < s.faces.length; ++k) s.file.labels[s.faces[k]] = s.before[k];
    if (ps.painting?.file === s.file) {
      const g = s.file.geometry;
      ps.painting.geometry.getAttribute('color').array.set(labelColours(g.indices, s.file.labels, g.positions.length / 3));
      m.viewer?.colorsChanged(0);
    }
    exportLabels(s.file);
    ui.ensUndo.disabled = ps.undo.length === 0;
    hook.ensemble.parts.undo = ps.undo.length;
    checksum();
  }

  function setLink(a, blob, name) {
    const u = URL.createObjectURL(blob);
    ps.urls.push(u);
    a.href = u;
    if (name) a.download = name;
    a.classList.remove('disabled');
    a.removeAttribute('aria-disabled');
  }
  function exportLabels(file) {
    setLink(ui.ensExportLabels, new Blob([Array.from(file.labels).join('\n') + '\n'], { type: 'text/plain' }), `${stem(file.name)}.parts`);
  }

  // -------------------------------------------------------------- the run and the result
  // The labels of every file, or a usage error naming those without.
  function labelsForRun() {
    const missing = st.files.filter((f) => !f.labels).map((f) => f.name);
    if (missing.length) throw Object.assign(new Error(`no part labels for ${missing.join(', ')}: open their .parts files or paint them`), { kind: 'usage' });
    return st.files.map((f) => f.labels);
  }

  function showModel(model) {
    for (const u of ps.urls) URL.revokeObjectURL(u);
    ps.urls = [];
    stopPainting();
    ps.model = model;
    ui.ensResult.hidden = true;
    ui.ensPartsResult.hidden = false;
    Object.assign(hook.ensemble.parts, { types: model.types.length, docks: model.docks.length, error: null });
    ui.ensPartsShow.replaceChildren(
      ...st.inputs.map((inp, j) => new Option(`assembly: the layout of input ${j} (${inp.name})`, `layout:${j}`)),
      ...st.inputs.map((inp, j) => new Option(`input ${j}: ${inp.name} (optimized segmentation)`, `input:${j}`)));
    ui.ensMeasureType.replaceChildren(...model.types.filter((t) => t.modes > 0)
      .map((t) => new Option(`measures of part type ${t.type} (${t.shapes.length} shapes, ${t.vertices} points)`, String(t.type))));
    plotType();
    setLink(ui.ensExportPartsModel, new Blob([model.model], { type: 'application/json' }), 'parts_model.json');
    ui.ensPartsShow.value = 'layout:0';
    ps.layout = { input: 0, replace: [], params: {} };
    show('layout:0');
  }

  function plotType() {
    const t = ps.model?.types.find((x) => String(x.type) === ui.ensMeasureType.value);
    if (t) plotInto(ui.ensPartsPlot, t, `parts-${t.type}`);
  }

  function show(which) {
    const model = ps.model;
    if (!model) return;
    ui.ensPartsShow.value = which;
    hook.ensemble.parts.shown = which;
    const [kind, k] = which.split(':');
    if (kind === 'input') {
      const j = Number(k), inp = st.inputs[j];
      const geometry = Viewer.makeGeometry({ positions: inp.positions.slice(), indices: inp.indices });
      geometry.getAttribute('color').array.set(labelColours(inp.indices, model.labels[j], inp.positions.length / 3));
      display(geometry);
      return;
    }
    ps.layout = { input: Number(k), replace: [], params: {} };
    synthesize(true);
  }

  function display(geometry) {
    if (m.hook.view !== 'ensemble') m.setView('ensemble');
    m.viewer?.setGeometry(geometry, true);
    m.viewer?.setSlotMaterial(0, 'vertex');
    m.viewer?.colorsChanged(0);
  }

  // One synthesis at a time; slider moves meanwhile coalesce into one more.
  async function synthesize(rebuildControls = false) {
    if (!ps.model || !m.engine) return;
    if (ps.pending) { ps.again = true; ps.rebuild ||= rebuildControls; return; }
    ps.pending = 1;
    try {
      const layout = { input: ps.layout.input, ...(ps.layout.replace.length ? { replace: ps.layout.replace } : {}) };
      const a = await m.engine.synthesize(ps.model, layout, { params: ps.layout.params, glb: true });
      ps.assembly = a;
      hook.ensemble.parts.synth++;
      hook.ensemble.parts.layout = a.layout;
      hook.ensemble.parts.assembly = { vertices: a.positions.length / 3, faces: a.faceType.length, welded: a.welded, tJunctions: a.tJunctions,
        blendedDocks: a.blendedDocks,
        types: [...new Set(a.faceType)].sort((x, y) => x - y) };
      ui.ensAssemblyInfo.textContent = `${a.layout.parts.length} parts (types ${hook.ensemble.parts.assembly.types.join(', ')}), ` +
        `${a.positions.length / 3} vertices; seams: ${a.welded} shared vertices, ${a.tJunctions} on the other part's boundary, ` +
        `${a.blendedDocks} blended toward their pair geometry`;
      const geometry = Viewer.makeGeometry({ positions: a.positions, indices: a.indices });
      geometry.getAttribute('color').array.set(labelColours(a.indices, a.faceType, a.positions.length / 3));
      if (ps.model && ui.ensPartsShow.value.startsWith('layout:')) display(geometry);
      setLink(ui.ensExportAssembly, new Blob([a.glb], { type: 'model/gltf-binary' }), 'assembly.glb');
      if (rebuildControls || ps.rebuild) { ps.rebuild = false; controls(); }
    } catch (e) {
      hook.ensemble.parts.error = e?.kind ?? 'internal';
      m.showError(e, 'ensemble');
    } finally {
      ps.pending = 0;
      if (ps.again) { ps.again = false; synthesize(); }
    }
  }

  // Sliders per part and mode; a swap select per docking site of the layout.
  function controls() {
    const model = ps.model, layout = ps.assembly?.layout;
    if (!model || !layout) return;
    const typeOf = (t) => model.types.find((x) => x.type === t);
    const rows = [];
    layout.parts.forEach((p, i) => {
      const T = typeOf(p.type);
      if (!T) return;
      const given = ps.layout.params[i] ?? p.params ?? [];
      for (let k = 0; k < Math.min(T.modes, MAX_SLIDER_MODES); ++k) {
        const row = document.createElement('label');
        row.className = 'ens-slider';
        const s = document.createElement('input');
        const v0 = Math.max(-3, Math.min(3, given[k] ?? 0));
        Object.assign(s, { type: 'range', min: '-3', max: '3', step: '0.05', value: String(v0) });
        s.setAttribute('data-testid', `ens-part-${i}-mode-${k}`);
        s.setAttribute('aria-label', `part ${i} (type ${p.type}) mode ${k + 1}`);
        const out = document.createElement('span');
        out.className = 'ens-value';
        out.textContent = `${v0.toFixed(2)}σ`;
        s.addEventListener('input', () => {
          const cur = Array.from(ps.layout.params[i] ?? p.params ?? []);
          while (cur.length <= k) cur.push(0);
          cur[k] = Number(s.value);
          ps.layout.params[i] = cur;
          out.textContent = `${cur[k].toFixed(2)}σ`;
          hook.ensemble.parts.params = JSON.parse(JSON.stringify(ps.layout.params));
          synthesize();
        });
        row.append(`part ${i} · type ${p.type} · mode ${k + 1}`, s, out);
        rows.push(row);
      }
    });
    ui.ensPartSliders.replaceChildren(...rows);
    // swaps: at each dock, the part on the b side may be any type the collection docked at (type of a, site a)
    const swaps = [];
    layout.docks.forEach((d, di) => {
      const ta = layout.parts[d.a].type, tb = layout.parts[d.b].type;
      const allowed = new Set();
      for (const r of model.docks) {
        if (r.typeA === ta && r.siteA === d.site_a) allowed.add(r.typeB);
        if (r.typeB === ta && r.siteB === d.site_a) allowed.add(r.typeA);
      }
      if (allowed.size < 2) return;
      const row = document.createElement('label');
      row.className = 'ens-swap';
      const sel = document.createElement('select');
      sel.setAttribute('data-testid', `ens-swap-${di}`);
      sel.setAttribute('aria-label', `the part at site ${d.site_a} of part ${d.a}`);
      for (const t of [...allowed].sort((x, y) => x - y)) sel.append(new Option(`type ${t}`, String(t)));
      sel.value = String(tb);
      sel.addEventListener('change', () => {
        const t = Number(sel.value);
        ps.layout.replace = ps.layout.replace.filter((r) => r.part !== d.b).concat(t === tb && !ps.layout.replace.some((r) => r.part === d.b) ? [] : [{ part: d.b, type: t }]);
        delete ps.layout.params[d.b];
        synthesize(true);
      });
      row.append(`at site ${d.site_a} of part ${d.a} (type ${ta}): `, sel);
      swaps.push(row);
    });
    ui.ensSwaps.replaceChildren(...swaps);
    hook.ensemble.parts.swaps = swaps.length;
    hook.ensemble.parts.sliders = rows.length;
  }

  function sampleAll(zero = false) {
    const gauss = () => Math.sqrt(-2 * Math.log(1 - Math.random())) * Math.cos(2 * Math.PI * Math.random());
    const layout = ps.assembly?.layout;
    if (!layout) return;
    layout.parts.forEach((p, i) => {
      const T = ps.model.types.find((x) => x.type === p.type);
      ps.layout.params[i] = Array.from({ length: T?.modes ?? 0 }, () => (zero ? 0 : Math.max(-3, Math.min(3, gauss()))));
    });
    hook.ensemble.parts.params = JSON.parse(JSON.stringify(ps.layout.params));
    synthesize(true);
  }

  function wire() {
    ui.ensParts.addEventListener('change', () => setEnabled(ui.ensParts.checked));
    ui.ensDemo.addEventListener('click', () => loadDemo());
    ui.ensPartsFiles.addEventListener('change', () => { attachLabelFiles([...ui.ensPartsFiles.files]); ui.ensPartsFiles.value = ''; });
    ui.ensPaint.addEventListener('change', () => (ui.ensPaint.checked ? startPainting() : stopPainting()));
    ui.ensPaintInput.addEventListener('change', () => { if (ui.ensPaint.checked) startPainting(); });
    ui.ensUndo.addEventListener('click', () => undo());
    ui.ensPartsShow.addEventListener('change', () => show(ui.ensPartsShow.value));
    ui.ensMeasureType.addEventListener('change', () => plotType());
    ui.ensPartsSample.addEventListener('click', () => sampleAll(false));
    ui.ensPartsZero.addEventListener('click', () => sampleAll(true));
    wirePainting();
  }

  return {
    wire, enabled, labelsForRun, showModel, attachLabelFiles, refreshPaintList, refreshStatus, renderList, stopPainting,
    reset() { ps.model = null; ps.assembly = null; ui.ensPartsResult.hidden = true; },
    showCurrent() { if (ps.model) show(ui.ensPartsShow.value); else if (ps.painting) startPainting(); },
  };
}
