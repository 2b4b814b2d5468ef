// MeshNet++ (Singh et al., "MeshNet++: A Network with a Face", ACM MM 2021) as published in
// VimsLab/MeshNet2 (models/MeshNet2.py, layers.py, pseduo_layers.py, structural_descriptor.py,
// spatial_descriptor.py, commit 3814648; its configuration: 64 kernels, ConvSurface 'Weighted'
// with 4 samples per ring neighbour, MeshBlock blocks [3, 4, 4]), pool_rate 1 (every face kept:
// texsal needs one value per face), with texsal's per-face head in place of its max pool and
// classifier.
//
// Layers, with the reference's parameter names:
//  - point_descriptor / normal_descriptor: 1x1 conv 3 -> 64, BN, ReLU on centres / normals;
//  - conv_surface_1/2/3 (rings 1, 2, 3): S = 12 / 24 / 48 samples on the ring's faces, one point
//    per sample at fixed barycentric weights; the unit direction from the face centre to each
//    point, dotted with 64 learnable directions (`directions` [3,64], normalised per column),
//    max over the samples, BN, ReLU;
//  - mesh_block_1 (ring 1): 3 dense blocks meshblock1..3 of ConvFace(in -> 128) and
//    ConvFace(128 -> 64), each block's output appended to its input; ConvFace sums the ring
//    neighbours' features only (the reference builds the sum with the face itself, then uses the
//    neighbours-only sum: reproduced), then 1x1 conv, BN, ReLU;
//  - max over the face and its ring 1; mesh_block_2 (ring 2, 4 blocks denselayer1..4 of
//    PsuedoConvFace, whose sum includes the face itself); max over the face and ring 2;
//    mesh_block_3 (ring 3, 4 blocks) -> 1024 channels per face;
//  - "stage" (StageFeature) and "head": Conv1d C->256, BN, ReLU, Conv1d 256->64, BN, ReLU,
//    Conv1d 64->1 (indices 0..6), C = 1024 + the stage's channels; raw output, no sigmoid.
// Trainable parameters at width 1, geometry stage: 768 (descriptors) + 960 (ConvSurface) +
// 173,760 + 346,368 + 477,440 (blocks) = 999,296, + head 279,553 = 1,278,849.
//
// The reference's two random choices are fixed draws here. Its ConvSurface draws, at every forward,
// 3|ring| samples of the ring's faces with probability proportional to their perimeter and appends
// the ring itself (so each neighbour is sampled at least once), and holds per face index fixed
// random barycentric weights alpha, beta, gamma (uniform on the triangle: 1 - sqrt(r1), sqrt(r1)(1
// - r2), sqrt(r1) r2) as nn.Parameter(requires_grad=False) of size F x S each, in its state_dict as
// conv_surface_n.alpha_beta_gamma_nonparam.{alpha,beta,gamma}. texsal draws both from fixed
// generators seeded by the ring and the face index, and keeps them out of the model (neither
// parameters nor buffers, so a reference state_dict loads once those keys are dropped): the drawn
// ring slots once per mesh (prepare_meshnet2; the same mesh always gets the same samples, 84 bytes
// per face), the barycentric weights per face index as the reference holds them, recomputed in
// each forward. The directions are computed in forward from the (possibly rotated) centres and
// corners, so the samples do not depend on the mesh's orientation. A face whose ring holds only
// itself (an isolated triangle) is refused by index.
//
// Which face a draw picks depends on the order of the ring's entries, so the samples follow one
// fixed order whatever order the inputs list the rings in (texsal's preprocessing: walk order):
// ring_1 ascending, ring_2 and ring_3 built from it by the published rule
// (docs/reference-network.md, section 3.5); the published preprocessing's own order wherever its
// ring_1 is ascending, as on every face of Spot. Rows where that rule does not give the inputs'
// faces (open and non-manifold meshes) keep the inputs' order.
//
// Computed differently from the reference, same values (float rounding aside): ConvFace applies
// its 1x1 conv before the neighbour sum (sum_k W x_k + b = W sum_k x_k + b), so the gather moves
// 128 or 64 channels instead of up to 960; ring sums and maxima are fused loops per channel row
// (RingSum, RingMax: no [C,F,K] tensor, one index per value kept for backward); ConvSurface finds
// each maximum without gradient and recomputes the chosen sample's dot product with gradient (the
// gradient of the reference's max). Every 1x1 convolution runs through oneDNN, forward and backward
// (conv1x1 of models/layers.h, also on one thread), never a matmul.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include <ATen/Parallel.h>

#include "texsal/mesh/error.h"
#include "texsal/nn/model.h"
#include "texsal/nn/models/layers.h"

namespace texsal::nn {

namespace {

namespace F = torch::nn::functional;
using torch::nn::BatchNorm1d;
using torch::nn::Conv1d;
using torch::nn::Conv1dOptions;
using torch::nn::ReLU;
using torch::nn::Sequential;

constexpr int kRingWidth[3] = {3, 6, 12};
constexpr int kSamplesPerNeighbor = 4;  // the reference's num_samples_per_neighbor
constexpr int kBlocks[3] = {3, 4, 4};   // the reference's MeshBlock blocks

// ---- ring gathers ------------------------------------------------------------------------------
//
// The sums and maxima over a face's ring, [1,C,N] in and out, ring [N,K] (packed face ids): one
// pass per channel row (the row of N values stays in cache) instead of K index_selects along the
// face axis, which ATen runs element by element and which made them most of the forward (510 M
// gathered values at 32,868 faces in the mesh blocks). Forward and backward run in parallel over
// channels, each row in face order, so results do not depend on the thread count.

// out[c,f] = (x[c,f] if with_self) + sum_k x[c, ring[f,k]], in that order.
class RingSum : public torch::autograd::Function<RingSum> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& ring, bool with_self) {
    const torch::Tensor in = x.contiguous(), r = ring.contiguous();
    const int64_t c = in.size(1), n = in.size(2), k = r.size(1);
    torch::Tensor out = torch::empty_like(in);
    const int64_t* pr = r.data_ptr<int64_t>();
    AT_DISPATCH_FLOATING_TYPES(in.scalar_type(), "meshnet2_ring_sum", [&] {
      const scalar_t* px = in.data_ptr<scalar_t>();
      scalar_t* po = out.data_ptr<scalar_t>();
      at::parallel_for(0, c, 1, [&](int64_t begin, int64_t end) {
        for (int64_t ch = begin; ch < end; ++ch) {
          const scalar_t* row = px + ch * n;
          scalar_t* o = po + ch * n;
          for (int64_t f = 0; f < n; ++f) {
            scalar_t sum = with_self ? row[f] : scalar_t(0);
            for (int64_t j = 0; j < k; ++j) sum += row[pr[f * k + j]];
            o[f] = sum;
          }
        }
      });
    });
    ctx->save_for_backward({r});
    ctx->saved_data["with_self"] = with_self;
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    const torch::Tensor r = ctx->get_saved_variables()[0];
    const bool with_self = ctx->saved_data["with_self"].toBool();
    const torch::Tensor g = grad_out[0].contiguous();
    const int64_t c = g.size(1), n = g.size(2), k = r.size(1);
    torch::Tensor gx = torch::zeros_like(g);
    const int64_t* pr = r.data_ptr<int64_t>();
    AT_DISPATCH_FLOATING_TYPES(g.scalar_type(), "meshnet2_ring_sum_backward", [&] {
      const scalar_t* pg = g.data_ptr<scalar_t>();
      scalar_t* px = gx.data_ptr<scalar_t>();
      at::parallel_for(0, c, 1, [&](int64_t begin, int64_t end) {
        for (int64_t ch = begin; ch < end; ++ch) {
          const scalar_t* grow = pg + ch * n;
          scalar_t* row = px + ch * n;
          for (int64_t f = 0; f < n; ++f) {
            if (with_self) row[f] += grow[f];
            for (int64_t j = 0; j < k; ++j) row[pr[f * k + j]] += grow[f];
          }
        }
      });
    });
    return {gx, torch::Tensor(), torch::Tensor()};
  }
};

// out[c,f] = max(x[c,f], x[c, ring[f,k]] for all k); the first maximum (the face itself, then the
// slots in order) holds it and gets its gradient, as the reference's max over the stacked values.
class RingMax : public torch::autograd::Function<RingMax> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& ring) {
    const torch::Tensor in = x.contiguous(), r = ring.contiguous();
    const int64_t c = in.size(1), n = in.size(2), k = r.size(1);
    torch::Tensor out = torch::empty_like(in);
    torch::Tensor source = torch::empty({c, n}, in.options().dtype(torch::kInt32));
    const int64_t* pr = r.data_ptr<int64_t>();
    int32_t* ps = source.data_ptr<int32_t>();
    AT_DISPATCH_FLOATING_TYPES(in.scalar_type(), "meshnet2_ring_max", [&] {
      const scalar_t* px = in.data_ptr<scalar_t>();
      scalar_t* po = out.data_ptr<scalar_t>();
      at::parallel_for(0, c, 1, [&](int64_t begin, int64_t end) {
        for (int64_t ch = begin; ch < end; ++ch) {
          const scalar_t* row = px + ch * n;
          for (int64_t f = 0; f < n; ++f) {
            int64_t best = f;
            for (int64_t j = 0; j < k; ++j) {
              const int64_t g = pr[f * k + j];
              if (row[g] > row[best]) best = g;
            }
            po[ch * n + f] = row[best];
            ps[ch * n + f] = static_cast<int32_t>(best);
          }
        }
      });
    });
    ctx->save_for_backward({source});
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    const torch::Tensor source = ctx->get_saved_variables()[0];
    const torch::Tensor g = grad_out[0].contiguous();
    const int64_t c = g.size(1), n = g.size(2);
    torch::Tensor gx = torch::zeros_like(g);
    const int32_t* ps = source.data_ptr<int32_t>();
    AT_DISPATCH_FLOATING_TYPES(g.scalar_type(), "meshnet2_ring_max_backward", [&] {
      const scalar_t* pg = g.data_ptr<scalar_t>();
      scalar_t* px = gx.data_ptr<scalar_t>();
      at::parallel_for(0, c, 1, [&](int64_t begin, int64_t end) {
        for (int64_t ch = begin; ch < end; ++ch)
          for (int64_t f = 0; f < n; ++f) px[ch * n + ps[ch * n + f]] += pg[ch * n + f];
      });
    });
    return {gx, torch::Tensor()};
  }
};

// ---- preprocessing ----------------------------------------------------------------------------

// The per-mesh ring samples, compact (the trainer keeps one per training mesh): for ring r of
// width w, the 3w slots drawn by perimeter per face (indices into the face's ring row, face-major).
// Each face's S = 4w samples are these slots, then slots 0..w-1 (the ring itself); their face ids
// come from the ring rows in forward, their barycentric weights from barycentric_weights().
struct MeshNet2Prep : ModelPrep {
  int64_t num_faces = 0;
  /// Per ring [F * 3|ring|]: the slots of the inputs' ring rows the draws picked.
  std::array<std::vector<uint8_t>, 3> drawn_slots;
  /// Per ring [F * |ring|]: entry j of the published order is slot slot_order[f * |ring| + j] of
  /// the inputs' row (the appended "every neighbour once" samples, in that order).
  std::array<std::vector<uint8_t>, 3> slot_order;
};

// splitmix64: a fixed, platform-independent generator (std:: distributions are not).
struct SplitMix64 {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

// One stream per (ring, face) for the drawn slots and one for the barycentric weights.
// tests/gen/gen_meshnet.py (texsal_samples) draws the same samples for the reference: a change to
// these draws needs new meshnet++ compatibility vectors.
constexpr uint64_t kSlotSeed = 0x6D6573686E657432ull;    // "meshnet2"
constexpr uint64_t kWeightSeed = 0x6261727963656E74ull;  // "barycent"

SplitMix64 stream(uint64_t seed, int r, int64_t face) {
  return SplitMix64{seed ^ (static_cast<uint64_t>(r) << 56) ^ static_cast<uint64_t>(face)};
}

// The reference's AlphaBetaGamma, per face index as there (not per mesh): ring r's S samples of
// faces 0..nf-1, uniform on the triangle, (1 - sqrt(u1), sqrt(u1)(1 - u2), sqrt(u1) u2) each, into
// out[nf * S * 3].
void barycentric_weights(int r, int64_t nf, int s, float* out) {
  at::parallel_for(0, nf, 1024, [&](int64_t begin, int64_t end) {
    for (int64_t f = begin; f < end; ++f) {
      SplitMix64 rng = stream(kWeightSeed, r, f);
      float* bw = out + f * s * 3;
      for (int q = 0; q < s; ++q) {
        const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
        bw[3 * q] = static_cast<float>(1.0 - r1);
        bw[3 * q + 1] = static_cast<float>(r1 * (1.0 - r2));
        bw[3 * q + 2] = static_cast<float>(r1 * r2);
      }
    }
  });
}

const std::vector<int64_t>& ring_of(const NetworkInputs& in, int r) {
  return r == 0 ? in.ring_1 : r == 1 ? in.ring_2 : in.ring_3;
}

std::string ring_name(int r) {
  return "ring_" + std::to_string(r + 1);
}

// The published preprocessing's ring rows from texsal's: ring_1 ascending; ring_2 the ring_1 rows
// of f's ring_1 faces, in that order, without f; ring_3 the ring_2 rows of f's ring_1 faces,
// without the first two occurrences of each ring_1 face. Returns, per ring, the slot of the
// inputs' row holding each entry of that order; the identity for a row the rule does not
// reproduce as a multiset (fewer or other faces: open or non-manifold meshes).
std::array<std::vector<uint8_t>, 3> published_slot_order(const NetworkInputs& in) {
  const int64_t nf = in.num_faces;
  std::array<std::vector<int64_t>, 3> pub;
  pub[0] = in.ring_1;
  for (int64_t f = 0; f < nf; ++f) std::sort(pub[0].begin() + 3 * f, pub[0].begin() + 3 * f + 3);
  pub[1].assign(static_cast<size_t>(nf * 6), -1);
  std::vector<int64_t> row;
  for (int64_t f = 0; f < nf; ++f) {
    row.clear();
    for (int k = 0; k < 3; ++k)
      for (int m = 0; m < 3; ++m) {
        const int64_t h = pub[0][3 * pub[0][3 * f + k] + m];
        if (h != f) row.push_back(h);
      }
    if (row.size() == 6) std::copy(row.begin(), row.end(), pub[1].begin() + 6 * f);
  }
  pub[2].assign(static_cast<size_t>(nf * 12), -1);
  for (int64_t f = 0; f < nf; ++f) {
    row.clear();
    for (int k = 0; k < 3; ++k) {
      const int64_t* r2 = pub[1].data() + 6 * pub[0][3 * f + k];
      row.insert(row.end(), r2, r2 + 6);
    }
    for (int k = 0; k < 3; ++k) {
      const int64_t g = pub[0][3 * f + k];
      for (int n = 0; n < 2; ++n) {
        const auto it = std::find(row.begin(), row.end(), g);
        if (it != row.end()) row.erase(it);
      }
    }
    if (row.size() == 12) std::copy(row.begin(), row.end(), pub[2].begin() + 12 * f);
  }
  std::array<std::vector<uint8_t>, 3> order;
  for (int r = 0; r < 3; ++r) {
    const int w = kRingWidth[r];
    const std::vector<int64_t>& given = ring_of(in, r);
    order[r].resize(static_cast<size_t>(nf * w));
    for (int64_t f = 0; f < nf; ++f) {
      uint8_t* out = order[r].data() + f * w;
      const int64_t* want = pub[r].data() + f * w;
      const int64_t* have = given.data() + f * w;
      bool used[12] = {};
      bool ok = true;
      for (int j = 0; j < w && ok; ++j) {
        int slot = 0;
        while (slot < w && (used[slot] || have[slot] != want[j])) ++slot;
        ok = slot < w;
        if (ok) {
          used[slot] = true;
          out[j] = static_cast<uint8_t>(slot);
        }
      }
      if (!ok)
        for (int j = 0; j < w; ++j) out[j] = static_cast<uint8_t>(j);
    }
  }
  return order;
}

}  // namespace

std::shared_ptr<const ModelPrep> prepare_meshnet2(const NetworkInputs& in, const NetworkConfig&) {
  const int64_t nf = in.num_faces;
  if (nf < 1) throw InvalidInputError("meshnet++ needs at least one face; the mesh has none");
  if (static_cast<int64_t>(in.corners.size()) != 9 * nf)
    throw InvalidInputError("meshnet++: the inputs hold " + std::to_string(in.corners.size()) +
                            " corner values for " + std::to_string(nf) + " faces (need 9 each)");
  for (int r = 0; r < 3; ++r) {
    const std::vector<int64_t>& ring = ring_of(in, r);
    if (static_cast<int64_t>(ring.size()) != kRingWidth[r] * nf)
      throw InvalidInputError("meshnet++: " + ring_name(r) + " holds " +
                              std::to_string(ring.size()) + " entries for " + std::to_string(nf) +
                              " faces (need " + std::to_string(kRingWidth[r]) + " each)");
    for (int64_t i = 0; i < static_cast<int64_t>(ring.size()); ++i)
      if (ring[i] < 0 || ring[i] >= nf)
        throw InvalidInputError("meshnet++: " + ring_name(r) + " of face " +
                                std::to_string(i / kRingWidth[r]) + " names face " +
                                std::to_string(ring[i]) + ", outside 0.." + std::to_string(nf - 1));
  }
  // A face whose ring holds only itself (an isolated triangle: texsal's rings stay on the face
  // where a walk cannot go on) has no neighbour surface to sample.
  for (int64_t f = 0; f < nf; ++f) {
    for (int r = 0; r < 3; ++r) {
      const int64_t* row = ring_of(in, r).data() + f * kRingWidth[r];
      if (std::all_of(row, row + kRingWidth[r], [&](int64_t g) { return g == f; }))
        throw InvalidInputError("meshnet++ cannot use face " + std::to_string(f) + ": its " +
                                ring_name(r) +
                                " holds only the face itself (it shares no edge "
                                "with another face: an isolated triangle), so its surface "
                                "convolution has no neighbour faces to sample; remove isolated "
                                "faces");
    }
  }

  std::vector<double> perimeter(static_cast<size_t>(nf));
  for (int64_t f = 0; f < nf; ++f) {
    const float* k = in.corners.data() + 9 * f;
    double p = 0;
    for (int a = 0; a < 3; ++a) {
      const int b = (a + 1) % 3;
      const double dx = double(k[3 * a]) - k[3 * b], dy = double(k[3 * a + 1]) - k[3 * b + 1],
                   dz = double(k[3 * a + 2]) - k[3 * b + 2];
      p += std::sqrt(dx * dx + dy * dy + dz * dz);
    }
    perimeter[f] = p;
  }

  auto prep = std::make_shared<MeshNet2Prep>();
  prep->num_faces = nf;
  prep->slot_order = published_slot_order(in);
  for (int r = 0; r < 3; ++r) {
    const int w = kRingWidth[r], drawn = (kSamplesPerNeighbor - 1) * w;
    const std::vector<int64_t>& ring = ring_of(in, r);
    std::vector<uint8_t>& slots = prep->drawn_slots[r];
    slots.resize(static_cast<size_t>(nf * drawn));
    std::vector<double> cumulative(static_cast<size_t>(w));
    for (int64_t f = 0; f < nf; ++f) {
      SplitMix64 rng = stream(kSlotSeed, r, f);
      const int64_t* row = ring.data() + f * w;
      const uint8_t* order = prep->slot_order[r].data() + f * w;
      double total = 0;
      for (int j = 0; j < w; ++j) cumulative[j] = total += perimeter[row[order[j]]];
      // By perimeter (uniformly if the ring's faces all have zero perimeter).
      for (int q = 0; q < drawn; ++q) {
        const double u = rng.uniform();
        const int j = total > 0 ? static_cast<int>(std::upper_bound(cumulative.begin(),
                                                                    cumulative.end(), u * total) -
                                                   cumulative.begin())
                                : static_cast<int>(u * w);
        slots[f * drawn + q] = order[std::min(j, w - 1)];
      }
    }
  }
  return prep;
}

namespace {

// ---- the reference's modules ----------------------------------------------------------------

class ConvSurfaceImpl : public torch::nn::Module {
 public:
  ConvSurfaceImpl(int64_t num_samples, int64_t num_kernel) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(num_samples * num_kernel));
    directions =
        register_parameter("directions", torch::empty({3, num_kernel}).uniform_(-bound, bound));
    bn = register_module("bn", BatchNorm1d(num_kernel));
  }

  // centers [1,3,N], corners [1,9,N]; faces [N*S] packed sample face ids, weights [N*S,3].
  torch::Tensor forward(const torch::Tensor& centers, const torch::Tensor& corners,
                        const torch::Tensor& faces, const torch::Tensor& weights) {
    const int64_t n = centers.size(2), s = faces.size(0) / n, m = directions.size(1);
    torch::Tensor dir;  // [N,S,3] unit directions from the face centre to its samples
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor c = centers[0].t().contiguous();  // [N,3]
      const torch::Tensor k = corners[0].t().contiguous();  // [N,9]
      torch::Tensor p = c.index_select(0, faces);
      for (int j = 0; j < 3; ++j)
        p = p + weights.select(1, j).unsqueeze(1) * k.narrow(1, 3 * j, 3).index_select(0, faces);
      dir = p.view({n, s, 3}) - c.unsqueeze(1);
      dir = dir / dir.norm(2, -1, true).clamp_min(1e-12);  // F.normalize
    }
    const torch::Tensor u = F::normalize(directions, F::NormalizeFuncOptions().p(2).dim(0));
    // The sample of the maximum per (kernel, face), without gradient: S 1x1 convolutions.
    torch::Tensor best_index;
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor by_sample = dir.permute({1, 2, 0}).contiguous();  // [S,3,N]
      const torch::Tensor kernel = u.detach().t().unsqueeze(-1);            // [M,3,1]
      torch::Tensor best;
      best_index = torch::zeros({m, n}, dir.options().dtype(torch::kLong));
      for (int64_t q = 0; q < s; ++q) {
        const torch::Tensor dot = conv1x1(by_sample[q].unsqueeze(0), kernel)[0];  // [M,N]
        if (q == 0) {
          best = dot;
          continue;
        }
        const torch::Tensor better = dot > best;
        best = torch::where(better, dot, best);
        best_index.masked_fill_(better, q);
      }
    }
    // The maximum again, with the gradient of the reference's max: dot of the chosen direction.
    const torch::Tensor rows =
        (torch::arange(n, best_index.options()).unsqueeze(0) * s + best_index).reshape({-1});
    const torch::Tensor chosen = dir.view({n * s, 3}).index_select(0, rows).view({m, n, 3});
    const torch::Tensor feature = (chosen * u.t().unsqueeze(1)).sum(-1);  // [M,N]
    return torch::relu(bn->forward(feature.unsqueeze(0)));
  }

  torch::Tensor directions;
  BatchNorm1d bn{nullptr};
};
TORCH_MODULE(ConvSurface);

// ConvFace / PsuedoConvFace: 1x1 conv, BN, ReLU of the sum of the ring neighbours' features
// (and the face's own first when `with_self`), as RingSum.
class ConvFaceImpl : public torch::nn::Module {
 public:
  ConvFaceImpl(int64_t in, int64_t out, bool with_self)
      : with_self_(with_self), conv_(Conv1dOptions(in, out, 1)), bn_(out) {
    concat_mlp = register_module("concat_mlp", Sequential(conv_, bn_, ReLU()));
  }

  // ring: [N,K] packed face ids.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& ring) {
    const torch::Tensor y = conv1x1(x, conv_->weight);  // bias added once, after the sum
    const torch::Tensor sum = RingSum::apply(y, ring, with_self_) + conv_->bias.view({1, -1, 1});
    return torch::relu(bn_->forward(sum));
  }

  Sequential concat_mlp{nullptr};

 private:
  bool with_self_;
  Conv1d conv_;  // concat_mlp's 0 and 1
  BatchNorm1d bn_;
};
TORCH_MODULE(ConvFace);

// ConvFaceBlock / PsuedoConvFaceBlock: in -> 128 -> growth, appended to the input.
class DenseBlockImpl : public torch::nn::Module {
 public:
  DenseBlockImpl(int64_t in, int64_t mid, int64_t growth, bool pseudo) {
    const char* n1 = pseudo ? "pconv_face_1" : "conv_face_1";
    const char* n2 = pseudo ? "pconv_face_2" : "conv_face_2";
    first = register_module(n1, ConvFace(in, mid, pseudo));
    second = register_module(n2, ConvFace(mid, growth, pseudo));
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& ring) {
    return torch::cat({x, second->forward(first->forward(x, ring), ring)}, 1);
  }
  ConvFace first{nullptr}, second{nullptr};
};
TORCH_MODULE(DenseBlock);

// MeshBlock (meshblock1..) / PsuedoMeshBlock (denselayer1..).
class MeshBlockImpl : public torch::nn::Module {
 public:
  MeshBlockImpl(int64_t in, int64_t num_block, int64_t mid, int64_t growth, bool pseudo) {
    for (int64_t i = 0; i < num_block; ++i) {
      const std::string name = (pseudo ? "denselayer" : "meshblock") + std::to_string(i + 1);
      blocks.push_back(register_module(name, DenseBlock(in, mid, growth, pseudo)));
      in += growth;
    }
    out_channels = in;
  }
  torch::Tensor forward(torch::Tensor x, const torch::Tensor& ring) {
    for (DenseBlock& b : blocks) x = b->forward(x, ring);
    return x;
  }
  std::vector<DenseBlock> blocks;
  int64_t out_channels = 0;
};
TORCH_MODULE(MeshBlock);

// PointDescriptor / NormalDescriptor: spatial_mlp = 1x1 conv 3 -> k, BN, ReLU.
class DescriptorImpl : public torch::nn::Module {
 public:
  explicit DescriptorImpl(int64_t k) {
    spatial_mlp = register_module("spatial_mlp", pointwise_mlp(3, k));
  }
  torch::Tensor forward(const torch::Tensor& x) { return run_pointwise(spatial_mlp, x); }
  Sequential spatial_mlp{nullptr};
};
TORCH_MODULE(Descriptor);

// The loops of the ring gathers read faces by id without bounds checks: the ids are checked here.
void check_face_ids(const torch::Tensor& ids, int64_t n, int64_t width, const char* what) {
  if (ids.dim() != 3 || ids.size(0) != 1 || ids.size(1) != n || ids.size(2) != width)
    throw Error(std::string("meshnet++: ") + what + " must be [1," + std::to_string(n) + "," +
                std::to_string(width) + "]");
  if (n > 0 && (ids.min().item<int64_t>() < 0 || ids.max().item<int64_t>() >= n))
    throw Error("meshnet++: " + std::string(what) + " holds a face id outside 0.." +
                std::to_string(n - 1));
}

class MeshNet2Impl : public SaliencyModelImpl {
 public:
  explicit MeshNet2Impl(const NetworkConfig& c) {
    const int64_t k = c.channels(64), ks = c.channels(64), mid = c.channels(128);
    const int64_t growth = c.channels(64);
    point_descriptor = register_module("point_descriptor", Descriptor(k));
    normal_descriptor = register_module("normal_descriptor", Descriptor(k));
    for (int r = 0; r < 3; ++r)
      conv_surface[r] = register_module("conv_surface_" + std::to_string(r + 1),
                                        ConvSurface(kSamplesPerNeighbor * kRingWidth[r], ks));
    int64_t in = 2 * k + 3 * ks;
    for (int b = 0; b < 3; ++b) {
      mesh_block[b] = register_module("mesh_block_" + std::to_string(b + 1),
                                      MeshBlock(in, kBlocks[b], mid, growth, b > 0));
      in = mesh_block[b]->out_channels;
    }
    stage = register_module("stage", StageFeature(c));
    head = register_module("head", per_face_head(in + stage->channels(), c));
  }

  torch::Tensor forward_batch(const ModelBatch& batch) override {
    const NetInputs& in = batch.net;
    const int64_t n = in.centers.size(2);
    check_face_ids(in.ring_1, n, 3, "ring_1");
    check_face_ids(in.ring_2, n, 6, "ring_2");
    check_face_ids(in.ring_3, n, 12, "ring_3");
    std::array<torch::Tensor, 3> faces, weights;
    packed_samples(batch, n, faces, weights);
    const std::array<torch::Tensor, 3> rings = {
        in.ring_1[0].contiguous(), in.ring_2[0].contiguous(), in.ring_3[0].contiguous()};  // [N,K]
    std::vector<torch::Tensor> parts = {point_descriptor->forward(in.centers)};
    for (int r = 0; r < 3; ++r)
      parts.push_back(conv_surface[r]->forward(in.centers, in.corners, faces[r], weights[r]));
    parts.push_back(normal_descriptor->forward(in.normals));
    torch::Tensor fea = torch::cat(parts, 1);                               // the reference's order
    fea = RingMax::apply(mesh_block[0]->forward(fea, rings[0]), rings[0]);  // MaxPoolFaceFeature
    fea = RingMax::apply(mesh_block[1]->forward(fea, rings[1]), rings[1]);
    fea = mesh_block[2]->forward(fea, rings[2]);  // [1,1024,N]
    fea = with_stage_feature(fea, stage, in);
    return run_pointwise(head, fea).squeeze(1);  // [1,N]
  }

  Descriptor point_descriptor{nullptr}, normal_descriptor{nullptr};
  std::array<ConvSurface, 3> conv_surface = {nullptr, nullptr, nullptr};
  std::array<MeshBlock, 3> mesh_block = {nullptr, nullptr, nullptr};
  StageFeature stage{nullptr};
  Sequential head{nullptr};

 private:
  // The meshes' samples: packed face ids [N*S] (from the packed ring rows) and barycentric
  // weights [N*S,3] per ring.
  static void packed_samples(const ModelBatch& batch, int64_t n,
                             std::array<torch::Tensor, 3>& faces,
                             std::array<torch::Tensor, 3>& weights) {
    const NetInputs& in = batch.net;
    std::vector<int64_t> segments = in.segments;
    if (segments.empty()) segments.push_back(n);
    if (batch.prep.size() != segments.size())
      throw Error("meshnet++: the batch has " + std::to_string(segments.size()) + " meshes but " +
                  std::to_string(batch.prep.size()) + " preprocessing records");
    std::vector<const MeshNet2Prep*> preps;
    int64_t total = 0;
    for (size_t i = 0; i < segments.size(); ++i) {
      const auto* p = dynamic_cast<const MeshNet2Prep*>(batch.prep[i].get());
      if (!p || p->num_faces != segments[i])
        throw Error("meshnet++: mesh " + std::to_string(i) +
                    " of the batch lacks "
                    "prepare_meshnet2's preprocessing for its " +
                    std::to_string(segments[i]) + " faces");
      preps.push_back(p);
      total += segments[i];
    }
    if (total != n)
      throw Error("meshnet++: the batch's segments hold " + std::to_string(total) +
                  " faces, its tensors " + std::to_string(n));
    const std::array<const torch::Tensor*, 3> ring_rows = {&in.ring_1, &in.ring_2, &in.ring_3};
    for (int r = 0; r < 3; ++r) {
      const int w = kRingWidth[r], s = kSamplesPerNeighbor * w, drawn = s - w;
      std::vector<uint8_t> slots, every;
      slots.reserve(static_cast<size_t>(n * drawn));
      every.reserve(static_cast<size_t>(n * w));
      std::vector<float> bw(static_cast<size_t>(n * s * 3));
      int64_t offset = 0;
      for (size_t i = 0; i < preps.size(); ++i) {
        const std::vector<uint8_t>& d = preps[i]->drawn_slots[r];
        slots.insert(slots.end(), d.begin(), d.end());
        const std::vector<uint8_t>& o = preps[i]->slot_order[r];
        every.insert(every.end(), o.begin(), o.end());
        barycentric_weights(r, segments[i], s, bw.data() + offset * s * 3);
        offset += segments[i];
      }
      const torch::Tensor rows = torch::arange(n, torch::kLong).unsqueeze(1) * w;  // [N,1]
      const torch::Tensor index = torch::cat(
          {rows + torch::from_blob(slots.data(), {n, drawn}, torch::kUInt8).to(torch::kLong),
           rows + torch::from_blob(every.data(), {n, w}, torch::kUInt8).to(torch::kLong)},
          1);  // [N,S] into the flattened ring rows
      const torch::Tensor flat = ring_rows[r]->reshape({-1}).cpu();
      faces[r] = flat.index_select(0, index.reshape({-1})).to(in.centers.device());
      weights[r] = torch::from_blob(bw.data(), {n * s, 3}, torch::kFloat32)
                       .to(in.centers.options(), /*non_blocking=*/false, /*copy=*/true);
    }
  }
};

}  // namespace

SaliencyModel make_meshnet2(const NetworkConfig& config) {
  return std::make_shared<MeshNet2Impl>(config);
}

}  // namespace texsal::nn
