// The Match tab's hypotheses strip: the k best QAP solutions (and symmetric flips) as buttons
// with their scores, the chosen one pressed; clicking one re-runs from the PMF stage with it;
// and the QAP bound curve of the match. Part of createMatchUi (web/match.mjs): m is its context.
import { fmt, isPairSwap, pct } from './format.mjs';
import { drawBoundsPlot } from '../plot.mjs';

export function createHypotheses(m) {
  const { ui, st, hook } = m;  // the shell's state (objects, never reassigned)
  // ---------------------------------------------------------------- the result: summary, strip, plot, exports
  // A hypothesis's verification score, or null (not verified: its QAP cost is too far above the cheapest).
  const score = (a, i) => (a && Number.isFinite(a[i]) ? a[i] : null);

  function solutionInfo(r) {
    const best = r.solutions[0]?.permutation;
    return r.solutions.map((s, i) => {
      let differs = 0;
      for (let j = 0; j < s.permutation.length; j++) if (s.permutation[j] !== best[j]) differs++;
      return {
        index: i, cost: s.cost, differs, flip: i > 0 && isPairSwap(s.permutation, best), permutation: Array.from(s.permutation),
        flippedFrom: s.flippedFrom ?? -1, orientation: score(r.orientation, i), distortion: score(r.distortion, i), curvature: score(r.curvature, i),
        finalDistortion: score(r.finalDistortion, i), finalCurvature: score(r.finalCurvature, i), finalCurvatureBack: score(r.finalCurvatureBack, i),
        finalCycle: score(r.finalCycle, i), finalOrientation: score(r.finalOrientation, i),
        earlyCycle: score(r.earlyCycle, i), earlyOrientation: score(r.earlyOrientation, i),
      };
    });
  }

  function pairsOf(flat) {
    const out = [];
    for (let i = 0; i + 1 < flat.length; i += 2) out.push([flat[i], flat[i + 1]]);
    return out;
  }

  function renderSolutions(r) {
    ui.solutions.replaceChildren();
    if (!r) {
      const d = document.createElement('div');
      d.className = 'solutions-empty';
      d.textContent = st.running ? 'matching… the k best QAP solutions appear here' : 'the k best QAP solutions appear here after a match';
      ui.solutions.append(d);
      return;
    }
    const head = document.createElement('div');
    head.className = 'solutions-head';
    const flips = r.solutions.filter((s) => (s.flippedFrom ?? -1) >= 0).length;
    head.textContent = `${r.solutions.length - flips} best QAP solutions${flips ? ` + ${flips} symmetric flip${flips === 1 ? '' : 's'}` : ''}`;
    ui.solutions.append(head);
    const best = r.solutions[0]?.cost ?? 0;
    for (const s of solutionInfo(r)) {
      const b = document.createElement('button');
      b.type = 'button';
      b.className = 'solution';
      b.dataset.testid = `solution-${s.index}`;
      b.setAttribute('aria-pressed', String(s.index === r.chosen));
      b.disabled = m.busy();
      const scores = [s.distortion !== null ? `distortion ${fmt(s.distortion)}` : '', s.curvature !== null ? `curvature agreement ${fmt(s.curvature)}` : '',
        s.orientation !== null ? `orientation ${fmt(s.orientation)}` : '',
        s.finalCycle !== null ? `finalist: final map cycle error ${fmt(s.finalCycle)}, orientation ${fmt(s.finalOrientation)}, distortion ${fmt(s.finalDistortion)}, curvature agreement ${fmt(s.finalCurvature)} / ${fmt(s.finalCurvatureBack)} (both ways)`
          : s.earlyCycle !== null ? `finalist stopped after its alignment (could not win): cycle error ${fmt(s.earlyCycle)}, orientation ${fmt(s.earlyOrientation)}` : ''].filter(Boolean).join(', ') ||
        (r.distortion?.length ? 'not verified: QAP cost more than twice the cheapest' : '');
      b.title = (s.index === r.chosen ? 'the map shown uses this solution' : 'use this solution (re-runs PMF and the alignment)') + (scores ? ` — ${scores}` : '');
      const top = document.createElement('div');
      top.className = 'sol-top';
      const rank = document.createElement('span');
      rank.className = 'rank';
      rank.textContent = `#${s.index + 1}`;
      const cost = document.createElement('span');
      cost.className = 'cost';
      cost.textContent = `cost ${fmt(s.cost)}`;
      top.append(rank, cost);
      if (s.index === 0 && r.qap.certified) {
        const badge = document.createElement('span');
        badge.className = 'certified';
        badge.dataset.testid = 'certified-badge';
        badge.textContent = '✓ certified';
        badge.title = `lower bound ${fmt(r.qap.lowerBound)} = cost: proven optimal`;
        top.append(badge);
      }
      const bottom = document.createElement('div');
      bottom.className = 'sol-bottom';
      const mirror = s.orientation !== null && s.orientation <= -0.5 ? ' · mirror image?' : '';
      bottom.textContent = s.flippedFrom >= 0 ? `#${s.flippedFrom + 1} flipped by the source's symmetry${mirror}`
        : s.index === 0 ? `best${mirror}`
          : `+${pct(best ? (s.cost - best) / Math.abs(best) : 0)} · ${s.differs} feature${s.differs === 1 ? '' : 's'} differ${s.differs === 1 ? 's' : ''}${s.flip ? ' · symmetric flip?' : ''}${mirror}`;
      b.append(top, bottom);
      b.addEventListener('click', () => { if (s.index !== r.chosen || hook.match.dirty) m.rematch(s.index); });
      ui.solutions.append(b);
    }
  }

  function renderPlot(r) {
    const h = r?.qap?.history;
    if (h && h.lower?.length) {
      drawBoundsPlot(ui.plot, h, { caption: `${r.sourceFeatures.length} points` });
    } else if (r) {
      // no iteration history reported: the final bounds only
      drawBoundsPlot(ui.plot, { lower: [r.qap.lowerBound], upper: [r.qap.upperBound] }, { caption: 'final bounds' });
    } else {
      drawBoundsPlot(ui.plot, null);
    }
  }

  return { score, solutionInfo, pairsOf, renderSolutions, renderPlot };
}
