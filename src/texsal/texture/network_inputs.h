// The published network's preprocessed inputs (docs/reference-network.md sections 3.1-3.6),
// computed in C++ in O(#F), and their .npy export with the names and shapes of
// tests/data/reference/spot/inputs/.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/mesh/topology.h"

namespace texsal {

struct NetworkInputOptions {
  /// The texture's shorter side is resized to this (torchvision Resize: bilinear, align_corners
  /// false, no antialias). The published code uses 1024.
  int texture_size = 1024;
  /// ImageNet mean/std normalisation of the texture (the published code does it at train time
  /// only).
  bool imagenet_normalize = false;
  /// Throw on zero-area faces (their normal is undefined). false: zero normal, as the published
  /// code.
  bool reject_degenerate = true;
  /// The UV grid's square expansion (docs/reference-network.md 7 "Grid expand"); false for the
  /// ablation.
  bool grid_expand = true;
};

/// torchvision's ImageNet channel statistics (R, G, B), the published texture normalisation:
/// (value - mean) / std on values in [0,1].
inline constexpr float kImageNetMean[3] = {0.485f, 0.456f, 0.406f};
inline constexpr float kImageNetStd[3] = {0.229f, 0.224f, 0.225f};

struct NetworkInputs {
  int64_t num_faces = 0;
  std::vector<float> centers;      ///< [F,3]
  std::vector<float> normals;      ///< [F,3]
  std::vector<float> corners;      ///< [F,9]
  std::vector<int64_t> neighbors;  ///< [F,3] edge order v0v1, v1v2, v2v0
  std::vector<int64_t> ring_1;     ///< [F,3]
  std::vector<int64_t> ring_2;     ///< [F,6]
  std::vector<int64_t> ring_3;     ///< [F,12]
  std::vector<float> uv_grid;      ///< [F,9,9,3]
  std::vector<float> texture;  ///< [3,H,W], rows flipped (row 0 = bottom, v = 0), values in [0,1]
  int64_t texture_height = 0;
  int64_t texture_width = 0;
  int32_t texture_material = kNone;  ///< the material whose image was used

  // Not inputs of the published network; used by training (augmentation, the "Color" stage,
  // area-weighted metrics).
  std::vector<float> colors;     ///< [F,3] `texture` sampled at each face's UV centroid
  std::vector<float> positions;  ///< [V,3] the normalised vertex positions
  std::vector<float> areas;      ///< [F] face areas of the normalised mesh
  int64_t boundary_edges = 0;    ///< of the topology (0 and 0: a closed 2-manifold)
  int64_t nonmanifold_edges = 0;
  int32_t textured_materials = 0;  ///< materials with a base-colour image
};

/// Texture choice: the published code reads one image. texsal uses the image of the material that
/// covers the most faces; faces of other materials still sample that image (warned by the caller
/// via `texture_material`). A mesh without any image gets a white texture of texture_size^2.
NetworkInputs prepare_network_inputs(const TexturedMesh& mesh, const Topology& topology,
                                     const NetworkInputOptions& options = {});

/// Writes centers.npy ... texture.npy into `dir` (created if missing), each atomically.
void write_network_inputs(const NetworkInputs& inputs, const std::string& dir);

}  // namespace texsal
