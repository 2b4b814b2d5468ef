// Layers the comparison models share (nn/models/): 1x1 convolutions over the packed face axis
// through oneDNN in both directions, Sequential stacks run through them, and texsal's per-face
// head of the mesh models.
//
// Why oneDNN: LibTorch hands 1x1 convolutions, and their backward, to its BLAS kernel when it runs
// one thread, and this machine's BLAS is the reference one (docs/design.md, "BLAS"): 1792 -> 1024
// channels at 5,856 faces take 12 s backward instead of 1 s.
//
// Includes <torch/torch.h>: only src/texsal/nn may include this header.
#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "texsal/nn/network_config.h"

namespace texsal::nn {

/// A 1x1 convolution of x [1,C,N] by w [O,C,1] or [O,C,1,1] (+ b [O], undefined for none) ->
/// [1,O,N], differentiable in x, w and b. float32 on the CPU runs oneDNN forward and backward;
/// anything else at::conv1d.
torch::Tensor conv1x1(const torch::Tensor& x, const torch::Tensor& w,
                      const torch::Tensor& b = torch::Tensor());

/// Runs a Sequential over [1,C,N]: its Conv1d layers (1x1) through conv1x1, the others as they are.
torch::Tensor run_pointwise(torch::nn::Sequential seq, torch::Tensor x);

/// Conv1d(in, out, 1), BatchNorm1d(out), ReLU (indices 0..2).
torch::nn::Sequential pointwise_mlp(int64_t in, int64_t out);

/// texsal's per-face head of the mesh models (indices 0..6): Conv1d in -> 256, BN, ReLU, Conv1d
/// 256 -> 64, BN, ReLU, Conv1d 64 -> 1 (widths scaled by config.channels), raw output.
torch::nn::Sequential per_face_head(int64_t in, const NetworkConfig& config);

}  // namespace texsal::nn
