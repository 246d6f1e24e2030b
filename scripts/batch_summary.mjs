// Writes the summary.csv of scripts/batch_match.sh to stdout: one row per pair, from
// OUTDIR/status/KEY.tsv (exit, seconds), OUTDIR/reports/KEY.json and the last line of
// OUTDIR/logs/KEY.log. A pair without a status file is 'pending' (not run yet, or killed).
//   node scripts/batch_summary.mjs OUTDIR KEYS.tsv   (KEYS.tsv: 'key source target' per line)
import { existsSync, readFileSync } from 'node:fs';
import { join } from 'node:path';

const [out, keysFile] = process.argv.slice(2);
const columns = ['pair', 'source', 'target', 'status', 'exit', 'kind', 'seconds', 'qap_gap', 'certified_optimal',
  'chosen_hypothesis', 'feature_set', 'source_vertices', 'target_vertices', 'error_proxy_after', 'message'];
const csv = (v) => {
  if (v === undefined || v === null) return '';
  const s = String(v);
  return /[",\n\r]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
};
const rows = [columns.join(',')];
for (const line of readFileSync(keysFile, 'utf8').split('\n')) {
  if (!line) continue;
  const [key, source, target] = line.split('\t');
  const r = { pair: key, source, target, status: 'pending' };
  const st = join(out, 'status', `${key}.tsv`);
  if (existsSync(st)) {
    const [code, secs] = readFileSync(st, 'utf8').trim().split('\t');
    r.exit = Number(code);
    r.seconds = secs;
    r.status = r.exit === 0 ? 'ok' : 'failed';
    const rep = join(out, 'reports', `${key}.json`);
    if (r.exit === 0 && existsSync(rep)) {
      const j = JSON.parse(readFileSync(rep, 'utf8'));
      r.qap_gap = j.qap?.gap;
      r.certified_optimal = j.qap?.certified_optimal;
      r.chosen_hypothesis = j.qap?.chosen;
      r.feature_set = j.feature_set;
      r.source_vertices = j.source_vertices;
      r.target_vertices = j.target_vertices;
      r.error_proxy_after = j.refinement?.error_proxy_after;
    }
    const log = join(out, 'logs', `${key}.log`);
    if (r.exit !== 0 && existsSync(log)) {
      const last = readFileSync(log, 'utf8').trim().split('\n').pop() ?? '';
      try {
        const e = JSON.parse(last);
        r.kind = e.kind;
        r.message = e.error;
      } catch {
        r.message = last;
      }
    }
  }
  rows.push(columns.map((c) => csv(r[c])).join(','));
}
process.stdout.write(rows.join('\n') + '\n');
