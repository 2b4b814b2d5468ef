#include "texsal/nn/models/point_layers.h"

#include <utility>

#include "texsal/mesh/error.h"
#include "texsal/nn/models/layers.h"

namespace texsal::nn {

namespace {

torch::Tensor index_tensor(const std::vector<int64_t>& v, const torch::Device& device) {
  return torch::from_blob(const_cast<int64_t*>(v.data()), {static_cast<int64_t>(v.size())},
                          torch::kInt64)
      .to(device, /*non_blocking=*/false, /*copy=*/true);
}

torch::Tensor float_tensor(const std::vector<float>& v, const torch::Device& device) {
  return torch::from_blob(const_cast<float*>(v.data()), {static_cast<int64_t>(v.size())},
                          torch::kFloat32)
      .to(device, /*non_blocking=*/false, /*copy=*/true);
}

// Appends `local` + `offset` to `out`.
void append_offset(std::vector<int64_t>& out, const std::vector<int64_t>& local, int64_t offset) {
  out.reserve(out.size() + local.size());
  for (int64_t i : local) out.push_back(i + offset);
}

// The convolutions and BatchNorms of one MLP, registered on `convs` / `bns` under the names
// conv_name(i) / bn_name(i).
template <typename ConvName, typename BnName>
std::vector<PointConv> make_mlp(torch::nn::Module& convs, ConvName conv_name,
                                torch::nn::Module& bns, BnName bn_name, int64_t in,
                                const std::vector<int64_t>& widths, bool conv2d, bool bias) {
  std::vector<PointConv> mlp;
  for (size_t i = 0; i < widths.size(); ++i) {
    PointConv c;
    if (conv2d) {
      c.conv2d = convs.register_module(
          conv_name(i), torch::nn::Conv2d(torch::nn::Conv2dOptions(in, widths[i], 1).bias(bias)));
    } else {
      c.conv1d = convs.register_module(
          conv_name(i), torch::nn::Conv1d(torch::nn::Conv1dOptions(in, widths[i], 1).bias(bias)));
    }
    c.bn = bns.register_module(bn_name(i), torch::nn::BatchNorm1d(widths[i]));
    mlp.push_back(c);
    in = widths[i];
  }
  return mlp;
}

std::string index_name(size_t i) {
  return std::to_string(i);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Preprocessing.

std::shared_ptr<const PointHierarchy> prepare_point_hierarchy(
    const NetworkInputs& in, const std::vector<PointLevelSpec>& levels, bool squared_distance,
    const std::string& model) {
  if (levels.empty() || levels[0].points <= 0)
    throw Error("prepare_point_hierarchy: the first level must sample points");
  if (in.num_faces < levels[0].points)
    throw InvalidInputError(model + " needs at least " + std::to_string(levels[0].points) +
                            " faces for its first sampling level; this mesh has " +
                            std::to_string(in.num_faces));
  if (static_cast<int64_t>(in.centers.size()) != 3 * in.num_faces)
    throw InvalidInputError(model + ": the inputs hold " + std::to_string(in.centers.size()) +
                            " centre coordinates for " + std::to_string(in.num_faces) + " faces");

  auto h = std::make_shared<PointHierarchy>();
  h->model = model;
  h->faces = in.num_faces;
  std::vector<std::vector<float>> xyz{in.centers};  // per level, [points, 3]
  for (const PointLevelSpec& spec : levels) {
    const std::vector<float>& prev = xyz.back();
    const geometry::PointsView prev_view{prev.data(), static_cast<int64_t>(prev.size() / 3)};
    PointHierarchy::Level level;
    std::vector<float> centres;
    if (spec.points == 0) {
      level.points = 1;
      centres.assign(3, 0.f);
    } else {
      if (prev_view.size < spec.points)
        throw Error(model + ": a level of " + std::to_string(spec.points) +
                    " points cannot follow one of " + std::to_string(prev_view.size));
      level.points = spec.points;
      level.sample = geometry::farthest_point_sampling(prev_view, spec.points, 0);
      centres.reserve(3 * spec.points);
      for (int64_t i : level.sample)
        centres.insert(centres.end(), prev.begin() + 3 * i, prev.begin() + 3 * i + 3);
      const geometry::PointsView query{centres.data(), spec.points};
      for (size_t r = 0; r < spec.radii.size(); ++r)
        level.groups.push_back(
            geometry::ball_query(prev_view, query, spec.radii[r], spec.samples[r]));
    }
    h->levels.push_back(std::move(level));
    xyz.push_back(std::move(centres));
  }
  for (size_t l = 0; l < levels.size(); ++l) {
    if (levels[l].points == 0) {
      h->interpolation.emplace_back();
      continue;
    }
    const geometry::PointsView known{xyz[l + 1].data(), levels[l].points};
    const geometry::PointsView unknown{xyz[l].data(), static_cast<int64_t>(xyz[l].size() / 3)};
    h->interpolation.push_back(geometry::three_nn_interpolation(known, unknown, squared_distance));
  }
  return h;
}

// ---------------------------------------------------------------------------------------------
// Packed batches.

PackedHierarchy::PackedHierarchy(const ModelBatch& batch, const std::string& model, size_t levels) {
  const NetInputs& net = batch.net;
  const torch::Device device = net.centers.device();
  std::vector<int64_t> segments = net.segments;
  if (segments.empty()) segments.push_back(net.centers.size(2));
  if (batch.prep.size() != segments.size())
    throw Error(model + ": the batch holds " + std::to_string(segments.size()) +
                " meshes but preprocessing for " + std::to_string(batch.prep.size()));
  std::vector<const PointHierarchy*> preps;
  for (size_t m = 0; m < segments.size(); ++m) {
    const auto* p = dynamic_cast<const PointHierarchy*>(batch.prep[m].get());
    if (!p || p->model != model || p->levels.size() != levels || p->faces != segments[m])
      throw Error(model + ": mesh " + std::to_string(m) +
                  " of the batch lacks this model's preprocessing (prepare_model_inputs)");
    preps.push_back(p);
  }

  const size_t n_levels = levels + 1;
  rows_.assign(n_levels, 0);
  group_all_.assign(n_levels, false);
  sample_.resize(n_levels);
  group_.resize(n_levels);
  interp_index_.resize(n_levels);
  interp_weight_.resize(n_levels);
  mesh_of_row_.resize(n_levels);
  xyz_.resize(n_levels);
  std::vector<int64_t> mesh_of_face;
  for (size_t m = 0; m < segments.size(); ++m) {
    rows_[0] += segments[m];
    mesh_of_face.insert(mesh_of_face.end(), segments[m], static_cast<int64_t>(m));
  }
  mesh_of_row_[0] = index_tensor(mesh_of_face, device);
  xyz_[0] = net.centers[0];

  for (size_t l = 1; l < n_levels; ++l) {
    const PointHierarchy::Level& first = preps[0]->levels[l - 1];
    group_all_[l] = first.sample.empty();
    std::vector<int64_t> sample, mesh_of_row;
    std::vector<std::vector<int64_t>> groups(first.groups.size());
    int64_t prev_offset = 0;
    for (size_t m = 0; m < preps.size(); ++m) {
      const PointHierarchy::Level& level = preps[m]->levels[l - 1];
      append_offset(sample, level.sample, prev_offset);
      for (size_t r = 0; r < groups.size(); ++r)
        append_offset(groups[r], level.groups[r], prev_offset);
      mesh_of_row.insert(mesh_of_row.end(), level.points, static_cast<int64_t>(m));
      rows_[l] += level.points;
      prev_offset += l == 1 ? segments[m] : preps[m]->levels[l - 2].points;
    }
    mesh_of_row_[l] = index_tensor(mesh_of_row, device);
    if (group_all_[l]) {
      if (l == 1) throw Error(model + ": a group-all level must follow a sampled level");
      xyz_[l] = torch::zeros({3, rows_[l]}, net.centers.options());
      continue;
    }
    sample_[l] = index_tensor(sample, device);
    for (const std::vector<int64_t>& g : groups) group_[l].push_back(index_tensor(g, device));
    xyz_[l] = xyz_[l - 1].index_select(1, sample_[l]);
  }

  // Interpolation l+1 -> l: indices into level l+1 rows.
  for (size_t l = 0; l + 1 < n_levels; ++l) {
    if (group_all_[l + 1]) continue;
    std::vector<int64_t> index;
    std::vector<float> weight;
    int64_t offset = 0;
    for (const PointHierarchy* p : preps) {
      const geometry::Interpolation& in = p->interpolation[l];
      append_offset(index, in.index, offset);
      weight.insert(weight.end(), in.weight.begin(), in.weight.end());
      offset += p->levels[l].points;
    }
    interp_index_[l] = index_tensor(index, device);
    interp_weight_[l] = float_tensor(weight, device).view({1, rows_[l], 3});
  }
}

torch::Tensor PackedHierarchy::interpolate(size_t level, const torch::Tensor& coarse) const {
  // A group-all level has one row per mesh: mesh_of_row_ of the finer level picks it.
  if (group_all_[level + 1]) return coarse.index_select(1, mesh_of_row_[level]);
  const torch::Tensor picked =
      coarse.index_select(1, interp_index_[level]).view({coarse.size(0), rows_[level], 3});
  return (picked * interp_weight_[level]).sum(2);
}

// ---------------------------------------------------------------------------------------------
// Layers.

torch::Tensor pointwise_conv(const torch::Tensor& x, const torch::Tensor& weight,
                             const torch::Tensor& bias) {
  return conv1x1(x.unsqueeze(0), weight, bias).squeeze(0);
}

torch::Tensor PointConv::forward(const torch::Tensor& x) const {
  const torch::Tensor& w = conv2d ? conv2d->weight : conv1d->weight;
  const torch::Tensor& b = conv2d ? conv2d->bias : conv1d->bias;
  return torch::relu(bn.ptr()->forward(pointwise_conv(x, w, b).unsqueeze(0)).squeeze(0));
}

SetAbstractionImpl::SetAbstractionImpl(PointCode code, int64_t features, const Mlps& mlps)
    : code_(code) {
  const int64_t in = features + 3;
  if (code == PointCode::kYanx27) {
    auto convs = register_module("mlp_convs", std::make_shared<torch::nn::Module>());
    auto bns = register_module("mlp_bns", std::make_shared<torch::nn::Module>());
    mlps_.push_back(make_mlp(*convs, index_name, *bns, index_name, in, mlps.at(0), true, true));
  } else if (code == PointCode::kYanx27Msg) {
    auto conv_blocks = register_module("conv_blocks", std::make_shared<torch::nn::Module>());
    auto bn_blocks = register_module("bn_blocks", std::make_shared<torch::nn::Module>());
    for (size_t j = 0; j < mlps.size(); ++j) {
      auto convs =
          conv_blocks->register_module(index_name(j), std::make_shared<torch::nn::Module>());
      auto bns = bn_blocks->register_module(index_name(j), std::make_shared<torch::nn::Module>());
      mlps_.push_back(make_mlp(*convs, index_name, *bns, index_name, in, mlps[j], true, true));
    }
  } else {
    auto backbone = register_module("backbone", std::make_shared<torch::nn::Module>());
    auto conv_name = [](size_t i) { return "Conv" + std::to_string(i); };
    auto bn_name = [](size_t i) { return "Bn" + std::to_string(i); };
    mlps_.push_back(
        make_mlp(*backbone, conv_name, *backbone, bn_name, in, mlps.at(0), true, false));
  }
  for (const auto& mlp : mlps) out_channels_ += mlp.back();
}

torch::Tensor SetAbstractionImpl::forward(const PackedHierarchy& h, size_t level,
                                          const torch::Tensor& features) {
  const torch::Tensor& xyz = h.xyz(level - 1);
  const int64_t d = features.size(0);
  if (h.group_all(level)) {
    // One group of all the previous level's points per mesh, [xyz, features] (the centre is the
    // origin), max-pooled within each mesh.
    torch::Tensor x = torch::cat({xyz, features}, 0);
    for (const PointConv& c : mlps_[0]) x = c.forward(x);
    const int64_t meshes = h.rows(level);
    return x.view({x.size(0), meshes, h.rows(level - 1) / meshes}).amax(2);
  }
  const torch::Tensor centres = h.xyz(level).unsqueeze(2);
  const int64_t rows = h.rows(level);
  std::vector<torch::Tensor> outs;
  for (size_t i = 0; i < mlps_.size(); ++i) {
    const torch::Tensor& g = h.group(level, i);
    const int64_t k = g.size(0) / rows;
    const torch::Tensor rel = xyz.index_select(1, g).view({3, rows, k}) - centres;
    const torch::Tensor feat = features.index_select(1, g).view({d, rows, k});
    torch::Tensor x =
        code_ == PointCode::kYanx27Msg ? torch::cat({feat, rel}, 0) : torch::cat({rel, feat}, 0);
    x = x.view({d + 3, rows * k});
    for (const PointConv& c : mlps_[i]) x = c.forward(x);
    outs.push_back(x.view({x.size(0), rows, k}).amax(2));
  }
  return outs.size() == 1 ? outs[0] : torch::cat(outs, 0);
}

FeaturePropagationImpl::FeaturePropagationImpl(PointCode code, int64_t in_channels,
                                               const Widths& mlp)
    : code_(code) {
  if (code == PointCode::kFandos) {
    auto backbone = register_module("backbone", std::make_shared<torch::nn::Module>());
    auto conv_name = [](size_t i) { return "Conv_" + std::to_string(i); };
    auto bn_name = [](size_t i) { return "Bn_" + std::to_string(i); };
    mlp_ = make_mlp(*backbone, conv_name, *backbone, bn_name, in_channels, mlp, true, false);
  } else {
    auto convs = register_module("mlp_convs", std::make_shared<torch::nn::Module>());
    auto bns = register_module("mlp_bns", std::make_shared<torch::nn::Module>());
    mlp_ = make_mlp(*convs, index_name, *bns, index_name, in_channels, mlp, false, true);
  }
}

torch::Tensor FeaturePropagationImpl::forward(const PackedHierarchy& h, size_t level,
                                              const torch::Tensor& skip,
                                              const torch::Tensor& coarse) {
  torch::Tensor x = h.interpolate(level, coarse);
  if (skip.defined())
    x = code_ == PointCode::kFandos ? torch::cat({x, skip}, 0) : torch::cat({skip, x}, 0);
  for (const PointConv& c : mlp_) x = c.forward(x);
  return x;
}

torch::Tensor point_input(const NetInputs& net, int64_t channels) {
  if (channels == 3) return net.centers[0].contiguous();
  return torch::cat({net.centers[0], net.normals[0]}, 0);
}

}  // namespace texsal::nn
