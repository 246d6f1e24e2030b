// Shared by the CLI, Node and browser tests: point clouds with normals, as a scanner gives them.

/** Area-weighted vertex normals (not normalized) of flat positions P (3n) and triangles F (3m). */
export function vertexNormals(P, F) {
  const N = new Float64Array(P.length);
  for (let f = 0; f < F.length; f += 3) {
    const [i, j, k] = [F[f], F[f + 1], F[f + 2]];
    const u = [0, 1, 2].map((c) => P[3 * j + c] - P[3 * i + c]), w = [0, 1, 2].map((c) => P[3 * k + c] - P[3 * i + c]);
    const cr = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
    for (const v of [i, j, k]) for (let c = 0; c < 3; ++c) N[3 * v + c] += cr[c];
  }
  return N;
}

/** .xyz text: "x y z" per point, or "x y z nx ny nz" when normals N are given. */
export function xyzText(P, N) {
  let text = '';
  for (let i = 0; i < P.length / 3; ++i) {
    text += `${P[3 * i]} ${P[3 * i + 1]} ${P[3 * i + 2]}`;
    text += N ? ` ${N[3 * i]} ${N[3 * i + 1]} ${N[3 * i + 2]}\n` : '\n';
  }
  return text;
}
