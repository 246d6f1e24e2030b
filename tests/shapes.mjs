// Test shapes shared by the node and browser suites (plain ESM, no engine).

// A torus with axes (a, b, c) scaling, and a bump so that it has no symmetry to confuse the matcher.
export function shapeOff(nu, nv, a, b, c) {
  const V = [], F = [];
  for (let i = 0; i < nu; ++i)
    for (let j = 0; j < nv; ++j) {
      const u = (2 * Math.PI * i) / nu, v = (2 * Math.PI * j) / nv;
      const bump = 0.35 * Math.exp(-((u - 1) ** 2) * 3);
      const r = 0.35 + 0.1 * Math.cos(u) + bump * 0.3;
      V.push([a * (1 + r * Math.cos(v)) * Math.cos(u), b * (1 + r * Math.cos(v)) * Math.sin(u), c * (r * Math.sin(v) + 0.2 * Math.cos(u))]);
    }
  const id = (i, j) => ((i + nu) % nu) * nv + ((j + nv) % nv);
  for (let i = 0; i < nu; ++i)
    for (let j = 0; j < nv; ++j) {
      F.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
      F.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
    }
  return `OFF\n${V.length} ${F.length} 0\n${V.map((p) => p.map((x) => x.toFixed(6)).join(' ')).join('\n')}\n${F.map((f) => `3 ${f.join(' ')}`).join('\n')}\n`;
}


// The part assemblies of the part-based shape space tests (the page's demo collection).
export { partAssembly, demoAssemblies } from '../web/app/part_demo.mjs';
