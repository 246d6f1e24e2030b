// The Match tab's exports: the dense map as CSV, the whole result as JSON and a report (blob
// URLs on the export links). Part of createMatchUi (web/match.mjs): m is its context.
import { baseName } from './format.mjs';

export function createExports(m) {
  const { ui, st, hook } = m;  // the shell's state (objects, never reassigned)
  function report(r) {
    const src = st.source, tgt = st.target;
    return {
      format: 'meshmatch match report',
      source: { name: src.name, vertices: src.report.vertices, faces: src.report.faces },
      target: { name: tgt.name, vertices: tgt.report.vertices, faces: tgt.report.faces },
      engine: { threaded: Boolean(m.engine()?.threaded) },
      stages: { ...r.seconds },
      firstRunStages: st.firstSeconds ? { ...st.firstSeconds } : null,
      wallSeconds: st.wall,
      qap: {
        featurePoints: r.sourceFeatures.length,
        lowerBound: r.qap.lowerBound, upperBound: r.qap.upperBound, gap: r.qap.gap, certified: r.qap.certified,
        nodes: r.qap.nodes, searchSeconds: r.qap.searchSeconds,
        solutions: r.solutions.map((s, i) => ({
          cost: s.cost, permutation: Array.from(s.permutation), flippedFrom: s.flippedFrom ?? -1,
          distortion: m.score(r.distortion, i), orientation: m.score(r.orientation, i), curvature: m.score(r.curvature, i),
          finalDistortion: m.score(r.finalDistortion, i), finalCurvature: m.score(r.finalCurvature, i), finalCurvatureBack: m.score(r.finalCurvatureBack, i),
          finalCycle: m.score(r.finalCycle, i), finalOrientation: m.score(r.finalOrientation, i),
          earlyCycle: m.score(r.earlyCycle, i), earlyOrientation: m.score(r.earlyOrientation, i),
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
      sparse: m.pairsOf(r.sparse), report: rep });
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

  return { report, renderExports };
}
