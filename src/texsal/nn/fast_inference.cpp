#include "texsal/nn/fast_inference.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "texsal/texture/grid_sample.h"

namespace texsal::nn {

namespace {

using Clock = std::chrono::steady_clock;
double lap(Clock::time_point& t) {
  const auto now = Clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

// Folds BN (eval: running statistics) into the convolution before it.
FoldedConv fold(const torch::nn::Module& conv_module, const torch::nn::Module* bn_module,
                int64_t padding) {
  torch::Tensor w, b;
  if (const auto* c1 = conv_module.as<torch::nn::Conv1d>()) {
    w = c1->weight.detach().clone();
    b = c1->bias.detach().clone();
  } else if (const auto* c2 = conv_module.as<torch::nn::Conv2d>()) {
    w = c2->weight.detach().clone();
    b = c2->bias.detach().clone();
  }
  if (bn_module) {
    torch::Tensor mean, var, gamma, beta;
    double eps = 1e-5;
    if (const auto* bn1 = bn_module->as<torch::nn::BatchNorm1d>()) {
      mean = bn1->running_mean;
      var = bn1->running_var;
      gamma = bn1->weight;
      beta = bn1->bias;
      eps = bn1->options.eps();
    } else if (const auto* bn2 = bn_module->as<torch::nn::BatchNorm2d>()) {
      mean = bn2->running_mean;
      var = bn2->running_var;
      gamma = bn2->weight;
      beta = bn2->bias;
      eps = bn2->options.eps();
    }
    // In double, then back to float: folding must not add rounding of its own.
    const torch::Tensor scale = gamma.to(torch::kDouble) / (var.to(torch::kDouble) + eps).sqrt();
    std::vector<int64_t> shape(w.dim(), 1);
    shape[0] = -1;
    w = (w.to(torch::kDouble) * scale.reshape(shape)).to(torch::kFloat32);
    b = ((b.to(torch::kDouble) - mean.to(torch::kDouble)) * scale + beta.to(torch::kDouble))
            .to(torch::kFloat32);
  }
  FoldedConv out{w.contiguous(), b.contiguous(), padding, {}};
  if (w.dim() == 3 && w.size(2) > 1) {
    out.taps = w.permute({2, 0, 1}).reshape({w.size(2) * w.size(0), w.size(1), 1}).contiguous();
  }
  return out;
}

// Folds a Sequential of (conv, bn, relu)* blocks; `pads` gives each conv's padding.
std::vector<FoldedConv> fold_sequential(const torch::nn::Sequential& seq,
                                        std::vector<int64_t> pads) {
  std::vector<FoldedConv> out;
  const auto children = seq->children();
  size_t k = 0;
  for (size_t i = 0; i < children.size(); ++i) {
    const auto& m = *children[i];
    if (m.as<torch::nn::Conv1d>() || m.as<torch::nn::Conv2d>()) {
      const torch::nn::Module* bn = nullptr;
      if (i + 1 < children.size() && (children[i + 1]->as<torch::nn::BatchNorm1d>() ||
                                      children[i + 1]->as<torch::nn::BatchNorm2d>())) {
        bn = children[i + 1].get();
      }
      out.push_back(fold(m, bn, pads.at(k++)));
    }
  }
  return out;
}

// oneDNN's convolution, called directly. at::conv1d / conv2d hand 1x1 convolutions to a
// BLAS-based kernel when torch runs one thread (ATen's heuristic), and this machine's BLAS is the
// reference one (docs/design.md): 4 instead of 103 GFLOP/s at 1792 -> 1024 channels on one thread.
torch::Tensor dnn_conv2d(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b,
                         int64_t pad_h, int64_t pad_w) {
  const c10::optional<torch::Tensor> bias =
      b.defined() ? c10::optional<torch::Tensor>(b) : c10::optional<torch::Tensor>();
  return at::mkldnn_convolution(x, w, bias, {pad_h, pad_w}, {1, 1}, {1, 1}, 1);
}
torch::Tensor dnn_conv1d(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b,
                         int64_t pad) {
  return dnn_conv2d(x.unsqueeze(2), w.unsqueeze(2), b, 0, pad).squeeze(2);
}

// A convolution along the face axis with `pad` zeros at both ends: [1,C,L] -> [1,O,L+2pad-k+1].
torch::Tensor conv1d_padded(const torch::Tensor& x, const FoldedConv& c, int64_t pad, bool relu) {
  torch::Tensor y;
  const int64_t k = c.weight.size(2);
  if (k == 1) {
    y = dnn_conv1d(x, c.weight, c.bias, pad);
  } else {
    // oneDNN runs k > 1 convolutions along a long axis at a third of its 1x1 speed, so: one 1x1
    // convolution producing every tap's output (weight [k*O, C, 1], taps_ in FastNet), then a
    // shifted sum of the k slices, where the padding contributes nothing.
    const int64_t o = c.weight.size(0), l = x.size(2), len = l + 2 * pad - k + 1;
    const torch::Tensor taps = dnn_conv1d(x, c.taps, {}, 0);  // [1, k*O, L]
    y = c.bias.reshape({1, o, 1}).expand({1, o, len}).contiguous();
    for (int64_t t = 0; t < k; ++t) {
      const int64_t d = t - pad;  // out[j] += tap_t[j + d]
      const int64_t lo = std::max<int64_t>(0, -d), hi = std::min<int64_t>(len, l - d);
      if (hi <= lo) continue;
      y.narrow(2, lo, hi - lo).add_(taps.narrow(1, t * o, o).narrow(2, lo + d, hi - lo));
    }
  }
  return relu ? y.relu_() : y;
}

// The layer as published: its own padding, so the output is as long as the input.
torch::Tensor conv1d_relu(const torch::Tensor& x, const FoldedConv& c, bool relu = true) {
  return conv1d_padded(x, c, c.padding, relu);
}

// Halos (the head in face chunks, the latent map in row bands): `t` holds positions [lo, hi) of
// dim 2 of a window [want_lo, want_hi) that reaches past the mesh or image; the positions outside
// are the first convolution's zero padding.
torch::Tensor pad_to_window(const torch::Tensor& t, int64_t lo, int64_t hi, int64_t want_lo,
                            int64_t want_hi) {
  if (lo == want_lo && hi == want_hi) return t;
  std::vector<int64_t> pad(2 * (t.dim() - 2), 0);  // constant_pad_nd: last dim first
  pad[pad.size() - 2] = lo - want_lo;
  pad.back() = want_hi - hi;
  return torch::constant_pad_nd(t, pad);
}
// After a convolution in a halo window whose dim-2 position 0 is `first`: the outputs outside
// [0, extent) are zeroed, because there they are the next convolution's zero padding.
void zero_outside(torch::Tensor& t, int64_t first, int64_t extent) {
  const int64_t len = t.size(2);
  if (first < 0) t.narrow(2, 0, -first).zero_();
  if (first + len > extent) t.narrow(2, extent - first, first + len - extent).zero_();
}

torch::Tensor conv2d_relu(const torch::Tensor& x, const FoldedConv& c) {
  return dnn_conv2d(x, c.weight, c.bias, c.padding, c.padding).relu_();
}

torch::Tensor mlp(torch::Tensor x, const std::vector<FoldedConv>& layers) {
  for (const FoldedConv& c : layers) x = conv1d_relu(x, c);
  return x;
}

// CurveDescriptor (docs/reference-network.md 1.3C) for one ring: the largest cosine between each of
// the M unit directions and the unit normals of the ring's faces and the face itself, then the
// folded BatchNorm and ReLU. [F,M]. A loop rather than matmul: this LibTorch's matmul runs on
// reference BLAS (docs/design.md), which made these 0.16 GMAC cost about 0.1 s at 32,868 faces.
torch::Tensor curve_features(const torch::Tensor& unit_normals /*[1,F,3]*/,
                             const torch::Tensor& ring /*[1,F,K] i64*/, const CurveBasis& c) {
  const int64_t f = unit_normals.size(1), kk = ring.size(2), m = c.directions.size(1);
  constexpr int64_t kMaxM = 256;
  TORCH_CHECK(m <= kMaxM, "curve descriptor: more than 256 kernels");
  torch::Tensor out = torch::empty({f, m}, unit_normals.options());
  const float* nrm = unit_normals.data_ptr<float>();
  const int64_t* idx = ring.data_ptr<int64_t>();
  const float* d = c.directions.data_ptr<float>();  // [3,M]
  const float* scale = c.scale.data_ptr<float>();
  const float* shift = c.shift.data_ptr<float>();
  float* o = out.data_ptr<float>();
  at::parallel_for(0, f, 256, [&](int64_t begin, int64_t end) {
    float best[kMaxM];
    for (int64_t i = begin; i < end; ++i) {
      // The face's own normal (the last entry of the published cat) first: max is order-free.
      const float* p = nrm + i * 3;
      for (int64_t j = 0; j < m; ++j) best[j] = p[0] * d[j] + p[1] * d[m + j] + p[2] * d[2 * m + j];
      for (int64_t r = 0; r < kk; ++r) {
        const float* q = nrm + idx[i * kk + r] * 3;
        for (int64_t j = 0; j < m; ++j) {
          best[j] = std::max(best[j], q[0] * d[j] + q[1] * d[m + j] + q[2] * d[2 * m + j]);
        }
      }
      float* row = o + i * m;
      for (int64_t j = 0; j < m; ++j) row[j] = std::max(0.f, best[j] * scale[j] + shift[j]);
    }
  });
  return out;
}

}  // namespace

WinogradConv1d::WinogradConv1d(const FoldedConv& conv, int m)
    : m_(m), r_(static_cast<int>(conv.weight.size(2))), padding_(conv.padding) {
  n_ = m_ + r_ - 1;
  TORCH_CHECK(m_ >= 1 && n_ <= 8, "Winograd F(m, r) needs m + r - 1 <= 8");
  const double all_points[7] = {0, 1, -1, 2, -2, 0.5, -0.5};
  const int n = n_;
  // V: evaluation at the n - 1 finite points, and the leading coefficient (the point at infinity).
  std::vector<double> v(n * n, 0.0), inv(n * n, 0.0);
  for (int k = 0; k < n; ++k) {
    for (int j = 0; j < n; ++j) {
      v[k * n + j] = k < n - 1 ? std::pow(all_points[k], j) : (j == n - 1 ? 1.0 : 0.0);
    }
    inv[k * n + k] = 1.0;
  }
  // C = V^-1 by Gauss-Jordan with partial pivoting.
  for (int c = 0; c < n; ++c) {
    int piv = c;
    for (int i = c + 1; i < n; ++i) {
      if (std::abs(v[i * n + c]) > std::abs(v[piv * n + c])) piv = i;
    }
    for (int j = 0; j < n; ++j) {
      std::swap(v[c * n + j], v[piv * n + j]);
      std::swap(inv[c * n + j], inv[piv * n + j]);
    }
    const double p = v[c * n + c];
    for (int j = 0; j < n; ++j) {
      v[c * n + j] /= p;
      inv[c * n + j] /= p;
    }
    for (int i = 0; i < n; ++i) {
      if (i == c || v[i * n + c] == 0.0) continue;
      const double f = v[i * n + c];
      for (int j = 0; j < n; ++j) {
        v[i * n + j] -= f * v[c * n + j];
        inv[i * n + j] -= f * inv[c * n + j];
      }
    }
  }
  // Correlation is the transpose of polynomial multiplication s = g * a = C diag(G g) A a, so
  // y = A^T diag(G g) C^T d: input transform C^T, output transform A^T, weight transform G.
  auto eval = [&](int k, int i, int degree) {
    return k < n - 1 ? std::pow(all_points[k], i) : (i == degree - 1 ? 1.0 : 0.0);
  };
  input_t_.resize(n * n);
  for (int xi = 0; xi < n; ++xi) {
    for (int j = 0; j < n; ++j) input_t_[xi * n + j] = static_cast<float>(inv[j * n + xi]);
  }
  output_t_.resize(m_ * n);
  for (int i = 0; i < m_; ++i) {
    for (int xi = 0; xi < n; ++xi) output_t_[i * n + xi] = static_cast<float>(eval(xi, i, m_));
  }
  const torch::Tensor w = conv.weight.to(torch::kDouble);  // [O,C,r]
  for (int xi = 0; xi < n; ++xi) {
    torch::Tensor u = torch::zeros({w.size(0), w.size(1)}, w.options());
    for (int t = 0; t < r_; ++t) {
      const double g = eval(xi, t, r_);
      if (g != 0.0) u += g * w.select(2, t);
    }
    weights_.push_back(u.to(torch::kFloat32).unsqueeze(2).contiguous());
  }
  bias_ = conv.bias.contiguous();
}

torch::Tensor WinogradConv1d::forward(const torch::Tensor& x_in, bool relu) const {
  const torch::Tensor x = x_in.contiguous();
  const int64_t c = x.size(1), f = x.size(2), o = bias_.size(0);
  const int64_t f_out = f + 2 * padding_ - r_ + 1;
  TORCH_CHECK(f_out > 0, "Winograd conv1d: input shorter than the kernel");
  const int m = m_, n = n_;
  const int64_t tiles = (f_out + m - 1) / m;
  // Tile t reads x[t*m - padding + j], j < n. In phase form P_q[s] = x[s*m + q], element j of
  // tile t is P_{q_j}[t + off_j]: contiguous in t, so the transforms vectorise.
  int q_of[8], off_of[8];
  int64_t lo = 0, hi = 0;
  for (int j = 0; j < n; ++j) {
    const int64_t e = j - padding_;
    const int64_t off = e >= 0 ? e / m : -((-e + m - 1) / m);
    q_of[j] = static_cast<int>(e - off * m);
    off_of[j] = static_cast<int>(off);
    lo = std::min(lo, off);
    hi = std::max(hi, off);
  }
  const int64_t base = -lo, len = std::max(tiles + hi, (f - 1) / m + 1) + base;
  torch::Tensor v = torch::empty({1, n * c, tiles}, x.options());
  const float* xp = x.data_ptr<float>();
  float* vp = v.data_ptr<float>();
  at::parallel_for(0, c, 16, [&](int64_t begin, int64_t end) {
    std::vector<float> phase(static_cast<size_t>(m * len));
    for (int64_t ch = begin; ch < end; ++ch) {
      std::fill(phase.begin(), phase.end(), 0.f);
      const float* row = xp + ch * f;
      // No division per element: it cost 0.13 s per forward at 1024 channels x 32,868 faces.
      for (int q = 0; q < m; ++q) {
        float* dst = phase.data() + q * len + base;
        for (int64_t t = 0, e = q; e < f; ++t, e += m) dst[t] = row[e];
      }
      for (int xi = 0; xi < n; ++xi) {
        float* __restrict out = vp + (xi * c + ch) * tiles;
        std::fill(out, out + tiles, 0.f);
        for (int j = 0; j < n; ++j) {
          const float k = input_t_[xi * n + j];
          if (k == 0.f) continue;
          const float* src = phase.data() + q_of[j] * len + base + off_of[j];
          for (int64_t t = 0; t < tiles; ++t) out[t] += k * src[t];
        }
      }
    }
  });
  std::vector<torch::Tensor> products(n);
  for (int xi = 0; xi < n; ++xi) {
    products[xi] = dnn_conv1d(v.narrow(1, xi * c, c), weights_[xi], {}, 0).contiguous();  // [1,O,T]
  }
  v = torch::Tensor();
  torch::Tensor y = torch::empty({1, o, f_out}, x.options());
  float* yp = y.data_ptr<float>();
  const float* bp = bias_.data_ptr<float>();
  std::vector<const float*> mp(n);
  for (int xi = 0; xi < n; ++xi) mp[xi] = products[xi].data_ptr<float>();
  at::parallel_for(0, o, 4, [&](int64_t begin, int64_t end) {
    std::vector<float> acc(static_cast<size_t>(tiles));
    for (int64_t oc = begin; oc < end; ++oc) {
      float* out = yp + oc * f_out;
      for (int i = 0; i < m; ++i) {
        std::fill(acc.begin(), acc.end(), bp[oc]);
        for (int xi = 0; xi < n; ++xi) {
          const float k = output_t_[i * n + xi];
          if (k == 0.f) continue;
          const float* src = mp[xi] + oc * tiles;
          for (int64_t t = 0; t < tiles; ++t) acc[t] += k * src[t];
        }
        for (int64_t t = 0, e = i; e < f_out; ++t, e += m) {
          out[e] = relu ? std::max(0.f, acc[t]) : acc[t];
        }
      }
    }
  });
  return y;
}

FastNet::FastNet(const TexMeshSaliencyNet& net) {
  torch::NoGradGuard no_grad;
  spatial_ = fold_sequential(net->spatial_descriptor->spatial_mlp, {0, 0});
  rotate_ = fold_sequential(net->FPR->rotate_mlp, {0, 0});
  fpr_fusion_ = fold_sequential(net->FPR->fusion_mlp, {0, 0});
  curve_fusion_ = fold_sequential(net->curve_fusion, {0, 0});
  const CurveDescriptor* curves[3] = {&net->curve_descriptor_1, &net->curve_descriptor_2,
                                      &net->curve_descriptor_3};
  for (int k = 0; k < 3; ++k) {
    const auto& cd = *curves[k];
    curves_[k].directions =
        torch::nn::functional::normalize(cd->directions.detach(),
                                         torch::nn::functional::NormalizeFuncOptions().p(2).dim(0))
            .contiguous();
    const auto& bn = cd->bn;
    const torch::Tensor scale = (bn->weight.to(torch::kDouble) /
                                 (bn->running_var.to(torch::kDouble) + bn->options.eps()).sqrt());
    curves_[k].scale = scale.to(torch::kFloat32);
    curves_[k].shift = (bn->bias.to(torch::kDouble) - bn->running_mean.to(torch::kDouble) * scale)
                           .to(torch::kFloat32);
  }
  texture_conv_ = fold_sequential(net->FaceTex_Descriptor->texture_conv, {3, 1, 0});
  // Without padding: the fast path pads conv0's input itself (top and left only) and replaces
  // conv3's padding ring by tex_ring_.
  const std::vector<FoldedConv> tex = fold_sequential(net->FaceTex_Descriptor->tex_conv, {0, 0, 0});
  tex_conv0_ = tex[0];
  tex_conv3_ = tex[1];
  tex_conv7_ = tex[2];
  tex_ring_ = tex_conv3_.bias.relu();  // a 1x1 conv on zero padding gives its (folded) bias
  for (int k = 0; k < 2; ++k) {
    const MeshConvolution& mc = k == 0 ? net->mesh_conv1 : net->mesh_conv2;
    mesh_conv_[k].combination = fold_sequential(mc->combination_mlp, {0})[0];
    mesh_conv_[k].concat = fold_sequential(mc->concat_mlp, {0})[0];
    mesh_conv_[k].aggregation = fold_sequential(mc->aggregation_mlp, {0})[0];
  }
  fusion_ = fold_sequential(net->fusion_mlp, {0})[0];
  concat_ = fold_sequential(net->concat_mlp, {0})[0];
  head_out_ = fold_sequential(net->conv_out, {2, 1, 1});
  // Without padding: the head runs in chunks with explicit halos (forward).
  if (head_out_[0].weight.size(2) == 5) {
    head_out0_ = WinogradConv1d(FoldedConv{head_out_[0].weight, head_out_[0].bias, 0, {}}, 4);
  }
}

torch::Tensor FastNet::texture_features(const torch::Tensor& texture, const torch::Tensor& uv_grid,
                                        PredictTimings* tm) {
  auto clock = Clock::now();
  // Latent code map at full resolution, channels-last so one sample reads 16 contiguous floats.
  // In bands of rows with a halo (the 7x7 and 3x3 convolutions reach 4 rows): the full-size
  // intermediate maps (67 MB each at 1024^2) are never allocated.
  const int64_t h = texture.size(2), w = texture.size(3), f = uv_grid.size(1);
  int64_t halo = 0;
  for (const FoldedConv& c : texture_conv_) halo += c.padding;
  const torch::Tensor hwc =
      torch::empty({h, w, texture_conv_.back().weight.size(0)}, texture.options());
  constexpr int64_t kBand = 64;
  for (int64_t a = 0; a < h; a += kBand) {
    const int64_t b = std::min(h, a + kBand);
    const int64_t lo = std::max<int64_t>(0, a - halo), hi = std::min(h, b + halo);
    torch::Tensor band = pad_to_window(texture.narrow(2, lo, hi - lo), lo, hi, a - halo, b + halo);
    int64_t first = a - halo;  // image row of the band's row 0
    for (size_t k = 0; k < texture_conv_.size(); ++k) {
      const FoldedConv& c = texture_conv_[k];
      band = dnn_conv2d(band, c.weight, c.bias, 0, c.padding).relu_();
      first += c.padding;
      if (k + 1 < texture_conv_.size()) zero_outside(band, first, h);
    }
    hwc.narrow(0, a, b - a).copy_(band[0].permute({1, 2, 0}));
  }
  if (tm) tm->texture_conv = lap(clock);
  constexpr int kC = 16,
                kS = 8;  // only samples i, j < 8 reach the output (docs/reference-network.md 1.3E)
  const float* lat = hwc.data_ptr<float>();
  const torch::Tensor grid_c = uv_grid.contiguous();
  const float* grid = grid_c.data_ptr<float>();
  torch::Tensor result = torch::empty({f, 64}, texture.options());
  constexpr int kC2 = 32, kOut = 64;  // tex_conv widths
  TORCH_CHECK(tex_conv3_.weight.size(0) == kC2 && tex_conv7_.weight.size(0) == kOut,
              "fast texture path: tex_conv widths other than the published 32 and 64");
  const float* ring_value = tex_ring_.data_ptr<float>();  // [32]
  double sampling = 0;
  // Faces in chunks: the per-chunk temporaries stay small (cache, peak memory).
  constexpr int64_t kChunk = 2048;
  for (int64_t c0 = 0; c0 < f; c0 += kChunk) {
    const int64_t n = std::min(kChunk, f - c0);
    const auto sample_start = Clock::now();
    // Channels-last ([n,9,9,16] in memory): oneDNN runs the tiny patch convolutions faster
    // than on NCHW (tex_conv 0.47 -> 0.37 s, sampling 0.10 -> 0.05 s at 32,868 faces). Row 0
    // and column 0 are the conv3x3's zero padding; samples (i, j) sit at (i + 1, j + 1).
    torch::Tensor patches_hwc = torch::empty({n, kS + 1, kS + 1, kC}, texture.options());
    torch::Tensor patches = patches_hwc.permute({0, 3, 1, 2});
    float* out = patches_hwc.data_ptr<float>();
    at::parallel_for(0, n, 64, [&](int64_t begin, int64_t end) {
      constexpr int kP = kS + 1;
      for (int64_t k = begin; k < end; ++k) {
        const float* g = grid + (c0 + k) * 81 * 3;
        float* o = out + k * kC * kP * kP;
        std::fill(o, o + kP * kC, 0.f);
        for (int i = 0; i < kS; ++i) {
          float* orow = o + (i + 1) * kP * kC;
          std::fill(orow, orow + kC, 0.f);
          for (int j = 0; j < kS; ++j) {
            const float* cell = g + (i * 9 + j) * 3;
            // grid_sample, bilinear, align_corners=True, zero padding: x -> width, y -> height.
            const SampleTaps t =
                bilinear_taps(grid_to_pixel(cell[0], w), grid_to_pixel(cell[1], h), w, h);
            float acc[kC] = {};
            for (int q = 0; q < 4; ++q) {
              if (t.weight[q] == 0.f) continue;
              const float* px = lat + t.index[q] * kC;
              for (int c = 0; c < kC; ++c) acc[c] += t.weight[q] * px[c];
            }
            std::copy(acc, acc + kC, orow + (j + 1) * kC);
          }
        }
      }
    });
    sampling += std::chrono::duration<double>(Clock::now() - sample_start).count();
    // conv3x3 on the 8x8 samples with the top and left padding only: its 7x7 outputs are the
    // 9x9 computation's outputs 0..6, the only ones that reach the pools.
    torch::Tensor y = conv2d_relu(patches, tex_conv0_);  // [n,32,7,7]
    // conv1x1 32->32 on the 7x7 cells that reach the pools (its padding ring is tex_ring_).
    y = conv2d_relu(y, tex_conv3_);  // [n,32,7,7]
    // AvgPool(3, stride 3, pad 1, count_include_pad) over the 11x11 map whose outer ring is the
    // constant tex_ring_, restricted to the 3x3 windows the MaxPool(3) reads: window 0 covers
    // [pad, ring, y0], window 1 rows y1..y3, window 2 rows y4..y6 (likewise for columns), so
    // each window of row 0 or column 0 holds 3 ring cells. One pass over the channels-last y.
    y = y.contiguous(torch::MemoryFormat::ChannelsLast);  // [n,7,7,32] in memory
    torch::Tensor pooled_hwc = torch::empty({n, 3, 3, kC2}, texture.options());
    const float* yp = y.data_ptr<float>();
    float* pp = pooled_hwc.data_ptr<float>();
    at::parallel_for(0, n, 64, [&](int64_t begin, int64_t end) {
      constexpr int kFirst[3] = {0, 1, 4}, kCount[3] = {1, 3, 3};
      for (int64_t k = begin; k < end; ++k) {
        const float* yk = yp + k * 49 * kC2;
        for (int wr = 0; wr < 3; ++wr) {
          for (int wc = 0; wc < 3; ++wc) {
            float acc[kC2];
            const float rings = (wr == 0 || wc == 0) ? 3.f : 0.f;
            for (int c = 0; c < kC2; ++c) acc[c] = rings * ring_value[c];
            for (int r = kFirst[wr]; r < kFirst[wr] + kCount[wr]; ++r) {
              for (int q = kFirst[wc]; q < kFirst[wc] + kCount[wc]; ++q) {
                const float* cell = yk + (r * 7 + q) * kC2;
                for (int c = 0; c < kC2; ++c) acc[c] += cell[c];
              }
            }
            float* o = pp + ((k * 3 + wr) * 3 + wc) * kC2;
            for (int c = 0; c < kC2; ++c) o[c] = acc[c] / 9.f;
          }
        }
      }
    });
    // conv1x1 32->64 on the 3x3 pooled cells, then MaxPool(3): the largest of the 9 per channel.
    const torch::Tensor z =
        conv2d_relu(pooled_hwc.permute({0, 3, 1, 2}), tex_conv7_)
            .contiguous(torch::MemoryFormat::ChannelsLast);  // [n,3,3,64] in memory
    const float* zp = z.data_ptr<float>();
    float* rp = result.data_ptr<float>() + c0 * kOut;
    at::parallel_for(0, n, 64, [&](int64_t begin, int64_t end) {
      for (int64_t k = begin; k < end; ++k) {
        float* o = rp + k * kOut;
        const float* zk = zp + k * 9 * kOut;
        std::copy(zk, zk + kOut, o);
        for (int cell = 1; cell < 9; ++cell) {
          for (int c = 0; c < kOut; ++c) o[c] = std::max(o[c], zk[cell * kOut + c]);
        }
      }
    });
  }
  if (tm) tm->texture_patches = sampling;
  torch::Tensor z = result;
  if (tm) tm->tex_conv = lap(clock) - sampling;
  return z.t().unsqueeze(0).contiguous();  // [1,64,F]
}

void FastNet::mesh_conv_block(const MeshConv& mc, const torch::Tensor& s, const torch::Tensor& st,
                              const torch::Tensor& x, const int64_t* neighbors, int64_t lo,
                              int64_t hi, torch::Tensor* s_out, torch::Tensor* st_out) {
  const int64_t n = hi - lo, f = st.size(2), ch = st.size(1);
  *s_out = conv1d_relu(torch::cat({s.narrow(2, lo, n), st.narrow(2, lo, n), x.narrow(2, lo, n)}, 1),
                       mc.combination);
  // cat[st, sum, dif, div] of the three edge neighbours n0, n1, n2
  // (docs/reference-network.md 1.3F): sum = n0 + n1 + n2, dif = |n2 - n1| + 2 |n1 - n0| (the
  // published duplicated term), div = |n0 - st| + |n1 - st| + |n2 - st|; one pass, each channel's
  // row read in place.
  torch::Tensor agg_in = torch::empty({1, 4 * ch, n}, st.options());
  const float* src = st.data_ptr<float>();
  float* dst = agg_in.data_ptr<float>();
  at::parallel_for(0, ch, 8, [&](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) {
      const float* row = src + c * f;
      float* self = dst + c * n;
      float* sum = dst + (ch + c) * n;
      float* dif = dst + (2 * ch + c) * n;
      float* div = dst + (3 * ch + c) * n;
      for (int64_t i = 0; i < n; ++i) {
        const int64_t* nb = neighbors + (lo + i) * 3;
        const float v = row[lo + i], n0 = row[nb[0]], n1 = row[nb[1]], n2 = row[nb[2]];
        self[i] = v;
        sum[i] = n0 + n1 + n2;
        dif[i] = std::abs(n2 - n1) + 2.f * std::abs(n1 - n0);
        div[i] = std::abs(n0 - v) + std::abs(n1 - v) + std::abs(n2 - v);
      }
    }
  });
  *st_out = conv1d_relu(conv1d_relu(agg_in, mc.concat), mc.aggregation);
}

torch::Tensor FastNet::forward(const NetInputs& in, PredictTimings* t) {
  auto clock = Clock::now();
  PredictTimings local;
  PredictTimings& tm = t ? *t : local;
  const int64_t f = in.centers.size(2);
  using torch::indexing::Slice;

  const torch::Tensor x = texture_features(in.texture, in.uv_grid, &tm);
  clock = Clock::now();

  // Geometry streams.
  const torch::Tensor s0 = mlp(in.centers, spatial_);
  const torch::Tensor& c = in.corners;
  const torch::Tensor p = torch::cat(
      {c.index({Slice(), Slice(0, 6)}), c.index({Slice(), Slice(3, 9)}),
       torch::cat({c.index({Slice(), Slice(6, 9)}), c.index({Slice(), Slice(0, 3)})}, 1)},
      2);  // the three corner pairs side by side: [1,6,3F]
  const torch::Tensor r = mlp(p, rotate_);
  const torch::Tensor fea =
      (r.index({Slice(), Slice(), Slice(0, f)}) + r.index({Slice(), Slice(), Slice(f, 2 * f)}) +
       r.index({Slice(), Slice(), Slice(2 * f, 3 * f)})) /
      3;
  const torch::Tensor g0 = mlp(fea, fpr_fusion_);
  const torch::Tensor n = in.normals.permute({0, 2, 1});  // [1,F,3]
  const torch::Tensor nn_self = torch::nn::functional::normalize(
                                    n, torch::nn::functional::NormalizeFuncOptions().p(2).dim(-1))
                                    .contiguous();
  std::vector<torch::Tensor> parts = {g0};
  const torch::Tensor* rings[3] = {&in.ring_1, &in.ring_2, &in.ring_3};
  for (int k = 0; k < 3; ++k) {
    parts.push_back(curve_features(nn_self, rings[k]->contiguous(), curves_[k]).t().unsqueeze(0));
  }
  const torch::Tensor t0 = mlp(torch::cat(parts, 1), curve_fusion_);
  tm.geometry = lap(clock);

  // mesh_conv1 over the whole mesh (mesh_conv2 gathers its neighbours' structural features),
  // then mesh_conv2 and the head chunk by chunk: everything after mesh_conv1 is per face except
  // conv_out's face-axis convolutions, which reach 4 faces to each side. Chunks keep the
  // temporaries in cache and the process's fresh pages few (a first touch costs about 0.55 s
  // per GiB on these machines); the 1792-channel map is never materialised for the whole mesh.
  const int64_t* neighbors = in.neighbors.contiguous().data_ptr<int64_t>();
  torch::Tensor s1 = torch::empty({1, mesh_conv_[0].combination.weight.size(0), f}, x.options());
  torch::Tensor t1 = torch::empty({1, mesh_conv_[0].aggregation.weight.size(0), f}, x.options());
  for (int64_t lo = 0; lo < f; lo += kFaceChunk) {
    const int64_t hi = std::min(f, lo + kFaceChunk);
    torch::Tensor sc, tc;
    mesh_conv_block(mesh_conv_[0], s0, t0, x, neighbors, lo, hi, &sc, &tc);
    s1.narrow(2, lo, hi - lo).copy_(sc);
    t1.narrow(2, lo, hi - lo).copy_(tc);
  }
  tm.mesh_conv = lap(clock);

  constexpr int64_t kHalo = 4;  // conv_out: k = 5, 3, 3
  torch::Tensor out = torch::empty({1, f}, x.options());
  double block2 = 0;
  for (int64_t a = 0; a < f; a += kFaceChunk) {
    const int64_t b = std::min(f, a + kFaceChunk);
    const int64_t lo = std::max<int64_t>(0, a - kHalo), hi = std::min(f, b + kHalo);
    const auto block_start = Clock::now();
    torch::Tensor s2, t2;
    mesh_conv_block(mesh_conv_[1], s1, t1, x, neighbors, lo, hi, &s2, &t2);
    block2 += std::chrono::duration<double>(Clock::now() - block_start).count();
    const torch::Tensor s3 = conv1d_relu(torch::cat({s2, t2}, 1), fusion_);
    t2.reset();
    torch::Tensor h = conv1d_relu(torch::cat({s1.narrow(2, lo, hi - lo), s2, s3}, 1), concat_);
    // Positions a-4 .. b+4: conv_out runs without padding in this window.
    h = pad_to_window(h, lo, hi, a - kHalo, b + kHalo);
    int64_t first = a - kHalo;  // position of h's column 0
    for (size_t k = 0; k < head_out_.size(); ++k) {
      const bool last = k + 1 == head_out_.size();
      h = k == 0 && !head_out0_.empty() ? head_out0_.forward(h, true)
                                        : conv1d_padded(h, head_out_[k], 0, !last);
      first += head_out_[k].padding;
      if (!last) zero_outside(h, first, f);
    }
    out.narrow(1, a, b - a).copy_(torch::sigmoid(h.reshape({1, b - a})));
  }
  tm.mesh_conv += block2;
  tm.head = lap(clock) - block2;
  return out;
}

}  // namespace texsal::nn
