// Discrete curvature on welded positions (Meyer, Desbrun, Schroeder, Barr 2003).
#pragma once

#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/mesh/topology.h"

namespace texsal {

struct Curvature {
  /// Per welded vertex. Gaussian: angle defect (2 pi - sum of angles; pi - sum on boundary vertices)
  /// over the mixed Voronoi area. Mean: half the cotangent-Laplacian mean-curvature normal projected on
  /// the area-weighted vertex normal, positive where the surface is convex (a sphere of radius r: 1/r).
  /// Units: 1/length^2 and 1/length of the mesh's model units.
  std::vector<float> vertex_gaussian;
  std::vector<float> vertex_mean;
  /// Per face: mean of its three (welded) vertices' values.
  std::vector<float> face_gaussian;
  std::vector<float> face_mean;
};

/// O(#F). Vertices with zero mixed area (isolated or only degenerate faces) get 0.
Curvature compute_curvature(const TexturedMesh& mesh, const Topology& topology);

}  // namespace texsal
