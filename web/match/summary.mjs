// The Match tab's summary of a result. It leads in plain words for a person who dropped two
// meshes: what was matched, how sure the engine is (the evidence it has, not a probability),
// and what to do if the map looks wrong. The numbers behind it (QAP bounds, feature sets,
// components, trilateration, refinement, timings) sit in a "details" disclosure.
import { appendLine, fmt, pct } from './format.mjs';

// A map whose points come back, through the reverse map, within this fraction of the shape's
// size (√area) on average counts as consistent both ways. Correct maps of the benchmark pairs
// come back within ~0.001–0.005 after the refine stage; the threshold is a plain-language cut,
// not a calibrated probability.
const CONSISTENT = 0.01;
const CLEAR_ORIENTATION = 0.5;  // MatchOptions::orientation_threshold

function paragraph(parent, parts, testid) {
  const p = appendLine(parent, parts, 'p');
  if (testid) p.dataset.testid = testid;
  return p;
}

/** The chosen map's orientation score: its final map's if it was a finalist, else its verification map's. */
function chosenOrientation(r) {
  const f = r.finalOrientation?.[r.chosen];
  if (Number.isFinite(f)) return f;
  const v = r.orientation?.[r.chosen];
  return Number.isFinite(v) ? v : null;
}

/** The evidence, in words: [{ ok: boolean, text }]. */
export function matchEvidence(r) {
  const out = [];
  const rf = r.refinement;
  const cycle = rf && Number.isFinite(rf.errorProxyAfter) ? rf.errorProxyAfter : rf && Number.isFinite(rf.errorProxyBefore) ? rf.errorProxyBefore : null;
  if (cycle !== null) {
    out.push(cycle <= CONSISTENT
      ? { ok: true, text: `the two maps agree with each other (a point comes back within ${pct(cycle)} of the shape's size on average)` }
      : { ok: false, text: `the two maps disagree in places (a point comes back ${pct(cycle)} of the shape's size away on average): some parts may be mismatched` });
  }
  const o = chosenOrientation(r);
  if (o !== null) {
    out.push(o >= CLEAR_ORIENTATION ? { ok: true, text: 'it keeps the orientation (not a mirror image)' }
      : o <= -CLEAR_ORIENTATION ? { ok: false, text: 'it looks mirrored (left and right swapped)' }
        : { ok: false, text: 'its orientation is unclear (parts may be mirrored)' });
  }
  out.push(r.qap.certified ? { ok: true, text: 'the feature-point matching is certified optimal' }
    : { ok: false, text: 'the feature-point matching is not certified optimal (the search stopped at its limit)' });
  return out;
}

/**
 * Writes the summary of result r into `box` (replacing its content). names: { source, target };
 * wall: seconds the call took. Returns the details element (its lines for the numbers).
 */
export function renderSummary(box, r, { names, wall }) {
  box.replaceChildren();
  const lead = document.createElement('div');
  lead.className = 'verdict';
  lead.dataset.testid = 'match-verdict';
  box.append(lead);
  const n = r.solutions.length;
  const refined = r.refinement?.method === 'spectral-upsampling';
  paragraph(lead, [['Matched: ', true],
    [`every vertex of ${names.source} has ${refined ? 'a point' : 'a vertex'} on ${names.target}, and back `, false],
    [`(solution #${r.chosen + 1} of ${n})`, false]]);
  const ev = matchEvidence(r);
  const bad = ev.filter((e) => !e.ok);
  const level = bad.length === 0 ? 'sure' : bad.length === 1 && !/mirror|disagree/.test(bad[0].text) ? 'fairly sure' : 'unsure';
  paragraph(lead, [['How sure: ', true], [`${level} — `, false], [ev.map((e) => e.text).join('; ') + '.', false]], 'match-confidence')
    .dataset.level = level;
  paragraph(lead, [['If it looks wrong: ', true],
    ['parts swapped or mirrored (left ↔ right, front ↔ back) — pick another solution in the strip below; ', false],
    ['a part in the wrong place — click a point on the source, then its partner on the target, and press Re-run; ', false],
    ['the colours on the target show where each of its points comes from.', false]], 'match-advice');
  const details = document.createElement('details');
  details.dataset.testid = 'match-details';
  const s = document.createElement('summary');
  s.textContent = 'details';
  details.append(s);
  box.append(details);

  const line = (...parts) => appendLine(details, parts);
  const nf = r.sourceFeatures.length;
  line(['solution ', false], [`#${r.chosen + 1}`, true], [` of ${n} · ${nf} feature points`, false]);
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
  line(['engine ', false], [`${r.seconds.total.toFixed(2)} s`, true], [` · wall ${wall.toFixed(2)} s`, false]);
  return details;
}
