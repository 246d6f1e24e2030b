// Synthetic part assemblies (thesis §4.4): the page's demo collection for the part-based
// ensemble, and the JS twin of tests/core/ensemble/part_shapes.h used by the tests. Generated,
// so free to redistribute.

// A part assembly: a surface of revolution
// about z of typed parts — 0 body (tube, radius rb, length Lb), 1 arm on top (tapers to 0.5 over
// its first fifth, length La, hemispherical end), and at the bottom 2 leg (like the arm, length
// Ll) or 3 cap (a hemisphere of radius rb). Returns the OFF text and the .parts text (one label
// per face line). A small bump at θ = 0 on the body breaks the rotational symmetry.
export function partAssembly({ rb = 1, Lb = 2.5, La = 2, Ll = 1.5, leg = true } = {}, sectors = 20, ringsPerUnit = 5, phase = 0) {
  const armR = 0.5;
  const point = (type, th, t) => {
    const ring = (r, z) => [r * Math.cos(th), r * Math.sin(th), z];
    const limb = (L, z0, dir) => {
      if (t <= 0.8) {
        const s = t / 0.8;
        const r = s < 0.2 ? rb + (armR - rb) * (s / 0.2) : armR;
        return ring(r, z0 + dir * L * s);
      }
      const phi = ((t - 0.8) / 0.2) * (Math.PI / 2);
      return ring(armR * Math.cos(phi), z0 + dir * (L + armR * Math.sin(phi)));
    };
    if (type === 0) return ring(rb * (1 + 0.15 * Math.exp(-4 * (1 - Math.cos(th))) * Math.sin(Math.PI * t)), Lb * t);
    if (type === 1) return limb(La, Lb, 1);
    if (type === 2) return limb(Ll, 0, -1);
    const phi = (t * Math.PI) / 2;
    return ring(rb * Math.cos(phi), -rb * Math.sin(phi));
  };
  const rings = [];
  const bottom = leg ? 2 : 3;
  const nb = Math.max(4, Math.round((leg ? Ll + armR : (rb * Math.PI) / 2) * ringsPerUnit));
  for (let k = nb; k >= 1; --k) rings.push([bottom, k / nb]);
  const nbody = Math.max(3, Math.round(Lb * ringsPerUnit));
  for (let k = 0; k <= nbody; ++k) rings.push([0, k / nbody]);
  const na = Math.max(4, Math.round((La + armR) * ringsPerUnit));
  for (let k = 1; k <= na; ++k) rings.push([1, k / na]);
  const V = [], F = [], L = [], start = [];
  rings.forEach(([type, t], r) => {
    start.push(V.length);
    if (r === 0 || r === rings.length - 1) V.push(point(type, 0, 1));
    else for (let s = 0; s < sectors; ++s) V.push(point(type, phase + (2 * Math.PI * s) / sectors, t));
  });
  const bandType = (r) => (rings[r][0] === rings[r + 1][0] ? rings[r][0] : rings[r][0] === 0 ? rings[r + 1][0] : rings[r][0]);
  for (let r = 0; r + 1 < rings.length; ++r) {
    const ty = bandType(r);
    for (let s = 0; s < sectors; ++s) {
      const s1 = (s + 1) % sectors;
      if (r === 0) F.push([start[0], start[1] + s1, start[1] + s]), L.push(ty);
      else if (r + 2 === rings.length) F.push([start[r] + s, start[r] + s1, start[r + 1]]), L.push(ty);
      else {
        const a = start[r] + s, b = start[r] + s1, c = start[r + 1] + s, d = start[r + 1] + s1;
        F.push([a, b, d], [a, d, c]);
        L.push(ty, ty);
      }
    }
  }
  const off = `OFF\n${V.length} ${F.length} 0\n${V.map((p) => p.map((x) => x.toFixed(6)).join(' ')).join('\n')}\n${F.map((f) => `3 ${f.join(' ')}`).join('\n')}\n`;
  return { off, parts: L.join('\n') + '\n', labels: L };
}

// The demo collection: six assemblies, three with a leg at the bottom and three with a cap,
// random-looking but fixed parameters, each meshed its own way. [{ name, off, parts, labels }]
export function demoAssemblies() {
  const P = [
    { rb: 1.0, Lb: 2.5, La: 2.0, Ll: 1.5, leg: true }, { rb: 0.9, Lb: 2.2, La: 2.6, Ll: 1.2, leg: true },
    { rb: 1.1, Lb: 2.8, La: 1.7, Ll: 1.8, leg: true }, { rb: 1.0, Lb: 2.4, La: 2.3, leg: false },
    { rb: 0.85, Lb: 2.6, La: 2.0, leg: false }, { rb: 1.15, Lb: 2.1, La: 2.8, leg: false },
  ];
  return P.map((p, i) => ({ name: `assembly${i}.off`, ...partAssembly(p, 20 + 2 * (i % 3), 5 + (i % 2), 0.13 * i) }));
}
