// The network's architecture switches: the published configuration by default, the paper's input
// stages and ablations (docs/reference-network.md section 7), and width/depth multipliers for small
// CPU runs. Torch-free: the trainer's and the predictor's interfaces, and the checkpoint's
// "texsal.json" record, carry it.
#pragma once

#include <cstdint>
#include <string>

namespace texsal::nn {

struct NetworkConfig {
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
  /// A published layer width scaled by `width`.
  int64_t channels(int64_t published) const;
  /// Throws InvalidInputError when the switches leave no input or no stream (e.g. neither shape
  /// nor structural features), or a multiplier is out of range.
  void validate() const;
  /// e.g. "texture" or "texture w/o spatial, width 0.25, depth 1".
  std::string describe() const;
  /// JSON object text, and back (missing keys keep their defaults; unknown keys are an error).
  std::string to_json() const;
  static NetworkConfig from_json(const std::string& json, const std::string& context);
};

}  // namespace texsal::nn
