// MeshNet (Feng et al., "MeshNet: Mesh Neural Network for 3D Shape Representation", AAAI 2019)
// as published in iMoonLab/MeshNet (models/MeshNet.py, models/layers.py, commit 70f9115, with its
// config/train_config.yaml: 64 kernels, sigma 0.2, aggregation 'Concat'), with texsal's per-face
// head in place of its max pool and classifier.
//
// Parameter names are the reference's state_dict names (spatial_descriptor.*,
// structural_descriptor.{FRC,FKC,structural_mlp}.*, mesh_conv1/2.*, fusion_mlp.*, concat_mlp.*),
// so a reference checkpoint's backbone loads as it is; the reference's classifier.* keys have no
// counterpart. Then "stage" (StageFeature, no parameters at "geometry") and "head": Conv1d
// C->256, BN, ReLU, Conv1d 256->64, BN, ReLU, Conv1d 64->1 (indices 0..6), C = 1024 + the stage's
// channels. The output is the last conv's raw value (no sigmoid). Trainable parameters at width 1,
// geometry stage: backbone 3,585,919 + head 279,553 = 3,865,472.
//
// Computed differently from the reference, same values (float rounding aside):
//  - FaceKernelCorrelation: one fused kernel (KernelCorrelation below) instead of the reference's
//    [B,3,64,F,4,4] broadcast (400 MB at 33k faces); memory O(64 F).
//  - MeshConvolution's concat_mlp, a 1x1 Conv2d on [self, neighbour] pairs: W [self | nbr] is
//    applied as W_self x + W_nbr x gathered at the neighbours (two 1x1 convolutions on F faces
//    instead of one on 3F pairs of twice the width), the neighbours gathered by GatherFaces, a
//    loop per channel row.
// Every layer is a 1x1 convolution through oneDNN, forward and backward (conv1x1 of
// models/layers.h, also on one thread), never a matmul.
#include <ATen/Parallel.h>

#include <cmath>

#include "texsal/mesh/error.h"
#include "texsal/nn/model.h"
#include "texsal/nn/models/layers.h"

namespace texsal::nn {

namespace {

namespace F = torch::nn::functional;
using torch::nn::BatchNorm1d;
using torch::nn::BatchNorm2d;
using torch::nn::Conv1d;
using torch::nn::Conv1dOptions;
using torch::nn::Conv2d;
using torch::nn::Conv2dOptions;
using torch::nn::ReLU;
using torch::nn::Sequential;

Sequential pointwise_mlp2(int64_t in, int64_t mid, int64_t out) {
  return Sequential(Conv1d(Conv1dOptions(in, mid, 1)), BatchNorm1d(mid), ReLU(),
                    Conv1d(Conv1dOptions(mid, out, 1)), BatchNorm1d(out), ReLU());
}

// out[c,j] = x[c, index[j]]: x [1,C,N], index [M] (packed face ids) -> [1,C,M], one pass per
// channel row (the row stays in cache), in place of index_select along the face axis, which ATen
// runs element by element. The backward adds each row's gradient back in index order. Both run in
// parallel over channels, so results do not depend on the thread count.
class GatherFaces : public torch::autograd::Function<GatherFaces> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& index) {
    const torch::Tensor in = x.contiguous(), idx = index.contiguous();
    const int64_t c = in.size(1), n = in.size(2), m = idx.size(0);
    torch::Tensor out = torch::empty({1, c, m}, in.options());
    const int64_t* pi = idx.data_ptr<int64_t>();
    AT_DISPATCH_FLOATING_TYPES(in.scalar_type(), "meshnet_gather_faces", [&] {
      const scalar_t* px = in.data_ptr<scalar_t>();
      scalar_t* po = out.data_ptr<scalar_t>();
      at::parallel_for(0, c, 1, [&](int64_t begin, int64_t end) {
        for (int64_t ch = begin; ch < end; ++ch)
          for (int64_t j = 0; j < m; ++j) po[ch * m + j] = px[ch * n + pi[j]];
      });
    });
    ctx->save_for_backward({idx});
    ctx->saved_data["faces"] = n;
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    const torch::Tensor idx = ctx->get_saved_variables()[0];
    const int64_t n = ctx->saved_data["faces"].toInt();
    const torch::Tensor g = grad_out[0].contiguous();
    const int64_t c = g.size(1), m = g.size(2);
    torch::Tensor gx = torch::zeros({1, c, n}, g.options());
    const int64_t* pi = idx.data_ptr<int64_t>();
    AT_DISPATCH_FLOATING_TYPES(g.scalar_type(), "meshnet_gather_faces_backward", [&] {
      const scalar_t* pg = g.data_ptr<scalar_t>();
      scalar_t* px = gx.data_ptr<scalar_t>();
      at::parallel_for(0, c, 1, [&](int64_t begin, int64_t end) {
        for (int64_t ch = begin; ch < end; ++ch)
          for (int64_t j = 0; j < m; ++j) px[ch * n + pi[j]] += pg[ch * m + j];
      });
    });
    return {gx, torch::Tensor()};
  }
};

// FKC's response, fused: out[k,f] = sum over the face's 4 normals n_i (its own, then its three
// edge neighbours') and kernel k's 4 unit vectors w_kj of exp(-c |n_i - w_kj|^2), / 16, with
// c = 1 / (2 sigma^2) and |.|^2 summed coordinate by coordinate as the reference does. Inputs:
// n4 [F,4,3] (no gradient: the normals are data), w [M,4,3]; output [M,F]. The backward gives
// dL/dw = sum_f g[k,f] / 16 sum_i exp(..) 2c (n_i - w_kj). Both run in parallel over kernels,
// each kernel's sums in face order, so results do not depend on the thread count.
class KernelCorrelation : public torch::autograd::Function<KernelCorrelation> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& n4,
                               const torch::Tensor& w, double c) {
    const torch::Tensor n = n4.contiguous(), k = w.contiguous();
    const int64_t nf = n.size(0), m = k.size(0);
    torch::Tensor out = torch::empty({m, nf}, n.options());
    AT_DISPATCH_FLOATING_TYPES(n.scalar_type(), "meshnet_kernel_correlation", [&] {
      const scalar_t* pn = n.data_ptr<scalar_t>();
      const scalar_t* pk = k.data_ptr<scalar_t>();
      scalar_t* po = out.data_ptr<scalar_t>();
      const scalar_t neg_c = static_cast<scalar_t>(-c);
      at::parallel_for(0, m, 1, [&](int64_t begin, int64_t end) {
        for (int64_t kk = begin; kk < end; ++kk) {
          const scalar_t* wk = pk + kk * 12;
          for (int64_t f = 0; f < nf; ++f) {
            const scalar_t* nv = pn + f * 12;
            scalar_t total = 0;
            for (int i = 0; i < 4; ++i) {
              scalar_t s = 0;
              for (int j = 0; j < 4; ++j) {
                const scalar_t dx = nv[3 * i] - wk[3 * j], dy = nv[3 * i + 1] - wk[3 * j + 1],
                               dz = nv[3 * i + 2] - wk[3 * j + 2];
                s += std::exp((dx * dx + dy * dy + dz * dz) * neg_c);
              }
              total += s;
            }
            po[kk * nf + f] = total / 16;
          }
        }
      });
    });
    ctx->save_for_backward({n, k});
    ctx->saved_data["c"] = c;
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& n = saved[0];
    const torch::Tensor& k = saved[1];
    const double c = ctx->saved_data["c"].toDouble();
    const torch::Tensor g = grad_out[0].contiguous();
    const int64_t nf = n.size(0), m = k.size(0);
    torch::Tensor gw = torch::zeros_like(k);
    AT_DISPATCH_FLOATING_TYPES(n.scalar_type(), "meshnet_kernel_correlation_backward", [&] {
      const scalar_t* pn = n.data_ptr<scalar_t>();
      const scalar_t* pk = k.data_ptr<scalar_t>();
      const scalar_t* pg = g.data_ptr<scalar_t>();
      scalar_t* pw = gw.data_ptr<scalar_t>();
      const scalar_t neg_c = static_cast<scalar_t>(-c), two_c = static_cast<scalar_t>(2 * c);
      at::parallel_for(0, m, 1, [&](int64_t begin, int64_t end) {
        for (int64_t kk = begin; kk < end; ++kk) {
          const scalar_t* wk = pk + kk * 12;
          double acc[12] = {0};
          for (int64_t f = 0; f < nf; ++f) {
            const scalar_t gf = pg[kk * nf + f] / 16;
            if (gf == 0) continue;
            const scalar_t* nv = pn + f * 12;
            for (int i = 0; i < 4; ++i) {
              for (int j = 0; j < 4; ++j) {
                const scalar_t dx = nv[3 * i] - wk[3 * j], dy = nv[3 * i + 1] - wk[3 * j + 1],
                               dz = nv[3 * i + 2] - wk[3 * j + 2];
                const scalar_t e = std::exp((dx * dx + dy * dy + dz * dz) * neg_c) * gf * two_c;
                acc[3 * j] += e * dx;
                acc[3 * j + 1] += e * dy;
                acc[3 * j + 2] += e * dz;
              }
            }
          }
          for (int q = 0; q < 12; ++q) pw[kk * 12 + q] = static_cast<scalar_t>(acc[q]);
        }
      });
    });
    return {torch::Tensor(), gw, torch::Tensor()};
  }
};

// ---- the reference's modules ----------------------------------------------------------------

// SpatialDescriptor: spatial_mlp 3 -> 64 -> 64 on face centres.
class SpatialDescriptorImpl : public torch::nn::Module {
 public:
  explicit SpatialDescriptorImpl(int64_t width) {
    spatial_mlp = register_module("spatial_mlp", pointwise_mlp2(3, width, width));
  }
  torch::Tensor forward(const torch::Tensor& centers) {
    return run_pointwise(spatial_mlp, centers);
  }
  Sequential spatial_mlp{nullptr};
};
TORCH_MODULE(SpatialDescriptor);

// FaceRotateConvolution: one shared rotate_mlp 6 -> 32 -> 32 on the corner pairs (1,2), (2,3),
// (3,1), averaged, then fusion_mlp 32 -> 64 -> 64.
class FaceRotateConvolutionImpl : public torch::nn::Module {
 public:
  FaceRotateConvolutionImpl(int64_t mid, int64_t out) {
    rotate_mlp = register_module("rotate_mlp", pointwise_mlp2(6, mid, mid));
    fusion_mlp = register_module("fusion_mlp", pointwise_mlp2(mid, out, out));
  }
  torch::Tensor forward(const torch::Tensor& corners) {  // [1,9,N]
    const torch::Tensor p3 = torch::cat({corners.narrow(1, 6, 3), corners.narrow(1, 0, 3)}, 1);
    const torch::Tensor fea =
        (run_pointwise(rotate_mlp, corners.narrow(1, 0, 6)) +
         run_pointwise(rotate_mlp, corners.narrow(1, 3, 6)) + run_pointwise(rotate_mlp, p3)) /
        3;
    return run_pointwise(fusion_mlp, fea);
  }
  Sequential rotate_mlp{nullptr}, fusion_mlp{nullptr};
};
TORCH_MODULE(FaceRotateConvolution);

// FaceKernelCorrelation: M kernels of 4 unit vectors (polar weight_alpha, azimuth weight_beta,
// [1,M,4] each, PyTorch-default init U(0, pi) and U(0, 2 pi)), correlated with the face's normal
// and its three edge neighbours' normals; BN, ReLU.
class FaceKernelCorrelationImpl : public torch::nn::Module {
 public:
  FaceKernelCorrelationImpl(int64_t num_kernel, double sigma) : sigma_(sigma) {
    weight_alpha = register_parameter("weight_alpha", torch::rand({1, num_kernel, 4}) * M_PI);
    weight_beta = register_parameter("weight_beta", torch::rand({1, num_kernel, 4}) * 2 * M_PI);
    bn = register_module("bn", BatchNorm1d(num_kernel));
  }

  // normals [1,3,N], neighbors [1,N,3] -> [1,M,N]
  torch::Tensor forward(const torch::Tensor& normals, const torch::Tensor& neighbors) {
    const int64_t n = normals.size(2);
    const torch::Tensor nf = normals[0].t();  // [N,3]
    const torch::Tensor n4 = torch::cat(
        {nf.unsqueeze(1), nf.index_select(0, neighbors[0].reshape({-1})).view({n, 3, 3})},
        1);  // [N,4,3]: the face's own normal first, then its neighbours' in slot order
    const torch::Tensor sa = torch::sin(weight_alpha[0]);
    const torch::Tensor w =
        torch::stack({sa * torch::cos(weight_beta[0]), sa * torch::sin(weight_beta[0]),
                      torch::cos(weight_alpha[0])},
                     -1);  // [M,4,3]
    const torch::Tensor r =
        KernelCorrelation::apply(n4.detach(), w.to(n4.scalar_type()), 1.0 / (2 * sigma_ * sigma_));
    return torch::relu(bn->forward(r.unsqueeze(0)));
  }

  torch::Tensor weight_alpha, weight_beta;
  BatchNorm1d bn{nullptr};

 private:
  double sigma_;
};
TORCH_MODULE(FaceKernelCorrelation);

// StructuralDescriptor: concat(FRC 64, FKC 64, normal 3) -> 131 -> 131.
class StructuralDescriptorImpl : public torch::nn::Module {
 public:
  explicit StructuralDescriptorImpl(const NetworkConfig& c) {
    const int64_t frc = c.channels(64), fkc = c.channels(64), out = c.channels(131);
    FRC = register_module("FRC", FaceRotateConvolution(c.channels(32), frc));
    FKC = register_module("FKC", FaceKernelCorrelation(fkc, 0.2));
    structural_mlp = register_module("structural_mlp", pointwise_mlp2(frc + fkc + 3, out, out));
    out_channels = out;
  }

  torch::Tensor forward(const torch::Tensor& corners, const torch::Tensor& normals,
                        const torch::Tensor& neighbors) {
    return run_pointwise(
        structural_mlp,
        torch::cat({FRC->forward(corners), FKC->forward(normals, neighbors), normals}, 1));
  }

  FaceRotateConvolution FRC{nullptr};
  FaceKernelCorrelation FKC{nullptr};
  Sequential structural_mlp{nullptr};
  int64_t out_channels = 0;
};
TORCH_MODULE(StructuralDescriptor);

// MeshConvolution, aggregation 'Concat': spatial' = MLP(spatial, structural); structural' =
// MLP(max over the 3 edge neighbours of MLP2d([self, neighbour])).
class MeshConvolutionConcatImpl : public torch::nn::Module {
 public:
  MeshConvolutionConcatImpl(int64_t spatial_in, int64_t structural_in, int64_t spatial_out,
                            int64_t structural_out)
      : structural_in_(structural_in) {
    combination_mlp =
        register_module("combination_mlp", pointwise_mlp(spatial_in + structural_in, spatial_out));
    pair_conv_ = Conv2d(Conv2dOptions(2 * structural_in, structural_in, 1));
    pair_bn_ = BatchNorm2d(structural_in);
    concat_mlp = register_module("concat_mlp", Sequential(pair_conv_, pair_bn_, ReLU()));
    aggregation_mlp =
        register_module("aggregation_mlp", pointwise_mlp(structural_in, structural_out));
  }

  // nbr: the [3N] neighbour ids, face-major (neighbors[0] flattened).
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& spatial,
                                                  const torch::Tensor& structural,
                                                  const torch::Tensor& nbr) {
    const torch::Tensor s = run_pointwise(combination_mlp, torch::cat({spatial, structural}, 1));
    const int64_t c = structural_in_, n = structural.size(2);
    // concat_mlp[0] on [self, neighbour]: W[:, :C] self + W[:, C:] neighbour + b.
    const torch::Tensor w = pair_conv_->weight.squeeze(-1);  // [C, 2C, 1]
    const torch::Tensor b = pair_conv_->bias;
    const torch::Tensor self_part = conv1x1(structural, w.narrow(1, 0, c), b);  // [1,C,N]
    const torch::Tensor nbr_part = GatherFaces::apply(conv1x1(structural, w.narrow(1, c, c)), nbr);
    torch::Tensor t = self_part.unsqueeze(3) + nbr_part.view({1, c, n, 3});  // [1,C,N,3]
    t = torch::relu(pair_bn_->forward(t));
    t = std::get<0>(t.max(3));
    return {s, run_pointwise(aggregation_mlp, t)};
  }

  Sequential combination_mlp{nullptr}, concat_mlp{nullptr}, aggregation_mlp{nullptr};

 private:
  int64_t structural_in_;
  Conv2d pair_conv_{nullptr};  // concat_mlp's 0 and 1
  BatchNorm2d pair_bn_{nullptr};
};
TORCH_MODULE(MeshConvolutionConcat);

// The loops of the ring gathers read faces by id without bounds checks: the ids are checked here.
void check_face_ids(const torch::Tensor& ids, int64_t n, int64_t width, const char* what) {
  if (ids.dim() != 3 || ids.size(0) != 1 || ids.size(1) != n || ids.size(2) != width)
    throw Error(std::string("meshnet: ") + what + " must be [1," + std::to_string(n) + "," +
                std::to_string(width) + "]");
  if (n > 0 && (ids.min().item<int64_t>() < 0 || ids.max().item<int64_t>() >= n))
    throw Error("meshnet: " + std::string(what) + " holds a face id outside 0.." +
                std::to_string(n - 1));
}

class MeshNetImpl : public SaliencyModelImpl {
 public:
  explicit MeshNetImpl(const NetworkConfig& c) {
    const int64_t s0 = c.channels(64), s1 = c.channels(256), s2 = c.channels(512);
    const int64_t t1 = c.channels(256), t2 = c.channels(512), fused = c.channels(1024);
    spatial_descriptor = register_module("spatial_descriptor", SpatialDescriptor(s0));
    structural_descriptor = register_module("structural_descriptor", StructuralDescriptor(c));
    const int64_t t0 = structural_descriptor->out_channels;
    mesh_conv1 = register_module("mesh_conv1", MeshConvolutionConcat(s0, t0, s1, t1));
    mesh_conv2 = register_module("mesh_conv2", MeshConvolutionConcat(s1, t1, s2, t2));
    fusion_mlp = register_module("fusion_mlp", pointwise_mlp(s2 + t2, fused));
    concat_mlp = register_module("concat_mlp", pointwise_mlp(s1 + s2 + fused, fused));
    stage = register_module("stage", StageFeature(c));
    head = register_module("head", per_face_head(fused + stage->channels(), c));
  }

  torch::Tensor forward_batch(const ModelBatch& batch) override {
    const NetInputs& in = batch.net;
    check_face_ids(in.neighbors, in.centers.size(2), 3, "neighbors");
    const torch::Tensor nbr = in.neighbors[0].reshape({-1});
    const torch::Tensor s0 = spatial_descriptor->forward(in.centers);
    const torch::Tensor t0 = structural_descriptor->forward(in.corners, in.normals, in.neighbors);
    const auto [s1, t1] = mesh_conv1->forward(s0, t0, nbr);
    const auto [s2, t2] = mesh_conv2->forward(s1, t1, nbr);
    const torch::Tensor s3 = run_pointwise(fusion_mlp, torch::cat({s2, t2}, 1));
    torch::Tensor fea = run_pointwise(concat_mlp, torch::cat({s1, s2, s3}, 1));  // [1,1024,N]
    fea = with_stage_feature(fea, stage, in);
    return run_pointwise(head, fea).squeeze(1);  // [1,N]
  }

  SpatialDescriptor spatial_descriptor{nullptr};
  StructuralDescriptor structural_descriptor{nullptr};
  MeshConvolutionConcat mesh_conv1{nullptr}, mesh_conv2{nullptr};
  Sequential fusion_mlp{nullptr}, concat_mlp{nullptr};
  StageFeature stage{nullptr};
  Sequential head{nullptr};
};

}  // namespace

SaliencyModel make_meshnet(const NetworkConfig& config) {
  return std::make_shared<MeshNetImpl>(config);
}

}  // namespace texsal::nn
