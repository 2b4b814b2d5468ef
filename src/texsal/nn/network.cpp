#include "texsal/nn/network.h"

#include <cmath>

namespace texsal::nn {

namespace F = torch::nn::functional;
using torch::nn::BatchNorm1d;
using torch::nn::BatchNorm2d;
using torch::nn::Conv1d;
using torch::nn::Conv1dOptions;
using torch::nn::Conv2d;
using torch::nn::Conv2dOptions;
using torch::nn::ReLU;
using torch::nn::Sequential;

namespace {

Conv1d conv1(int64_t in, int64_t out, int64_t k = 1, int64_t pad = 0) {
  return Conv1d(Conv1dOptions(in, out, k).padding(pad));
}

// Conv1d(k=1) + BN1d + ReLU: indices 0, 1, 2.
Sequential pointwise_block(int64_t in, int64_t out) {
  return Sequential(conv1(in, out), BatchNorm1d(out), ReLU());
}

// Two pointwise blocks: indices 0,1,2 and 3,4,5.
Sequential pointwise_mlp2(int64_t in, int64_t mid, int64_t out) {
  return Sequential(conv1(in, mid), BatchNorm1d(mid), ReLU(), conv1(mid, out), BatchNorm1d(out),
                    ReLU());
}

}  // namespace

NetInputs NetInputs::to(const torch::Device& device) const {
  NetInputs o;
  o.centers = centers.to(device);
  o.normals = normals.to(device);
  o.corners = corners.to(device);
  o.neighbors = neighbors.to(device);
  o.ring_1 = ring_1.to(device);
  o.ring_2 = ring_2.to(device);
  o.ring_3 = ring_3.to(device);
  o.texture = texture.to(device);
  o.uv_grid = uv_grid.to(device);
  return o;
}

SpatialDescriptorImpl::SpatialDescriptorImpl() {
  spatial_mlp = register_module("spatial_mlp", pointwise_mlp2(3, 64, 64));
}

torch::Tensor SpatialDescriptorImpl::forward(const torch::Tensor& centers) {
  return spatial_mlp->forward(centers);
}

FacePositionRelationImpl::FacePositionRelationImpl() {
  rotate_mlp = register_module("rotate_mlp", pointwise_mlp2(6, 32, 32));
  fusion_mlp = register_module("fusion_mlp", pointwise_mlp2(32, 64, 64));
}

torch::Tensor FacePositionRelationImpl::forward(const torch::Tensor& corners) {
  using torch::indexing::Slice;
  const torch::Tensor p1 = corners.index({Slice(), Slice(0, 6)});
  const torch::Tensor p2 = corners.index({Slice(), Slice(3, 9)});
  const torch::Tensor p3 =
      torch::cat({corners.index({Slice(), Slice(6, 9)}), corners.index({Slice(), Slice(0, 3)})}, 1);
  // One shared module, called three times (in train mode each call updates the BN statistics).
  const torch::Tensor fea =
      (rotate_mlp->forward(p1) + rotate_mlp->forward(p2) + rotate_mlp->forward(p3)) / 3;
  return fusion_mlp->forward(fea);
}

CurveDescriptorImpl::CurveDescriptorImpl(int64_t num_kernel) {
  const double bound = 1.0 / std::sqrt(static_cast<double>(num_kernel));
  directions =
      register_parameter("directions", torch::empty({3, num_kernel}).uniform_(-bound, bound));
  bn = register_module("bn", BatchNorm1d(num_kernel));
}

torch::Tensor CurveDescriptorImpl::forward(const torch::Tensor& normals,
                                           const torch::Tensor& ring) {
  const int64_t b = ring.size(0), f = ring.size(1), k = ring.size(2);
  const torch::Tensor n = normals.permute({0, 2, 1});  // [B,F,3]
  const torch::Tensor idx = ring.reshape({b, f * k, 1}).expand({b, f * k, 3});
  torch::Tensor nn = n.gather(1, idx).reshape({b, f, k, 3});
  nn = torch::cat({nn, n.unsqueeze(2)}, 2);  // the face's own normal last: K+1 normals
  nn = F::normalize(nn, F::NormalizeFuncOptions().p(2).dim(-1));
  const torch::Tensor d = F::normalize(directions, F::NormalizeFuncOptions().p(2).dim(0));
  const torch::Tensor s = std::get<0>(torch::matmul(nn, d).max(2));  // [B,F,M]
  return torch::relu(bn->forward(s.permute({0, 2, 1})));
}

FaceTexDescriptorImpl::FaceTexDescriptorImpl() {
  texture_conv = register_module(
      "texture_conv",
      Sequential(Conv2d(Conv2dOptions(3, 16, 7).stride(1).padding(3)), BatchNorm2d(16), ReLU(),
                 Conv2d(Conv2dOptions(16, 16, 3).stride(1).padding(1)), BatchNorm2d(16), ReLU(),
                 Conv2d(Conv2dOptions(16, 16, 1).stride(1).padding(0)), BatchNorm2d(16), ReLU()));
  tex_conv = register_module(
      "tex_conv",
      Sequential(
          Conv2d(Conv2dOptions(16, 32, 3).stride(1).padding(1)), BatchNorm2d(32), ReLU(),
          Conv2d(Conv2dOptions(32, 32, 1).stride(1).padding(1)),  // padding 1 on a 1x1: 9 -> 11
          BatchNorm2d(32), ReLU(),
          torch::nn::AvgPool2d(torch::nn::AvgPool2dOptions(3).stride(3).padding(1)),
          Conv2d(Conv2dOptions(32, 64, 1).stride(1).padding(0)), BatchNorm2d(64), ReLU(),
          torch::nn::MaxPool2d(torch::nn::MaxPool2dOptions(3))));
}

torch::Tensor FaceTexDescriptorImpl::forward(const torch::Tensor& texture,
                                             const torch::Tensor& uv_grid) {
  const int64_t b = uv_grid.size(0), f = uv_grid.size(1);
  const torch::Tensor latent = texture_conv->forward(texture).unsqueeze(2);  // [B,16,1,H,W]
  const torch::Tensor patches = F::grid_sample(latent, uv_grid,
                                               F::GridSampleFuncOptions()
                                                   .mode(torch::kBilinear)
                                                   .padding_mode(torch::kZeros)
                                                   .align_corners(true));  // [B,16,F,9,9]
  const torch::Tensor p = patches.transpose(1, 2).reshape({b * f, 16, 9, 9});
  const torch::Tensor fea = tex_conv->forward(p);  // [BF,64,1,1]
  return fea.reshape({b, f, 64}).permute({0, 2, 1});
}

MeshConvolutionImpl::MeshConvolutionImpl(int64_t spatial_in, int64_t structural_in, int64_t tex_in,
                                         int64_t spatial_out, int64_t structural_out) {
  combination_mlp = register_module(
      "combination_mlp", pointwise_block(spatial_in + structural_in + tex_in, spatial_out));
  concat_mlp = register_module("concat_mlp", pointwise_block(4 * structural_in, structural_in));
  aggregation_mlp =
      register_module("aggregation_mlp", pointwise_block(structural_in, structural_out));
}

std::pair<torch::Tensor, torch::Tensor> MeshConvolutionImpl::forward(
    const torch::Tensor& spatial, const torch::Tensor& structural, const torch::Tensor& neighbors,
    const torch::Tensor& tex) {
  const torch::Tensor spatial_out =
      combination_mlp->forward(torch::cat({spatial, structural, tex}, 1));
  const int64_t b = structural.size(0), c = structural.size(1), f = structural.size(2);
  const torch::Tensor idx = neighbors.reshape({b, 1, f * 3}).expand({b, c, f * 3});
  const torch::Tensor n = structural.gather(2, idx).reshape({b, c, f, 3});
  using torch::indexing::Slice;
  const torch::Tensor n0 = n.select(3, 0), n1 = n.select(3, 1), n2 = n.select(3, 2);
  const torch::Tensor sum = n0 + n1 + n2;
  // The published code's |n2-n1| + |n1-n0| + |n0-n1| (the third term repeats the second).
  const torch::Tensor dif = (n2 - n1).abs() + (n1 - n0).abs() + (n0 - n1).abs();
  const torch::Tensor div =
      (n0 - structural).abs() + (n1 - structural).abs() + (n2 - structural).abs();
  const torch::Tensor agg = concat_mlp->forward(torch::cat({structural, sum, dif, div}, 1));
  return {spatial_out, aggregation_mlp->forward(agg)};
}

TexMeshSaliencyNetImpl::TexMeshSaliencyNetImpl(const TexMeshSaliencyNetOptions& opt)
    : options(opt) {
  const int64_t m = opt.num_kernel();
  spatial_descriptor = register_module("spatial_descriptor", SpatialDescriptor());
  FPR = register_module("FPR", FacePositionRelation());
  curve_descriptor_1 = register_module("curve_descriptor_1", CurveDescriptor(m));
  curve_descriptor_2 = register_module("curve_descriptor_2", CurveDescriptor(m));
  curve_descriptor_3 = register_module("curve_descriptor_3", CurveDescriptor(m));
  curve_fusion = register_module("curve_fusion", pointwise_mlp2(64 + 3 * m, 131, 131));
  FaceTex_Descriptor = register_module("FaceTex_Descriptor", FaceTexDescriptor());
  mesh_conv1 = register_module("mesh_conv1", MeshConvolution(64, 131, 64, 256, 256));
  mesh_conv2 = register_module("mesh_conv2", MeshConvolution(256, 256, 64, 512, 512));
  fusion_mlp = register_module("fusion_mlp", pointwise_block(1024, 1024));
  concat_mlp = register_module("concat_mlp", pointwise_block(256 + 512 + 1024, 1024));
  conv_out = register_module(
      "conv_out", Sequential(conv1(1024, 256, 5, 2), BatchNorm1d(256), ReLU(), conv1(256, 64, 3, 1),
                             BatchNorm1d(64), ReLU(), conv1(64, 1, 3, 1)));
}

torch::Tensor TexMeshSaliencyNetImpl::structural_stream(const NetInputs& in) {
  const torch::Tensor g0 = FPR->forward(in.corners);
  const torch::Tensor c1 = curve_descriptor_1->forward(in.normals, in.ring_1);
  const torch::Tensor c2 = curve_descriptor_2->forward(in.normals, in.ring_2);
  const torch::Tensor c3 = curve_descriptor_3->forward(in.normals, in.ring_3);
  return curve_fusion->forward(torch::cat({g0, c1, c2, c3}, 1));
}

torch::Tensor TexMeshSaliencyNetImpl::head(const torch::Tensor& s1, const torch::Tensor& s2,
                                           const torch::Tensor& t2) {
  const torch::Tensor s3 = fusion_mlp->forward(torch::cat({s2, t2}, 1));
  const torch::Tensor h = concat_mlp->forward(torch::cat({s1, s2, s3}, 1));
  return torch::sigmoid(conv_out->forward(h).squeeze(1));
}

torch::Tensor TexMeshSaliencyNetImpl::forward(const NetInputs& in) {
  const torch::Tensor s0 = spatial_descriptor->forward(in.centers);
  const torch::Tensor t0 = structural_stream(in);
  const torch::Tensor x = FaceTex_Descriptor->forward(in.texture, in.uv_grid);
  auto [s1, t1] = mesh_conv1->forward(s0, t0, in.neighbors, x);
  auto [s2, t2] = mesh_conv2->forward(s1, t1, in.neighbors, x);
  return head(s1, s2, t2);
}

void init_published(TexMeshSaliencyNet& net) {
  torch::NoGradGuard no_grad;
  for (auto& module : net->modules(/*include_self=*/false)) {
    if (auto* conv = module->as<torch::nn::Conv2d>()) {
      torch::nn::init::xavier_uniform_(conv->weight);
      torch::nn::init::zeros_(conv->bias);
    }
  }
}

}  // namespace texsal::nn
