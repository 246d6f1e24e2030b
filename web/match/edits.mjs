// The Match tab's correspondences and their edits: the numbered sparse pairs (list and markers),
// picking a source then a target vertex to add one, removing, selecting and hovering them.
// Part of createMatchUi (web/match.mjs): m is its context.
import { COLORS, hex, vertexPosition } from './format.mjs';

export function createEdits(m) {
  const { ui, st, hook } = m;  // the shell's state (objects, never reassigned)
  // ---------------------------------------------------------------- correspondences
  /** The sparse correspondences shown: the chosen solution's pairs, minus removed, plus added. */
  function correspondences() {
    const r = m.currentResult();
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
    hook.match.dirty = Boolean(m.currentResult()) && editsSig() !== st.appliedSig;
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
      rm.disabled = m.busy();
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
    if (!m.viewerS || !m.viewerT) return;
    const colors = list.map((c) => COLORS[(c.number - 1) % COLORS.length]);
    if (st.source && st.geomS) {
      const g = st.source.geometry;
      m.viewerS.setMarkers(0, 'corr', list.map((c) => vertexPosition(g, c.source)), colors, 0.017);
      m.viewerS.setMarkers(0, 'pending', st.pending != null ? [vertexPosition(g, st.pending)] : null, 0xffffff, 0.026);
    }
    if (st.target && st.geomT) {
      const g = st.target.geometry;
      m.viewerT.setMarkers(0, 'corr', list.map((c) => vertexPosition(g, c.target)), colors, 0.017);
    }
    const q = m.qapPoints();
    if (st.source && st.geomS) m.viewerS.setMarkers(0, 'qap', q ? q.map(([s]) => vertexPosition(st.source.geometry, s)) : null, 0xffffff, 0.012);
    if (st.target && st.geomT) m.viewerT.setMarkers(0, 'qap', q ? q.map(([, t]) => vertexPosition(st.target.geometry, t)) : null, 0xffffff, 0.012);
    m.scheduleOcclusion();
    m.scheduleOverlay();
  }

  function selectCorr(number) {
    st.selectedCorr = number;
    renderCorrespondences();
    m.scheduleOverlay();
  }
  function setHover(number) {
    if (st.hoverCorr === number) return;
    st.hoverCorr = number;
    for (const li of ui.corrList.children) li.classList.toggle('hover', Number(li.dataset.number) === number);
    hook.match.hoverCorr = number;
    m.scheduleOverlay();
  }

  function removeCorr(number) {
    if (m.busy()) return;
    const c = correspondences().find((x) => x.number === number);
    if (!c) return;
    if (c.origin === 'user') st.added.delete(c.source);
    else st.removed.add(c.source);
    if (st.selectedCorr === number) st.selectedCorr = null;
    if (st.hoverCorr === number) st.hoverCorr = null;
    renderMarkers();
    m.updateUi();
  }

  function onPick(side, hit) {
    m.select(side);
    if (!hit || m.busy() || !st.source || !st.target) return;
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
    m.updateUi();
  }

  return { correspondences, editsSig, editArgs, renderCorrespondences, renderMarkers, selectCorr, setHover, removeCorr, onPick };
}
