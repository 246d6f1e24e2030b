// The QAP solver panel: a QAPLIB .dat or the shape QAP of the two meshes, solved with the chosen
// relaxation, its bounds drawn live, the result and the shape QAP's pairs on the meshes.
// Part of createMatchUi (web/match.mjs): m is its context.
import { appendLine, fmt, pct } from './format.mjs';
import { drawBoundsPlot } from '../plot.mjs';

export function createQapPanel(m) {
  const { ui, st, hook, qs } = m;  // the shell's state (objects, never reassigned)
  // ---------------------------------------------------------------- QAP panel (issue 4 item 7)
  function qapPoints() {
    if (!ui.qapShow.checked || qs.kind !== 'shape' || !qs.result || qs.pointsFor !== m.pairKey()) return null;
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
    const eng = m.engine();
    if (!eng || qs.running) return;
    if (typeof eng.qap !== 'function') {
      m.ctx.showError({ kind: 'unsupported', message: 'this engine build has no QAP solver (rebuild dist/meshmatch)' }, 'QAP');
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
    m.ctx.clearError();
    m.updateUi();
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
    const key = m.pairKey();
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
      if (kind === 'shape') m.renderMarkers();
    } catch (e) {
      if (token !== qs.token) return;
      if (e?.kind === 'cancelled') {
        hook.qap.state = 'cancelled';
        ui.qapLive.textContent = 'cancelled';
      } else {
        hook.qap.state = 'error';
        ui.qapLive.textContent = 'failed';
        m.ctx.showError(e, kind === 'dat' ? `QAP ${qs.datName}` : 'shape QAP');
      }
    } finally {
      if (token === qs.token) { qs.running = false; qs.abort = null; }
      m.updateUi();
    }
  }

  function renderQapResult(r, kind) {
    const el = ui.qapResult;
    el.replaceChildren();
    const line = (...parts) => appendLine(el, parts);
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
      m.ctx.showError({ kind: 'io', message: `cannot read ${file.name}: ${e?.message ?? e}` }, 'QAP');
    }
    m.updateUi();
  }

  return { qapPoints, qapOptions, scheduleQapDraw, runQap, renderQapResult, openDat };
}
