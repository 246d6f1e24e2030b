// meshmatch — points sampled uniformly (by area) on a triangle mesh: a synthetic "scan" of a
// mesh, for testing and benchmarking the point-cloud path of the matcher against the mesh's
// ground truth.
#pragma once

#include <cstdint>
#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct SurfaceSamples {
  Vertices points;             // count × 3
  std::vector<int> face;       // per point: the triangle it lies in
  std::vector<int> nearest;    // per point: the corner of that triangle with the largest barycentric weight
  Vertices normals;            // per point: the unit normal of that triangle (its winding), as a scanner would give
};

// `count` independent uniform samples (face by area, then uniform barycentric coordinates),
// deterministic in `seed` (the same on every platform: a 64-bit LCG, no <random> engines).
// Throws Error(InvalidMesh) for a mesh without area, Error(Usage) for count < 1.
SurfaceSamples sample_surface(const Mesh& mesh, int count, std::uint64_t seed = 1);

// For each of the mesh's `vertices`, the sample nearest to it in space (a kd-tree query):
// how ground truth given on mesh vertices carries over to the samples.
std::vector<int> nearest_samples(const SurfaceSamples& samples, const Mesh& mesh, const std::vector<int>& vertices);

}  // namespace meshmatch
