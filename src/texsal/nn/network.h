// The published TexMeshSaliency network (kaviezhang/TexMeshSaliency a4db2b2, `MeshTextureNet`), as
// LibTorch modules with the published state_dict's parameter names (without DataParallel's
// `module.` prefix), so checkpoints move both ways. docs/reference-network.md section 1 is the
// specification; its oddities are reproduced on purpose: the duplicated |n1-n0| term in the
// aggregation, padding=1 on the 1x1 texture conv, k=5/3/3 convolutions along the face axis in the
// head, FPR's shared rotate_mlp called three times.
//
// Includes <torch/torch.h>: only src/texsal/nn may include this header.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "texsal/nn/model_base.h"
#include "texsal/nn/network_config.h"

namespace texsal::nn {

using TexMeshSaliencyNetOptions = NetworkConfig;

/// grid_sample (bilinear or nearest, align_corners, zero padding) of a [1,C,H,W] map at a
/// [1,F,9,9,3] grid, as [F,C,9,9] channels-last, with its gradient w.r.t. the map: the CPU
/// training path's patch sampler (FaceTexDescriptor::forward_packed).
torch::Tensor sample_patches_fast(const torch::Tensor& latent, const torch::Tensor& uv_grid,
                                  bool bilinear);

// ----------------------------------------------------------------------------------------------
// A. Spatial descriptor: pointwise MLP 3 -> 64 -> 64 on face centres.
class SpatialDescriptorImpl : public torch::nn::Module {
 public:
  explicit SpatialDescriptorImpl(int64_t width = 64);
  torch::Tensor forward(const torch::Tensor& centers);  // [B,3,F] -> [B,64,F]
  torch::nn::Sequential spatial_mlp{nullptr};
};
TORCH_MODULE(SpatialDescriptor);

// B. FacePostionRelation (the published spelling is the parameter prefix "FPR").
class FacePositionRelationImpl : public torch::nn::Module {
 public:
  explicit FacePositionRelationImpl(int64_t mid = 32, int64_t out = 64);
  torch::Tensor forward(const torch::Tensor& corners);  // [B,9,F] -> [B,64,F]
  torch::nn::Sequential rotate_mlp{nullptr};
  torch::nn::Sequential fusion_mlp{nullptr};
};
TORCH_MODULE(FacePositionRelation);

// C. CurveDescriptor: max cosine similarity of the ring's normals (and the face's own) with
// learned unit directions.
class CurveDescriptorImpl : public torch::nn::Module {
 public:
  explicit CurveDescriptorImpl(int64_t num_kernel);
  torch::Tensor forward(const torch::Tensor& normals, const torch::Tensor& ring);  // -> [B,M,F]
  torch::Tensor directions;                                                        ///< [3, M]
  torch::nn::BatchNorm1d bn{nullptr};
};
TORCH_MODULE(CurveDescriptor);

// E. FaceTex_Descriptor: the texture alignment module. Without the latent code (ablation) the
// raw texture is sampled and texture_conv does not exist.
class FaceTexDescriptorImpl : public torch::nn::Module {
 public:
  explicit FaceTexDescriptorImpl(const NetworkConfig& config = {});
  /// [B,3,H,W] texture, [B,F,9,9,3] grid -> [B,64,F]
  torch::Tensor forward(const torch::Tensor& texture, const torch::Tensor& uv_grid);
  /// A packed batch (NetInputs::segments): one texture per mesh -> [1,64,sum F].
  torch::Tensor forward_packed(const std::vector<torch::Tensor>& textures,
                               const torch::Tensor& uv_grid, const std::vector<int64_t>& segments);
  torch::nn::Sequential texture_conv{nullptr};
  torch::nn::Sequential tex_conv{nullptr};
  int64_t latent_channels = 16, out_channels = 64;
  bool bilinear = true;

 private:
  torch::Tensor patch_features(const torch::Tensor& patches);  // [B,C,F,9,9] -> [B,64,F]
};
TORCH_MODULE(FaceTexDescriptor);

// The "Color" stage's per-face colour encoder (not in the published code): pointwise MLP
// 3 -> 64 -> 64 in place of the texture alignment module.
class FaceColorDescriptorImpl : public torch::nn::Module {
 public:
  explicit FaceColorDescriptorImpl(int64_t width = 64);
  torch::Tensor forward(const torch::Tensor& colors);  // [B,3,F] -> [B,64,F]
  torch::nn::Sequential color_mlp{nullptr};
};
TORCH_MODULE(FaceColorDescriptor);

// F. MeshConvolution, method 'Aggregation'.
class MeshConvolutionImpl : public torch::nn::Module {
 public:
  /// aggregation = false: the structural stream gets no neighbour terms (concat_mlp sees only
  /// the face's own features), the "w/o Aggregation" ablation.
  MeshConvolutionImpl(int64_t spatial_in, int64_t structural_in, int64_t tex_in,
                      int64_t spatial_out, int64_t structural_out, bool aggregation = true);
  /// Returns {spatial_out [B,S',F], structural_out [B,C',F]}.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& spatial,
                                                  const torch::Tensor& structural,
                                                  const torch::Tensor& neighbors,
                                                  const torch::Tensor& tex);
  torch::nn::Sequential combination_mlp{nullptr};
  torch::nn::Sequential concat_mlp{nullptr};
  torch::nn::Sequential aggregation_mlp{nullptr};
  bool aggregation = true;
};
TORCH_MODULE(MeshConvolution);

// The whole network. With the default NetworkConfig it is exactly the published model; switched
// off parts are not created (their parameters do not exist), and the layers after them get
// correspondingly fewer input channels. Depth D: mesh_conv1..D with widths 256, 512, 1024, ...;
// the head concatenates every block's spatial output and fusion_mlp(s_D, t_D).
class TexMeshSaliencyNetImpl : public SaliencyModelImpl {
 public:
  explicit TexMeshSaliencyNetImpl(const NetworkConfig& config = {});
  /// [B,F] saliency in (0,1); a packed batch gives [1, sum F].
  torch::Tensor forward(const NetInputs& in);
  torch::Tensor forward_batch(const ModelBatch& batch) override { return forward(batch.net); }

  /// The stages before the head, exposed for per-module timing and the fast inference path.
  torch::Tensor structural_stream(const NetInputs& in);  ///< t0 [B,131,F]
  torch::Tensor head(const torch::Tensor& s1, const torch::Tensor& s2, const torch::Tensor& t2);

  NetworkConfig options;
  SpatialDescriptor spatial_descriptor{nullptr};
  FacePositionRelation FPR{nullptr};
  CurveDescriptor curve_descriptor_1{nullptr}, curve_descriptor_2{nullptr},
      curve_descriptor_3{nullptr};
  torch::nn::Sequential curve_fusion{nullptr};
  FaceTexDescriptor FaceTex_Descriptor{nullptr};
  FaceColorDescriptor FaceColor_Descriptor{nullptr};
  std::vector<MeshConvolution> mesh_convs;
  MeshConvolution mesh_conv1{nullptr}, mesh_conv2{nullptr};  ///< mesh_convs[0], [1] if present
  torch::nn::Sequential fusion_mlp{nullptr}, concat_mlp{nullptr}, conv_out{nullptr};

 private:
  torch::Tensor head_all(const std::vector<torch::Tensor>& spatial, const torch::Tensor& last_t,
                         const std::vector<int64_t>& segments);
};
TORCH_MODULE(TexMeshSaliencyNet);

/// Published from-scratch initialisation: Xavier-uniform weights and zero bias on the Conv2d
/// layers, PyTorch defaults elsewhere (LibTorch's are the same), directions ~ U(-1/sqrt(M),
/// 1/sqrt(M)).
void init_published(TexMeshSaliencyNet& net);

}  // namespace texsal::nn
