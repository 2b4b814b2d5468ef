// Discrete curvature on welded positions (Meyer, Desbrun, Schroeder, Barr 2003, "Discrete
// differential-geometry operators for triangulated 2-manifolds").
#pragma once

#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/mesh/topology.h"

namespace texsal {

struct Curvature {
  /// Per welded vertex (topology.weld ids). Gaussian: angle defect (2 pi - sum of angles; pi - sum
  /// on boundary vertices, those on a boundary edge) over the mixed Voronoi area. Mean: half the
  /// cotangent-Laplacian mean-curvature normal K = (1/2A) sum_j (cot a + cot b)(x_i - x_j)
  /// projected on the area-weighted vertex normal, positive where the surface is convex with
  /// respect to the face orientation (a sphere of radius r with outward faces: 1/r). On boundary
  /// vertices the Laplacian is one-sided and H is only indicative.
  /// Units: 1/length^2 and 1/length of the mesh's model units.
  std::vector<float> vertex_gaussian;
  std::vector<float> vertex_mean;
  /// Per welded vertex mixed Voronoi area (Meyer et al. fig. 4: Voronoi area in non-obtuse
  /// triangles, area/2 at an obtuse corner and area/4 at the other two). Sums to the total area;
  /// vertex_gaussian * vertex_area is the angle defect (Gauss-Bonnet: sums to 2 pi chi).
  std::vector<float> vertex_area;
  /// Per face: mean of its three (welded) corners' vertex values.
  std::vector<float> face_gaussian;
  std::vector<float> face_mean;
};

/// O(#V + #F), in double, stored as float. Each welded vertex sits at its representative's position
/// (the first original vertex of its weld cluster).
///
/// Degenerate input never produces NaN or inf: collapsed faces (repeated welded id) are skipped;
/// faces whose area is below 1e-12 x their longest squared edge contribute their angles (so a flat
/// sliver still closes the angle sum around its vertices) but no area and no cotangent weights.
/// Vertices with zero mixed area (isolated, or only on degenerate faces) get 0 for both curvatures,
/// and a vertex whose area-weighted normal is zero gets mean curvature 0.
Curvature compute_curvature(const TexturedMesh& mesh, const Topology& topology);

}  // namespace texsal
