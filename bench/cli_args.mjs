// meshmatch — tiny argument helpers shared by the Node benchmark scripts.
import path from 'node:path';
import { fileURLToPath } from 'node:url';

// The repository root (bench/..).
export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');

// Consumes options from a copy of argv: opt('--k', '100') takes '--k VALUE', flag('--quick')
// takes a bare flag; `args` holds what is left (positional arguments).
export function argParser(argv = process.argv.slice(2)) {
  const args = [...argv];
  const opt = (name, dflt) => {
    const i = args.indexOf(name);
    if (i < 0) return dflt;
    const v = args[i + 1];
    args.splice(i, 2);
    return v;
  };
  const flag = (name) => {
    const i = args.indexOf(name);
    if (i < 0) return false;
    args.splice(i, 1);
    return true;
  };
  return { args, opt, flag };
}
