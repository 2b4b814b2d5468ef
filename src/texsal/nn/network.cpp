#include "texsal/nn/network.h"

#include "texsal/texture/grid_sample.h"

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

// torch::cat of the defined tensors (switched-off streams are undefined).
torch::Tensor cat_defined(std::initializer_list<torch::Tensor> parts, int64_t dim) {
  std::vector<torch::Tensor> defined;
  for (const torch::Tensor& t : parts)
    if (t.defined()) defined.push_back(t);
  return defined.size() == 1 ? defined[0] : torch::cat(defined, dim);
}

// Runs a Sequential of convolutions, BatchNorms, activations and pools on several inputs, one per
// mesh of a packed batch: every layer but BatchNorm runs on each input on its own (so padding
// stays inside a mesh's texture or face list); BatchNorm runs once on the inputs concatenated
// along their flattened spatial axis, so its statistics are those of the whole batch, as for a
// stacked [B,...] batch.
std::vector<torch::Tensor> run_segmented(Sequential seq, std::vector<torch::Tensor> xs) {
  if (xs.size() == 1) return {seq->forward(xs[0])};
  for (torch::nn::AnyModule& layer : *seq) {
    const auto module = layer.ptr();
    const bool bn1 = module->as<BatchNorm1d>() != nullptr;
    const bool bn2 = module->as<BatchNorm2d>() != nullptr;
    if (bn1 || bn2) {
      std::vector<torch::Tensor> flat;
      std::vector<int64_t> sizes;
      for (const torch::Tensor& x : xs) {
        flat.push_back(x.flatten(2));
        sizes.push_back(flat.back().size(2));
      }
      torch::Tensor y = torch::cat(flat, 2);
      y = bn1 ? layer.forward(y) : layer.forward(y.unsqueeze(2)).squeeze(2);
      const std::vector<torch::Tensor> parts = y.split_with_sizes(sizes, 2);
      for (size_t i = 0; i < xs.size(); ++i) xs[i] = parts[i].reshape(xs[i].sizes());
    } else {
      for (torch::Tensor& x : xs) x = layer.forward(x);
    }
  }
  return xs;
}

}  // namespace

NetInputs NetInputs::to(const torch::Device& device) const {
  auto move = [&](const torch::Tensor& t) { return t.defined() ? t.to(device) : t; };
  NetInputs o;
  o.centers = move(centers);
  o.normals = move(normals);
  o.corners = move(corners);
  o.neighbors = move(neighbors);
  o.ring_1 = move(ring_1);
  o.ring_2 = move(ring_2);
  o.ring_3 = move(ring_3);
  o.texture = move(texture);
  o.uv_grid = move(uv_grid);
  o.colors = move(colors);
  o.segments = segments;
  for (const torch::Tensor& t : textures) o.textures.push_back(move(t));
  return o;
}

SpatialDescriptorImpl::SpatialDescriptorImpl(int64_t width) {
  spatial_mlp = register_module("spatial_mlp", pointwise_mlp2(3, width, width));
}

torch::Tensor SpatialDescriptorImpl::forward(const torch::Tensor& centers) {
  return spatial_mlp->forward(centers);
}

FacePositionRelationImpl::FacePositionRelationImpl(int64_t mid, int64_t out) {
  rotate_mlp = register_module("rotate_mlp", pointwise_mlp2(6, mid, mid));
  fusion_mlp = register_module("fusion_mlp", pointwise_mlp2(mid, out, out));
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

FaceTexDescriptorImpl::FaceTexDescriptorImpl(const NetworkConfig& config)
    : latent_channels(config.latent_code ? config.channels(16) : 3),
      out_channels(config.channels(64)),
      bilinear(config.bilinear) {
  const int64_t l = latent_channels, m = config.channels(32), o = out_channels;
  if (config.latent_code) {
    texture_conv = register_module(
        "texture_conv",
        Sequential(Conv2d(Conv2dOptions(3, l, 7).stride(1).padding(3)), BatchNorm2d(l), ReLU(),
                   Conv2d(Conv2dOptions(l, l, 3).stride(1).padding(1)), BatchNorm2d(l), ReLU(),
                   Conv2d(Conv2dOptions(l, l, 1).stride(1).padding(0)), BatchNorm2d(l), ReLU()));
  }
  tex_conv = register_module(
      "tex_conv",
      Sequential(Conv2d(Conv2dOptions(l, m, 3).stride(1).padding(1)), BatchNorm2d(m), ReLU(),
                 Conv2d(Conv2dOptions(m, m, 1).stride(1).padding(1)),  // padding 1 on a 1x1
                 BatchNorm2d(m), ReLU(),
                 torch::nn::AvgPool2d(torch::nn::AvgPool2dOptions(3).stride(3).padding(1)),
                 Conv2d(Conv2dOptions(m, o, 1).stride(1).padding(0)), BatchNorm2d(o), ReLU(),
                 torch::nn::MaxPool2d(torch::nn::MaxPool2dOptions(3))));
}

namespace {

torch::Tensor sample_patches(const torch::Tensor& latent, const torch::Tensor& uv_grid,
                             bool bilinear) {
  return F::grid_sample(latent.unsqueeze(2), uv_grid,
                        F::GridSampleFuncOptions()
                            .mode(bilinear ? F::GridSampleFuncOptions::mode_t(torch::kBilinear)
                                           : F::GridSampleFuncOptions::mode_t(torch::kNearest))
                            .padding_mode(torch::kZeros)
                            .align_corners(true));  // [B,C,F,9,9]
}

// grid_sample's taps at grid point (gx, gy) of a w x h map.
inline SampleTaps taps_at(float gx, float gy, int64_t w, int64_t h, bool bilinear) {
  const float ix = grid_to_pixel(gx, w), iy = grid_to_pixel(gy, h);
  return bilinear ? bilinear_taps(ix, iy, w, h) : nearest_taps(ix, iy, w, h);
}

// The 9x9 patches of one mesh as grid_sample computes them (bilinear or nearest, align_corners,
// zero padding), straight into the channels-last [F,C,9,9] layout tex_conv runs on, with a
// backward that scatters into per-thread copies of the latent map's gradient. On CPU in training
// it replaces the 5-D grid_sample and its transposes: grid_sampler_3d's generic backward was the
// slowest kernel of a step after the convolutions.
class PatchSampler : public torch::autograd::Function<PatchSampler> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& latent,
                               const torch::Tensor& uv_grid, bool bilinear) {
    const int64_t c = latent.size(1), h = latent.size(2), w = latent.size(3);
    const int64_t f = uv_grid.size(1);
    const torch::Tensor hwc = latent[0].permute({1, 2, 0}).contiguous();  // [H,W,C]
    const torch::Tensor grid = uv_grid.contiguous();
    torch::Tensor out = torch::empty({f, 9, 9, c}, latent.options());
    const float* src = hwc.data_ptr<float>();
    const float* g = grid.data_ptr<float>();
    float* dst = out.data_ptr<float>();
    at::parallel_for(0, f, 64, [&](int64_t begin, int64_t end) {
      for (int64_t k = begin; k < end; ++k) {
        for (int cell = 0; cell < 81; ++cell) {
          const float* p = g + (k * 81 + cell) * 3;
          const SampleTaps t = taps_at(p[0], p[1], w, h, bilinear);
          float* o = dst + (k * 81 + cell) * c;
          for (int64_t ch = 0; ch < c; ++ch) o[ch] = 0.f;
          for (int q = 0; q < 4; ++q) {
            if (t.weight[q] == 0.f) continue;
            const float* px = src + t.index[q] * c;
            for (int64_t ch = 0; ch < c; ++ch) o[ch] += t.weight[q] * px[ch];
          }
        }
      }
    });
    ctx->save_for_backward({grid});
    ctx->saved_data["shape"] = std::vector<int64_t>{c, h, w};
    ctx->saved_data["bilinear"] = bilinear;
    return out.permute({0, 3, 1, 2});  // [F,C,9,9], channels-last strides
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const torch::Tensor grid = ctx->get_saved_variables()[0];
    const std::vector<int64_t> shape = ctx->saved_data["shape"].toIntVector();
    const bool bilinear = ctx->saved_data["bilinear"].toBool();
    const int64_t c = shape[0], h = shape[1], w = shape[2], f = grid.size(1);
    const torch::Tensor go = grads[0].permute({0, 2, 3, 1}).contiguous();  // [F,9,9,C]
    const int threads = at::get_num_threads();
    torch::Tensor acc = torch::zeros({threads, h * w, c}, go.options());
    const float* g = grid.data_ptr<float>();
    const float* gp = go.data_ptr<float>();
    float* a = acc.data_ptr<float>();
    at::parallel_for(0, f, 64, [&](int64_t begin, int64_t end) {
      float* mine = a + static_cast<int64_t>(at::get_thread_num()) * h * w * c;
      for (int64_t k = begin; k < end; ++k) {
        for (int cell = 0; cell < 81; ++cell) {
          const float* p = g + (k * 81 + cell) * 3;
          const SampleTaps t = taps_at(p[0], p[1], w, h, bilinear);
          const float* o = gp + (k * 81 + cell) * c;
          for (int q = 0; q < 4; ++q) {
            if (t.weight[q] == 0.f) continue;
            float* px = mine + t.index[q] * c;
            for (int64_t ch = 0; ch < c; ++ch) px[ch] += t.weight[q] * o[ch];
          }
        }
      }
    });
    const torch::Tensor grad_hwc = threads > 1 ? acc.sum(0) : acc[0];
    const torch::Tensor grad_latent = grad_hwc.reshape({h, w, c}).permute({2, 0, 1}).unsqueeze(0);
    return {grad_latent, torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor sample_patches_fast(const torch::Tensor& latent, const torch::Tensor& uv_grid,
                                  bool bilinear) {
  return PatchSampler::apply(latent.to(torch::kFloat32), uv_grid, bilinear);
}

torch::Tensor FaceTexDescriptorImpl::patch_features(const torch::Tensor& patches) {
  const int64_t b = patches.size(0), c = patches.size(1), f = patches.size(2);
  // Channels-last: oneDNN runs these tiny 9x9 convolutions (and BatchNorm and the pools) about
  // twice as fast as in NCHW, forward and backward (bench/train_bench.cpp).
  const torch::Tensor p = patches.transpose(1, 2)
                              .reshape({b * f, c, 9, 9})
                              .contiguous(torch::MemoryFormat::ChannelsLast);
  const torch::Tensor fea = tex_conv->forward(p);  // [BF,64,1,1]
  return fea.reshape({b, f, out_channels}).permute({0, 2, 1});
}

torch::Tensor FaceTexDescriptorImpl::forward(const torch::Tensor& texture,
                                             const torch::Tensor& uv_grid) {
  const torch::Tensor latent = texture_conv ? texture_conv->forward(texture) : texture;
  return patch_features(sample_patches(latent, uv_grid, bilinear));
}

torch::Tensor FaceTexDescriptorImpl::forward_packed(const std::vector<torch::Tensor>& textures,
                                                    const torch::Tensor& uv_grid,
                                                    const std::vector<int64_t>& segments) {
  const std::vector<torch::Tensor> latents =
      texture_conv ? run_segmented(texture_conv, textures) : textures;
  const std::vector<torch::Tensor> grids = uv_grid.split_with_sizes(segments, 1);
  const bool fast = uv_grid.is_cpu() && torch::GradMode::is_enabled();
  std::vector<torch::Tensor> patches;
  for (size_t i = 0; i < grids.size(); ++i) {
    patches.push_back(fast ? sample_patches_fast(latents.at(i), grids[i], bilinear)
                           : sample_patches(latents.at(i), grids[i], bilinear));
  }
  if (!fast) return patch_features(torch::cat(patches, 2));
  torch::Tensor p = patches.size() == 1 ? patches[0] : torch::cat(patches, 0);
  p = p.contiguous(torch::MemoryFormat::ChannelsLast);
  const torch::Tensor fea = tex_conv->forward(p);  // [sumF,64,1,1]
  return fea.reshape({1, p.size(0), out_channels}).permute({0, 2, 1});
}

FaceColorDescriptorImpl::FaceColorDescriptorImpl(int64_t width) {
  color_mlp = register_module("color_mlp", pointwise_mlp2(3, width, width));
}

torch::Tensor FaceColorDescriptorImpl::forward(const torch::Tensor& colors) {
  return color_mlp->forward(colors);
}

MeshConvolutionImpl::MeshConvolutionImpl(int64_t spatial_in, int64_t structural_in, int64_t tex_in,
                                         int64_t spatial_out, int64_t structural_out,
                                         bool aggregation_on)
    : aggregation(aggregation_on) {
  combination_mlp = register_module(
      "combination_mlp", pointwise_block(spatial_in + structural_in + tex_in, spatial_out));
  concat_mlp = register_module(
      "concat_mlp", pointwise_block((aggregation ? 4 : 1) * structural_in, structural_in));
  aggregation_mlp =
      register_module("aggregation_mlp", pointwise_block(structural_in, structural_out));
}

std::pair<torch::Tensor, torch::Tensor> MeshConvolutionImpl::forward(
    const torch::Tensor& spatial, const torch::Tensor& structural, const torch::Tensor& neighbors,
    const torch::Tensor& tex) {
  const torch::Tensor spatial_out =
      combination_mlp->forward(cat_defined({spatial, structural, tex}, 1));
  if (!aggregation) return {spatial_out, aggregation_mlp->forward(concat_mlp->forward(structural))};
  const int64_t b = structural.size(0), c = structural.size(1), f = structural.size(2);
  const torch::Tensor idx = neighbors.reshape({b, 1, f * 3}).expand({b, c, f * 3});
  const torch::Tensor n = structural.gather(2, idx).reshape({b, c, f, 3});
  const torch::Tensor n0 = n.select(3, 0), n1 = n.select(3, 1), n2 = n.select(3, 2);
  const torch::Tensor sum = n0 + n1 + n2;
  // The published code's |n2-n1| + |n1-n0| + |n0-n1| (the third term repeats the second).
  const torch::Tensor dif = (n2 - n1).abs() + (n1 - n0).abs() + (n0 - n1).abs();
  const torch::Tensor div =
      (n0 - structural).abs() + (n1 - structural).abs() + (n2 - structural).abs();
  const torch::Tensor agg = concat_mlp->forward(torch::cat({structural, sum, dif, div}, 1));
  return {spatial_out, aggregation_mlp->forward(agg)};
}

TexMeshSaliencyNetImpl::TexMeshSaliencyNetImpl(const NetworkConfig& config) : options(config) {
  config.validate();
  const NetworkConfig& c = config;
  const int64_t m = c.channels(c.num_kernel);
  const int64_t spatial_width = c.channels(64), shape_width = c.channels(64);
  const int64_t structural_width = c.channels(131), tex_width = c.channels(64);
  if (c.spatial)
    spatial_descriptor = register_module("spatial_descriptor", SpatialDescriptor(spatial_width));
  if (c.shape) FPR = register_module("FPR", FacePositionRelation(c.channels(32), shape_width));
  if (c.structural) {
    curve_descriptor_1 = register_module("curve_descriptor_1", CurveDescriptor(m));
    curve_descriptor_2 = register_module("curve_descriptor_2", CurveDescriptor(m));
    curve_descriptor_3 = register_module("curve_descriptor_3", CurveDescriptor(m));
  }
  curve_fusion = register_module(
      "curve_fusion", pointwise_mlp2((c.shape ? shape_width : 0) + (c.structural ? 3 * m : 0),
                                     structural_width, structural_width));
  int64_t x_width = 0;
  if (c.stage == "texture") {
    FaceTex_Descriptor = register_module("FaceTex_Descriptor", FaceTexDescriptor(c));
    x_width = tex_width;
  } else if (c.stage == "color") {
    FaceColor_Descriptor = register_module("FaceColor_Descriptor", FaceColorDescriptor(tex_width));
    x_width = tex_width;
  }
  int64_t s_in = c.spatial ? spatial_width : 0, t_in = structural_width, concat_in = 0;
  for (int i = 0; i < c.depth; ++i) {
    const int64_t out = c.channels(int64_t{256} << i);
    mesh_convs.push_back(
        register_module("mesh_conv" + std::to_string(i + 1),
                        MeshConvolution(s_in, t_in, x_width, out, out, c.aggregation)));
    s_in = t_in = out;
    concat_in += out;
  }
  mesh_conv1 = mesh_convs[0];
  if (mesh_convs.size() > 1) mesh_conv2 = mesh_convs[1];
  const int64_t fusion_width = 2 * s_in;
  fusion_mlp = register_module("fusion_mlp", pointwise_block(fusion_width, fusion_width));
  concat_mlp =
      register_module("concat_mlp", pointwise_block(concat_in + fusion_width, fusion_width));
  const int64_t h1 = c.channels(256), h2 = c.channels(64);
  conv_out = register_module(
      "conv_out", Sequential(conv1(fusion_width, h1, 5, 2), BatchNorm1d(h1), ReLU(),
                             conv1(h1, h2, 3, 1), BatchNorm1d(h2), ReLU(), conv1(h2, 1, 3, 1)));
}

torch::Tensor TexMeshSaliencyNetImpl::structural_stream(const NetInputs& in) {
  torch::Tensor g0, c1, c2, c3;
  if (FPR) g0 = FPR->forward(in.corners);
  if (curve_descriptor_1) {
    c1 = curve_descriptor_1->forward(in.normals, in.ring_1);
    c2 = curve_descriptor_2->forward(in.normals, in.ring_2);
    c3 = curve_descriptor_3->forward(in.normals, in.ring_3);
  }
  return curve_fusion->forward(cat_defined({g0, c1, c2, c3}, 1));
}

torch::Tensor TexMeshSaliencyNetImpl::head_all(const std::vector<torch::Tensor>& spatial,
                                               const torch::Tensor& last_t,
                                               const std::vector<int64_t>& segments) {
  const torch::Tensor s3 = fusion_mlp->forward(torch::cat({spatial.back(), last_t}, 1));
  std::vector<torch::Tensor> parts = spatial;
  parts.push_back(s3);
  const torch::Tensor h = concat_mlp->forward(torch::cat(parts, 1));
  torch::Tensor out;
  if (segments.size() > 1) {
    // conv_out convolves along the face axis: per mesh, so no mesh sees another's faces.
    out = torch::cat(run_segmented(conv_out, h.split_with_sizes(segments, 2)), 2);
  } else {
    out = conv_out->forward(h);
  }
  return torch::sigmoid(out.squeeze(1));
}

torch::Tensor TexMeshSaliencyNetImpl::head(const torch::Tensor& s1, const torch::Tensor& s2,
                                           const torch::Tensor& t2) {
  return head_all({s1, s2}, t2, {});
}

torch::Tensor TexMeshSaliencyNetImpl::forward(const NetInputs& in) {
  torch::Tensor s0;
  if (spatial_descriptor) s0 = spatial_descriptor->forward(in.centers);
  const torch::Tensor t0 = structural_stream(in);
  torch::Tensor x;
  if (FaceTex_Descriptor) {
    x = in.segments.empty()
            ? FaceTex_Descriptor->forward(in.texture, in.uv_grid)
            : FaceTex_Descriptor->forward_packed(in.textures, in.uv_grid, in.segments);
  } else if (FaceColor_Descriptor) {
    x = FaceColor_Descriptor->forward(in.colors);
  }
  std::vector<torch::Tensor> spatial;
  torch::Tensor s = s0, t = t0;
  for (MeshConvolution& mc : mesh_convs) {
    std::tie(s, t) = mc->forward(s, t, in.neighbors, x);
    spatial.push_back(s);
  }
  return head_all(spatial, t, in.segments);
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
