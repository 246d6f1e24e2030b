// The Match tab's overlay: lines between the two views from each source marker to its target
// partner (SVG over both canvases), hidden where a marker is occluded by its own mesh.
// Part of createMatchUi (web/match.mjs): m is its context.
import { COLORS, NS, hex, vertexPosition } from './format.mjs';

export function createOverlay(m) {
  const { ui, st, hook } = m;  // the shell's state (objects, never reassigned)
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
    if (!m.viewerS || !m.viewerT || !m.isActive()) return;
    const pts = [];
    for (const c of m.correspondences()) pts.push(['source', c.source], ['target', c.target]);
    for (const [s, t] of m.qapPoints() ?? []) pts.push(['source', s], ['target', t]);
    if (st.pending != null) pts.push(['source', st.pending]);
    for (const [side, v] of pts) {
      const k = `${side}:${v}`;
      if (st.occlusion.has(k)) continue;
      const entry = side === 'source' ? st.source : st.target;
      if (!entry) continue;
      st.occlusion.set(k, m.viewerOf(side).occluded(0, vertexPosition(entry.geometry, v)));
    }
  }

  function drawOverlay() {
    const svg = ui.overlay;
    svg.replaceChildren();
    hook.match.overlay = { lines: 0, markers: 0 };
    if (!m.viewerS || !m.viewerT || !st.source || !st.target || !m.isActive()) return;
    const box = svg.getBoundingClientRect();
    if (box.width < 2 || box.height < 2) return;
    svg.setAttribute('viewBox', `0 0 ${box.width} ${box.height}`);
    const rectS = ui.paneS.getBoundingClientRect(), rectT = ui.paneT.getBoundingClientRect();
    const local = (side, v) => {
      const entry = side === 'source' ? st.source : st.target;
      const p = m.viewerOf(side).project(0, vertexPosition(entry.geometry, v));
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
    const list = m.correspondences();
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
        g.addEventListener('mouseenter', () => m.setHover(c.number));
        g.addEventListener('mouseleave', () => m.setHover(null));
        g.addEventListener('pointerdown', (ev) => ev.stopPropagation());
        g.addEventListener('click', (ev) => { ev.stopPropagation(); m.selectCorr(c.number === st.selectedCorr ? null : c.number); });
      }
    }
    // shape-QAP points (QAP panel): diamonds Q1, Q2, … with the partner's number
    const q = m.qapPoints();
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

  return { scheduleOverlay, scheduleOcclusion, computeOcclusion, drawOverlay };
}
