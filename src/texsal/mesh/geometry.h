// Per-face geometry and the network's normalisation.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// The published normalisation (docs/reference-network.md 3.2): centre of the axis-aligned bounding
/// box to the origin, then scale so the farthest vertex has radius 1. p' = (p - center) * scale.
/// Every vertex counts, referenced or not (pytorch3d keeps unreferenced OBJ vertices).
struct Normalization {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double scale = 1.0;  ///< 1 / max |p - center|; 1 for a degenerate (single point or empty) mesh
};
/// `positions` is #V x 3. O(#V), in double.
Normalization network_normalization(const std::vector<float>& positions);
/// Returns positions with `n` applied (#V x 3), computed in double, stored as float.
std::vector<float> apply_normalization(const std::vector<float>& positions, const Normalization& n);

struct FaceGeometry {
  std::vector<float> centers;  ///< #F x 3 centroid of the three corners
  std::vector<float> corners;  ///< #F x 9 corner vectors v_c - center, (x0,y0,z0,x1,...,z2)
  std::vector<float> normals;  ///< #F x 3 unit normal (v1-v0)x(v2-v0)/max(|.|, 1e-6) (right-handed)
  std::vector<float> areas;    ///< #F, in squared model units
};

/// O(#F), computed in double and stored as float. Normals follow pytorch3d's faces_normals_packed:
/// the 1e-6 clamp is absolute, in model units, so faces with |(v1-v0)x(v2-v0)| < 1e-6 get a normal
/// shorter than 1 and zero-area faces a zero normal. The published pipeline computes normals before
/// normalising, so pass the positions as loaded to reproduce it.
/// `positions` is #V x 3, `faces` #F x 3 vertex indices (unwelded is fine: nothing here needs
/// connectivity). Throws InvalidInputError for an index out of range.
FaceGeometry compute_face_geometry(const std::vector<float>& positions,
                                   const std::vector<int32_t>& faces);

}  // namespace texsal
