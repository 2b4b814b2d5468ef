#include "texsal/nn/model.h"

#include <algorithm>

#include "texsal/mesh/error.h"

namespace texsal::nn {

namespace {

SaliencyModel make_texmeshnet(const NetworkConfig& config) {
  return std::make_shared<TexMeshSaliencyNetImpl>(config);
}

torch::Tensor copy_of(const std::vector<float>& v, c10::IntArrayRef shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32).clone();
}

torch::Tensor copy_of(const std::vector<int64_t>& v, c10::IntArrayRef shape) {
  return torch::from_blob(const_cast<int64_t*>(v.data()), shape, torch::kInt64).clone();
}

}  // namespace

StageFeatureImpl::StageFeatureImpl(const NetworkConfig& config) {
  if (config.stage == "texture") {
    FaceTex_Descriptor = register_module("FaceTex_Descriptor", FaceTexDescriptor(config));
    channels_ = FaceTex_Descriptor->out_channels;
  } else if (config.stage == "color") {
    channels_ = config.channels(64);
    FaceColor_Descriptor = register_module("FaceColor_Descriptor", FaceColorDescriptor(channels_));
  }
}

torch::Tensor StageFeatureImpl::forward(const NetInputs& in) {
  if (FaceTex_Descriptor) {
    std::vector<int64_t> segments = in.segments;
    if (segments.empty()) segments.push_back(in.uv_grid.size(1));
    std::vector<torch::Tensor> textures = in.textures;
    if (textures.empty()) textures.push_back(in.texture);
    return FaceTex_Descriptor->forward_packed(textures, in.uv_grid, segments);
  }
  if (FaceColor_Descriptor) return FaceColor_Descriptor->forward(in.colors);
  return {};
}

torch::Tensor with_stage_feature(const torch::Tensor& feature, StageFeature& stage,
                                 const NetInputs& in) {
  if (!stage || stage->channels() == 0) return feature;
  return torch::cat({feature, stage->forward(in)}, 1);
}

const std::vector<ModelSpec>& model_registry() {
  // One line per model; each model is one file under nn/models/ (docs/models.md).
  static const std::vector<ModelSpec> registry = {
      {"texmeshnet", "the published TexMeshSaliency network (Zhang et al., AAAI 2025)",
       make_texmeshnet, nullptr},
      {"pointnet", "PointNet segmentation on face centres (Qi et al. 2017; yanx27)", make_pointnet,
       nullptr},
      {"pointnet2-ssg", "PointNet++ single-scale segmentation (Qi et al. 2017; yanx27)",
       make_pointnet2_ssg, prepare_pointnet2_ssg},
      {"pointnet2-msg", "PointNet++ multi-scale segmentation (Qi et al. 2017; yanx27)",
       make_pointnet2_msg, prepare_pointnet2_msg},
      {"sal3d", "SAL3D's PointNet++ regressor (Martin et al. 2024; FandosA precursor)", make_sal3d,
       prepare_sal3d},
      {"meshnet", "MeshNet with a per-face head (Feng et al. 2019; iMoonLab)", make_meshnet,
       nullptr},
      {"meshnet++", "MeshNet++ with a per-face head (Singh et al. 2021; VimsLab)", make_meshnet2,
       prepare_meshnet2},
  };
  return registry;
}

const ModelSpec& find_model(const std::string& name) {
  for (const ModelSpec& m : model_registry())
    if (m.name == name) return m;
  std::string list;
  for (const ModelSpec& m : model_registry()) list += (list.empty() ? "" : ", ") + m.name;
  throw InvalidInputError("unknown model '" + name + "': use one of " + list);
}

SaliencyModel make_model(const NetworkConfig& config) {
  config.validate();
  return find_model(config.model).make(config);
}

std::shared_ptr<const ModelPrep> prepare_model_inputs(const NetworkInputs& inputs,
                                                      const NetworkConfig& config) {
  const ModelSpec& spec = find_model(config.model);
  if (!spec.prepare) return nullptr;
  return spec.prepare(inputs, config);
}

std::string model_title(const NetworkConfig& c) {
  if (c.model == "texmeshnet") {
    return c.is_published() ? std::string("published TexMeshSaliency network")
                            : "TexMeshSaliency network (" + c.describe() + ")";
  }
  return c.model + " model (" + c.describe().substr(c.model.size() + 2) + ")";
}

int64_t count_trainable_parameters(const torch::nn::Module& model) {
  int64_t n = 0;
  for (const torch::Tensor& p : model.parameters(true))
    if (p.requires_grad()) n += p.numel();
  return n;
}

ModelBatch pack_model_batch(const std::vector<const NetworkInputs*>& inputs,
                            const NetworkConfig& config, bool normalize_texture,
                            std::vector<std::shared_ptr<const ModelPrep>> preps,
                            const std::vector<FaceGeometry>* geometry) {
  if (inputs.empty()) throw InvalidInputError("a batch needs at least one mesh");
  if (geometry && geometry->size() != inputs.size())
    throw std::logic_error("pack_model_batch: one FaceGeometry per mesh");
  const torch::Tensor mean = torch::tensor({kImageNetMean[0], kImageNetMean[1], kImageNetMean[2]});
  const torch::Tensor stdev = torch::tensor({kImageNetStd[0], kImageNetStd[1], kImageNetStd[2]});
  std::vector<torch::Tensor> centers, normals, corners, neighbors, r1, r2, r3, grids, colors;
  ModelBatch b;
  NetInputs& x = b.net;
  int64_t offset = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    const NetworkInputs& in = *inputs[i];
    const int64_t f = in.num_faces;
    if (f < 1) throw InvalidInputError("the mesh has no faces");
    const FaceGeometry* g = geometry ? &(*geometry)[i] : nullptr;
    centers.push_back(copy_of(g ? g->centers : in.centers, {f, 3}));
    normals.push_back(copy_of(g ? g->normals : in.normals, {f, 3}));
    corners.push_back(copy_of(g ? g->corners : in.corners, {f, 9}));
    neighbors.push_back(copy_of(in.neighbors, {f, 3}) + offset);
    r1.push_back(copy_of(in.ring_1, {f, 3}) + offset);
    r2.push_back(copy_of(in.ring_2, {f, 6}) + offset);
    r3.push_back(copy_of(in.ring_3, {f, 12}) + offset);
    if (config.stage == "texture") {
      grids.push_back(copy_of(in.uv_grid, {f, 9, 9, 3}));
      torch::Tensor t = copy_of(in.texture, {1, 3, in.texture_height, in.texture_width});
      if (normalize_texture) t = (t - mean.reshape({1, 3, 1, 1})) / stdev.reshape({1, 3, 1, 1});
      x.textures.push_back(t);
    }
    if (config.stage == "color") {
      if (static_cast<int64_t>(in.colors.size()) != 3 * f)
        throw InvalidInputError("the colour stage needs per-face colours");
      torch::Tensor c = copy_of(in.colors, {f, 3});
      if (normalize_texture) c = (c - mean.reshape({1, 3})) / stdev.reshape({1, 3});
      colors.push_back(c);
    }
    x.segments.push_back(f);
    offset += f;
  }
  x.centers = torch::cat(centers).t().unsqueeze(0).contiguous();
  x.normals = torch::cat(normals).t().unsqueeze(0).contiguous();
  x.corners = torch::cat(corners).t().unsqueeze(0).contiguous();
  x.neighbors = torch::cat(neighbors).unsqueeze(0);
  x.ring_1 = torch::cat(r1).unsqueeze(0);
  x.ring_2 = torch::cat(r2).unsqueeze(0);
  x.ring_3 = torch::cat(r3).unsqueeze(0);
  if (!grids.empty()) x.uv_grid = torch::cat(grids).unsqueeze(0);
  if (x.textures.size() == 1) x.texture = x.textures[0];
  if (!colors.empty()) x.colors = torch::cat(colors).t().unsqueeze(0).contiguous();
  preps.resize(inputs.size());
  b.prep = std::move(preps);
  return b;
}

ModelBatch single_mesh_batch(const NetworkInputs& in, const NetworkConfig& config,
                             bool normalize_texture, std::shared_ptr<const ModelPrep> prep) {
  return pack_model_batch({&in}, config, normalize_texture, {std::move(prep)});
}

}  // namespace texsal::nn
