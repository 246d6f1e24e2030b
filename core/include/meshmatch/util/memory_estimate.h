#pragma once
// Estimated peak heap bytes of the heavy operations, so a front end with a hard memory ceiling
// (the WebAssembly heap: 4 GB) can refuse work that would exceed it before allocating any of it
// (issue 34), instead of failing half-way with an out-of-memory abort.
//
// Calibrated natively (64-bit; wasm32's pointers are half as wide, so these over-estimate there)
// from the peak RSS of `meshmatch match` with default options, 24 Dec 2026 (bench/README
// "Memory"): 52 MB for the 3.4k + 3.4k default pair, 73 MB FAUST 5k + 5k, 181 MB SCAPE
// 12.5k + 12.5k, 438 MB TOSCA cat0 + cat1 28k + 28k, i.e. 7.2–7.8 KB per matched vertex of the
// pair; estimates take 10 KB. Meshes above MatchOptions::max_vertices are matched as simplified
// copies, so their working set is that of max_vertices plus what is kept per input vertex
// (the mesh, its simplification and the upsampled maps: 1 KB per input vertex taken here).
#include <cstddef>

namespace meshmatch {

// The automatic matcher on meshes of `source_vertices` and `target_vertices` vertices, with
// MatchOptions::max_vertices = `max_vertices` (0: never simplify).
std::size_t estimate_match_bytes(long long source_vertices, long long target_vertices, int max_vertices);

// mesh_spectrum with k eigenpairs on `vertices` vertices: the Lanczos basis (2k + 1 vectors, see
// SpectrumOptions::basis_factor), the eigenvectors and the sparse Cholesky factor (~2 KB per
// vertex, measured with the intrinsic Laplacian's fill-in).
std::size_t estimate_spectrum_bytes(long long vertices, int k);

// `count` geodesic distance fields (landmarks) on `vertices` vertices: the fields (8 bytes per
// vertex each, kept) plus the heat method's two factorizations (~3 KB per vertex).
std::size_t estimate_fields_bytes(long long vertices, int count);

// Parsing a mesh file of `file_bytes` bytes: the parsed mesh, welding and the report never take
// more than 4 bytes per file byte (a binary PLY/GLB: 12 bytes per vertex in the file, 24 parsed,
// plus as much for the weld's sort), plus 1 MB.
std::size_t estimate_load_bytes(std::size_t file_bytes);

}  // namespace meshmatch
