// Eval-mode inference for the published network, faster than running its module graph:
// BatchNorm folded into the preceding convolutions, the texture patches sampled by a dedicated
// bilinear kernel (no 5-D grid_sample) on only the 8x8 samples that reach the output, the 1x1
// conv's padding ring and the pools of tex_conv evaluated in closed form, and fewer temporaries.
// Outputs equal the module graph's within float rounding (tests/nn check 1e-4).
//
// Includes <torch/torch.h>: only src/texsal/nn may include this header.
#pragma once

#include <torch/torch.h>

#include "texsal/nn/network.h"
#include "texsal/nn/predictor.h"

namespace texsal::nn {

/// A convolution with BatchNorm folded in: y = conv(x, w, b) (then ReLU where the layer had one).
struct FoldedConv {
  torch::Tensor weight, bias;
  int64_t padding = 0;
  torch::Tensor taps;  ///< k > 1: the weight as [k*O, C, 1] (tap-major), for the shifted-sum form
};

/// A 1-D convolution along the face axis (k = r taps, zero padding) by the Winograd / Toom-Cook
/// algorithm F(m, r): each tile of m outputs takes n = m + r - 1 products per channel pair instead
/// of m * r, so the GEMM work drops by m * r / n (2.5x for conv_out.0: k = 5, m = 4). The
/// transforms use the points 0, +-1, +-2, +-1/2 and infinity, built in double.
class WinogradConv1d {
 public:
  WinogradConv1d() = default;
  /// `conv`: weight [O,C,r], bias [O], its padding; m outputs per tile (n = m + r - 1 <= 8).
  WinogradConv1d(const FoldedConv& conv, int m);
  /// [1,C,L] -> relu?(conv1d(x, w, b, padding)) [1,O,L + 2 padding - r + 1].
  torch::Tensor forward(const torch::Tensor& x, bool relu) const;
  bool empty() const { return weights_.empty(); }

 private:
  int m_ = 0, r_ = 0, n_ = 0;
  int64_t padding_ = 0;
  std::vector<float> input_t_;          ///< [n][n]: V_xi = sum_j input_t[xi][j] d_j
  std::vector<float> output_t_;         ///< [m][n]: y_i = sum_xi output_t[i][xi] M_xi
  std::vector<torch::Tensor> weights_;  ///< n transformed weights [O,C,1]
  torch::Tensor bias_;
};

/// One CurveDescriptor's normalised directions [3,M] and its folded BatchNorm (scale, shift).
struct CurveBasis {
  torch::Tensor directions, scale, shift;
};

class FastNet {
 public:
  /// Copies and folds the weights of an eval-mode network (the network may be freed afterwards).
  explicit FastNet(const TexMeshSaliencyNet& net);
  /// [B=1] inputs -> [1,F] saliency. Fills per-stage times if `timings` is given.
  torch::Tensor forward(const NetInputs& in, PredictTimings* timings = nullptr);

  /// The texture feature x [1,64,F] alone (tests compare it with the module graph's).
  torch::Tensor texture_features(const torch::Tensor& texture, const torch::Tensor& uv_grid,
                                 PredictTimings* timings = nullptr);

 private:
  std::vector<FoldedConv> spatial_, rotate_, fpr_fusion_, curve_fusion_, texture_conv_, head_out_;
  FoldedConv tex_conv0_, tex_conv3_, tex_conv7_, fusion_, concat_;
  WinogradConv1d head_out0_;  ///< conv_out.0 (1024 -> 256, k = 5) in Winograd form
  torch::Tensor tex_ring_;    ///< [32] relu(bn(bias)) of tex_conv.3: the 1x1 conv's padding ring
  CurveBasis curves_[3];
  struct MeshConv {
    FoldedConv combination, concat, aggregation;
  } mesh_conv_[2];
  /// Faces per chunk of the per-face stages (mesh_conv and the head).
  static constexpr int64_t kFaceChunk = 4096;
  /// One MeshConvolution block for faces [lo, hi) of [1,C,F] inputs: spatial and structural
  /// outputs [1,O,hi-lo], the structural neighbours gathered from the whole mesh.
  static void mesh_conv_block(const MeshConv& mc, const torch::Tensor& s, const torch::Tensor& st,
                              const torch::Tensor& x, const int64_t* neighbors, int64_t lo,
                              int64_t hi, torch::Tensor* s_out, torch::Tensor* st_out);
};

}  // namespace texsal::nn
