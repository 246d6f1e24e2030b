// The Shape tab's geodesics (thesis ch. 3): landmark distance fields, the distance field from a
// clicked vertex (heat or exact) and the landmark lower / upper bounds and their gap, coloured,
// with a readout of the hovered or pinned point. Part of the page shell (web/app.mjs): m is its context.
import { Viewer } from '../viewer.mjs';

export function createGeodesics(m) {
  const { ui, hook } = m;  // the shell's state (objects, never reassigned)
  // ------------------------------------------------------------------ geodesics (single view)
  function renderGeodesics() {
    const g = m.current?.geo;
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
    const g = m.current?.geo;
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
    const f = (x) => (x == null ? '–' : Number.isFinite(x) ? m.fmtNum(x, 4) : '∞');
    line([[g.pinned ? 'pinned ' : 'at ', false], [`v${q}`, true], [': distance ', false], [f(probe.distance), true]]);
    if (g.bounds) {
      line([['lower ', false], [f(probe.lower), true], [' · upper ', false], [f(probe.upper), true],
        [' · gap ', false], [f(probe.upper - probe.lower), true]]);
    } else {
      line([['compute landmarks for bounds', false]]);
    }
  }

  function updateSingleMarkers() {
    if (!m.viewer || hook.view !== 'single' || !m.current) return;
    const g = m.current.geo, geom = m.current.geometry;
    m.viewer.setMarkers(0, 'landmarks', g.landmarks ? Array.from(g.landmarks, (v) => m.vertexPosition(geom, v)) : null,
      m.LANDMARK_COLOR, 0.011);
    const geodesic = hook.colorMode === 'geodesic' && g.field;
    m.viewer.setMarkers(0, 'source', geodesic ? [m.vertexPosition(geom, g.source)] : null, m.SOURCE_COLOR, 0.022);
    m.viewer.setMarkers(0, 'probe', geodesic && g.probe != null ? [m.vertexPosition(geom, g.probe)] : null, m.PROBE_COLOR, 0.018);
  }

  function showEigenColors() {
    if (hook.colorMode === 'eigen') return;
    hook.colorMode = 'eigen';
    if (hook.view === 'single') {
      m.viewer?.setSlotMaterial(0, 'vertex');
      updateSingleMarkers();
    }
  }

  const maxFinite = (a) => {
    let m = 0;
    for (let i = 0; i < a.length; i++) if (a[i] > m && Number.isFinite(a[i])) m = a[i];
    return m;
  };

  function applyGeodesicColors() {
    const entry = m.current;
    const g = entry?.geo;
    if (!g || !g.field || !m.viewer || hook.view !== 'single') return;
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
    m.viewer.setSlotMaterial(0, 'field');
    m.viewer.colorsChanged(0);
    ui.geoLegendMid.textContent = m.fmtNum(scale / 2, 3);
    ui.geoLegendMax.textContent = m.fmtNum(scale, 3);
    updateSingleMarkers();
    renderReadout();
  }

  async function computeLandmarks() {
    const entry = m.current;
    if (!entry || !m.engine || m.geoBusy) return;
    let count = Number.parseInt(ui.geoCount.value, 10);
    if (!Number.isFinite(count) || count < 1) count = 1;
    count = Math.min(count, m.GEO_COUNT_MAX, entry.report.vertices);
    ui.geoCount.value = String(count);
    const method = ui.geoMethod.value;
    m.clearError();
    if (hook.view !== 'single') m.showSingleView(); // the landmarks are drawn on the shape
    m.geoBusy = true;
    hook.geodesic.state = 'computing';
    hook.geodesic.progress = [];
    m.updateState();
    m.setBar(ui.geoProgress, ui.geoProgressBar, ui.geoProgressLabel, 0, `${method} landmark fields 0/${count}`);
    try {
      const r = await m.engine.landmarks(entry.id, {
        count, method, laplacian: hook.laplacian,
        onProgress: (f) => {
          hook.geodesic.progress.push(f);
          m.setBar(ui.geoProgress, ui.geoProgressBar, ui.geoProgressLabel, f,
            `${method} landmark fields ${Math.round(f * count)}/${count}`);
        },
      });
      const g = entry.geo;
      g.landmarks = r.landmarks;
      g.landmarkMethod = r.method;
      g.landmarkSeconds = r.seconds + r.setupSeconds;
      g.bounds = null;
      if (g.field) g.bounds = await m.engine.bounds(entry.id, { from: g.source });
      hook.geodesic.state = 'ready';
      if (m.current === entry) {
        renderGeodesics();
        updateSingleMarkers();
        if (hook.colorMode === 'geodesic') applyGeodesicColors();
      }
    } catch (e) {
      hook.geodesic.state = 'error';
      m.showError(e, `landmarks on ${entry.name}`);
    } finally {
      m.geoBusy = false;
      m.hideBar(ui.geoProgress, ui.geoProgressBar);
      m.updateState();
    }
  }

  async function selectSource(entry, v) {
    const g = entry.geo;
    const token = ++g.token;
    const method = ui.geoMethod.value;
    m.fieldsPending++;
    hook.geodesic.state = 'computing';
    m.updateState();
    try {
      const d = await m.engine.distance(entry.id, { source: v, method, laplacian: hook.laplacian });
      const b = g.landmarks ? await m.engine.bounds(entry.id, { from: v }) : null;
      if (token !== g.token) return;
      g.source = v;
      g.method = method;
      g.field = d.distances;
      g.fieldSeconds = d.seconds;
      g.bounds = b;
      g.probe = null;
      g.pinned = false;
      hook.geodesic.state = 'ready';
      if (m.current === entry && hook.view === 'single') {
        renderGeodesics();
        applyGeodesicColors();
      }
    } catch (e) {
      if (token !== g.token) return;
      hook.geodesic.state = 'error';
      m.showError(e, `distances on ${entry.name}`);
    } finally {
      m.fieldsPending--;
      m.updateState();
    }
  }

  function onSinglePick(hit, ev) {
    if (!m.current || !m.engine) return;
    const g = m.current.geo;
    if (ev?.shiftKey && g.field && hook.colorMode === 'geodesic') {
      // Pin (or unpin, on the background) the second point.
      g.pinned = Boolean(hit);
      g.probe = hit ? hit.vertex : null;
      renderReadout();
      updateSingleMarkers();
      return;
    }
    if (!hit) return;
    m.clearError();
    selectSource(m.current, hit.vertex);
  }

  function wireGeodesics() {
    ui.geoLandmarks.addEventListener('click', () => computeLandmarks());
    ui.geoMode.addEventListener('change', () => {
      hook.geodesic.mode = ui.geoMode.value;
      if (m.current?.geo.field) applyGeodesicColors();
    });
    ui.geoMethod.addEventListener('change', () => {
      // Show the current source's field by the newly chosen method.
      if (m.current?.geo.field && hook.colorMode === 'geodesic') selectSource(m.current, m.current.geo.source);
    });
  }

  return { renderGeodesics, renderReadout, updateSingleMarkers, showEigenColors, applyGeodesicColors, computeLandmarks, selectSource, onSinglePick, wireGeodesics };
}
