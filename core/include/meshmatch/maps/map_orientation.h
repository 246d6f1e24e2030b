// meshmatch — does a point-to-point map preserve or reverse orientation?
//
// Intrinsic measures (geodesic distortion, the QAP cost of ch. 6, the Green's embedding of
// ch. 5) cannot tell a bilaterally symmetric shape's mirror map from the true one: both are
// isometries. The sign of the map's Jacobian can. For a set of source vertices a, the map is
// fitted by least squares, on a small geodesic disk around a, as a linear map between the
// tangent plane at a and the tangent plane at the image of the disk; the sign of its
// determinant is one vote. The disk scale makes the vote robust to the per-vertex jitter of a
// nearest-neighbour dense map, which defeats a per-triangle test.
#pragma once

#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct MapOrientationOptions {
  int samples = 300;      // source vertices voting (evenly spaced over the vertex ids)
  double radius = 0.08;   // disk radius, in units of √(source area) (edge-path distance)
  int min_disk = 6;       // disks with fewer vertices or distinct images do not vote
  // A disk whose image is spread over more than max_stretch × (or less than 1/max_stretch ×)
  // the disk's own extent (RMS about the centroid) is torn or collapsed by the map there and
  // does not vote.
  double max_stretch = 3.0;
  // A disk (or image) that is not nearly flat — |Σ n| / Σ |n| of its area-weighted vertex
  // normals below min_flatness — wraps around a thin part (a tail, a finger), where no tangent
  // plane represents it, and does not vote.
  double min_flatness = 0.7;
};

struct MapOrientationResult {
  // (preserving − reversing) / votes, in [−1, 1]: +1 for an orientation-preserving map, −1 for
  // a reflection; 0 if nothing voted (point clouds: no faces, so no normals).
  double score = 0;
  int preserving = 0, reversing = 0;
  int skipped = 0;  // samples whose disk was too small, torn or collapsed
  // ±1: the signs of the two meshes' enclosed volumes multiplied. The score is relative to
  // each mesh's winding, so an inward-wound mesh gives the same score.
  int winding = 1;
};

// source_to_target: |V_source| entries, each a target vertex.
// Throws Error(Usage) if the map has the wrong size or an out-of-range entry.
MapOrientationResult map_orientation(const Mesh& source, const Mesh& target, const std::vector<int>& source_to_target,
                                     const MapOrientationOptions& options = {});

// The same score for many maps between one pair of meshes: what depends on the meshes alone
// (the windings, the area-weighted vertex normals, the source's edge graph and disk radius) is
// computed once at construction; score() then costs the disks and a few scratch arrays. The
// meshes are held by reference: they must outlive the scorer. score() is const and may be
// called from several threads at once; it gives map_orientation's result bit for bit.
class MapOrientationScorer {
 public:
  MapOrientationScorer(const Mesh& source, const Mesh& target, const MapOrientationOptions& options = {});
  MapOrientationResult score(const std::vector<int>& source_to_target) const;

 private:
  const Mesh& S_;
  const Mesh& T_;
  MapOrientationOptions options_;
  int winding_ = 1;
  double radius_ = 0;
  Eigen::MatrixXd NS_, NT_;  // area-weighted vertex normals (unnormalized)
  std::vector<int> adj_begin_, adj_;  // the source's edge graph (CSR: each vertex's neighbours in face order)
};

// The sign of the enclosed volume Σ a·(b×c)/6: −1 for an inward-wound closed mesh, +1 otherwise
// (open meshes with almost no enclosed volume count as +1).
int mesh_winding(const Mesh& mesh);

}  // namespace meshmatch
