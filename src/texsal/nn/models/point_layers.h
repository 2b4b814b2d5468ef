// The PointNet++ building blocks shared by pointnet2-ssg, pointnet2-msg and sal3d
// (docs/models.md): the per-mesh sampling hierarchy on face centres (a ModelPrep), its packed-batch
// index tensors, and the set-abstraction and feature-propagation layers with the parameter names
// and shapes of the two reference codes (yanx27/Pointnet_Pointnet2_pytorch
// models/pointnet2_utils.py and FandosA/3D_Mesh_Saliency_Prediction_PyTorch
// model/set_abstraction.py, feature_propagation.py).
//
// Layout: a level's features are one channel-first [C, rows] tensor, the meshes of a packed batch
// one after another along the rows; grouping and interpolation are index_selects with offset
// indices, so a packed batch costs one convolution per layer. BatchNorm sees all rows of the batch
// (as the reference over a [B,...] batch); sampling, grouping, pooling and interpolation stay
// within each mesh. The 1x1 convolutions call oneDNN directly (docs/design.md, LibTorch on this
// machine: matrix products and single-thread 1x1 convolutions run on the reference BLAS).
//
// Includes <torch/torch.h>: only src/texsal/nn may include this header.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "texsal/geometry/point_ops.h"
#include "texsal/nn/model_base.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::nn {

/// One sampling level: `points` centres drawn by farthest-point sampling (from index 0) among the
/// previous level's points, each grouped by ball query at every radius (the first `samples[i]`
/// points in index order within radii[i]). points == 0: one group of all the previous level's
/// points ("group all"; no sampling).
struct PointLevelSpec {
  int64_t points = 0;
  std::vector<float> radii;
  std::vector<int64_t> samples;
};

/// The hierarchy of one mesh, from its face centres (level 0, one point per face). Indices are
/// local to the mesh. Rotation-invariant: it depends on distances only.
struct PointHierarchy : ModelPrep {
  struct Level {
    int64_t points = 0;                        ///< centres (1 for a group-all level)
    std::vector<int64_t> sample;               ///< [points] rows of the previous level (FPS)
    std::vector<std::vector<int64_t>> groups;  ///< per radius [points, samples] rows of the
                                               ///< previous level; empty for group-all
  };
  std::string model;          ///< the model it was prepared for (checked by the model)
  int64_t faces = 0;          ///< level-0 points
  std::vector<Level> levels;  ///< levels 1..L
  /// interpolation[l]: the 3 nearest level-(l+1) centres of each level-l point and their
  /// inverse-distance weights (feature propagation l+1 -> l); empty when level l+1 is group-all.
  std::vector<geometry::Interpolation> interpolation;
};

/// Samples and groups the face centres of `in` level by level. `squared_distance`: the
/// interpolation weights use squared distances (yanx27) or Euclidean ones (FandosA). Throws
/// InvalidInputError when the mesh has fewer faces than the first level's points
/// ("<model> needs at least N faces for its first sampling level; this mesh has M").
std::shared_ptr<const PointHierarchy> prepare_point_hierarchy(
    const NetworkInputs& in, const std::vector<PointLevelSpec>& levels, bool squared_distance,
    const std::string& model);

/// A packed batch's hierarchies as index tensors into the packed rows of each level, for one
/// forward pass. Level 0 rows are the batch's faces (net.centers).
class PackedHierarchy {
 public:
  /// Throws Error when an entry of batch.prep is missing or was prepared for another model or
  /// for a mesh of another face count.
  PackedHierarchy(const ModelBatch& batch, const std::string& model, size_t levels);

  /// [3, rows] centres of a level (level 0: the faces; group-all levels: zeros).
  const torch::Tensor& xyz(size_t level) const { return xyz_[level]; }
  /// [rows] rows of level-1 that are the centres of `level` >= 1 (not for group-all levels).
  const torch::Tensor& sample(size_t level) const { return sample_[level]; }
  /// [rows * samples] rows of level-1 grouped around each centre of `level` at radius `i`.
  const torch::Tensor& group(size_t level, size_t i) const { return group_[level][i]; }
  bool group_all(size_t level) const { return group_all_[level]; }
  int64_t rows(size_t level) const { return rows_[level]; }
  /// [C, rows(level+1)] -> [C, rows(level)]: the 3-NN interpolation of the coarser level's
  /// features at the finer level's points (a group-all level's one feature is repeated).
  torch::Tensor interpolate(size_t level, const torch::Tensor& coarse) const;

 private:
  std::vector<int64_t> rows_;
  std::vector<bool> group_all_;
  std::vector<torch::Tensor> xyz_, sample_;
  std::vector<std::vector<torch::Tensor>> group_;
  std::vector<torch::Tensor> interp_index_, interp_weight_;  // [rows*3], [1,rows,3]
  std::vector<torch::Tensor> mesh_of_row_;                   // [rows] per level (group-all use)
};

/// Which reference's layers (parameter names, convolution kinds and biases):
///  - kYanx27: SA convs Conv2d with bias ("mlp_convs.i", "mlp_bns.i"; the MSG variant
///    "conv_blocks.j.i", "bn_blocks.j.i"), FP convs Conv1d with bias; FP input [skip, interp];
///    SSG groups [xyz - centre, features], MSG groups [features, xyz - centre].
///  - kFandos: every conv Conv2d without bias ("backbone.Conv{i}" / "backbone.Bn{i}" in SA,
///    "backbone.Conv_{i}" / "backbone.Bn_{i}" in FP); groups [xyz - centre, features]; the
///    group-all level [xyz, features]; FP input [interp, skip].
enum class PointCode { kYanx27, kYanx27Msg, kFandos };

/// Layer widths of one MLP, and one MLP per radius.
using Widths = std::vector<int64_t>;
using Mlps = std::vector<Widths>;

/// A 1x1 convolution [C, P] -> [O, P] with a Conv1d or Conv2d weight ([O,C,1] or [O,C,1,1]) and
/// an optional bias: conv1x1 of models/layers.h (oneDNN forward and backward on the CPU).
torch::Tensor pointwise_conv(const torch::Tensor& x, const torch::Tensor& weight,
                             const torch::Tensor& bias);

/// One 1x1 convolution + BatchNorm + ReLU over [C, P]. The convolution keeps its reference module
/// kind and shape for the state_dict; BatchNorm1d over [1, C, P] has the same parameters, buffers
/// and numbers as the reference's BatchNorm2d over [B, C, K, S].
struct PointConv {
  torch::nn::Conv1d conv1d{nullptr};
  torch::nn::Conv2d conv2d{nullptr};
  torch::nn::BatchNorm1d bn{nullptr};
  torch::Tensor forward(const torch::Tensor& x) const;
};

/// Set abstraction: per centre, its group's [xyz - centre, features] rows through the shared MLP
/// and a max over the group; per radius, the MLPs' outputs concatenated (MSG).
class SetAbstractionImpl : public torch::nn::Module {
 public:
  /// `features` input channels D (the conv input is D + 3); one MLP of widths per radius.
  SetAbstractionImpl(PointCode code, int64_t features, const Mlps& mlps);
  /// [D, rows(level-1)] -> [out_channels(), rows(level)]
  torch::Tensor forward(const PackedHierarchy& h, size_t level, const torch::Tensor& features);
  int64_t out_channels() const { return out_channels_; }

 private:
  PointCode code_;
  std::vector<std::vector<PointConv>> mlps_;
  int64_t out_channels_ = 0;
};
TORCH_MODULE(SetAbstraction);

/// Feature propagation: the coarser level's features interpolated at the finer level's points,
/// concatenated with the finer level's skip features (if any), through the MLP.
class FeaturePropagationImpl : public torch::nn::Module {
 public:
  FeaturePropagationImpl(PointCode code, int64_t in_channels, const Widths& mlp);
  /// skip [Ds, rows(level)] (or undefined), coarse [Dc, rows(level+1)] -> [out, rows(level)]
  torch::Tensor forward(const PackedHierarchy& h, size_t level, const torch::Tensor& skip,
                        const torch::Tensor& coarse);

 private:
  PointCode code_;
  std::vector<PointConv> mlp_;
};
TORCH_MODULE(FeaturePropagation);

/// The level-0 input [C, N] of a point model: the face centres, then (point_features "normal")
/// the unit normals, as the references concatenate their points tensor.
torch::Tensor point_input(const NetInputs& net, int64_t channels);

}  // namespace texsal::nn
