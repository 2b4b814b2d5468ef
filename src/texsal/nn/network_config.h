// The network's architecture switches: the published configuration by default, the paper's input
// stages and ablations (docs/reference-network.md section 7), and width/depth multipliers for small
// CPU runs. Torch-free: the trainer's and the predictor's interfaces, and the checkpoint's
// "texsal.json" record, carry it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace texsal::nn {

/// The registered models (nn/model.h's registry holds the same names, in this order):
/// "texmeshnet" (the published network) first, then the paper's comparison models.
const std::vector<std::string>& model_names();

struct NetworkConfig {
  /// Which network: "texmeshnet" (the published one, the default) or a comparison model of the
  /// paper's Table 1 (model_names(); docs/models.md).
  std::string model = "texmeshnet";
  /// Point models' per-point input channels besides xyz: "normal" (xyz + unit normal, C = 6, the
  /// channel count of the published parameter figures) or "xyz" (C = 3). Other models ignore it.
  std::string point_features = "normal";
  /// "texture" (the published model), "color" (a per-face colour sampled through the UVs instead
  /// of the texture alignment module: the paper's "Color" column) or "geometry" (no texture input;
  /// also the "w/o Texture" ablation).
  std::string stage = "texture";
  bool spatial = true;      ///< the spatial extractor on face centres
  bool shape = true;        ///< the shape extractor (FPR) on corner vectors
  bool structural = true;   ///< the structural extractor (curve descriptors on the rings)
  bool aggregation = true;  ///< neighbour aggregation in the mesh convolutions (else concat only)
  bool latent_code = true;  ///< texture_conv before sampling (else the raw texture is sampled)
  bool bilinear = true;     ///< bilinear patch sampling (else nearest)
  bool grid_expand = true;  ///< square UV grids (preprocessing; else the raw bounding box)
  double width = 1.0;       ///< channel multiplier (every layer's width, rounded, at least 1)
  int depth = 2;            ///< mesh convolution blocks (the published 2)
  int num_kernel = 64;      ///< directional bases per curve descriptor (scaled by width)

  /// Exactly the published architecture (the fast inference path applies).
  bool is_published() const;
  /// Point models' input channels C (xyz included): 6 for "normal", 3 for "xyz".
  int64_t point_channels() const;
  /// A published layer width scaled by `width`.
  int64_t channels(int64_t published) const;
  /// Throws InvalidInputError when the switches leave no input or no stream (e.g. neither shape
  /// nor structural features), a multiplier is out of range, or the model is unknown (the
  /// message lists the valid names).
  void validate() const;
  /// e.g. "texture" or "texture w/o spatial, width 0.25, depth 1"; other models: "pointnet,
  /// texture".
  std::string describe() const;
  /// JSON object text, and back (missing keys keep their defaults; unknown keys are an error).
  std::string to_json() const;
  static NetworkConfig from_json(const std::string& json, const std::string& context);
};

}  // namespace texsal::nn
