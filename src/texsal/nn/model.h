// The model registry: every network texsal trains and predicts with, behind one interface. The
// published network ("texmeshnet", network.h) and the paper's comparison models (one file each
// under nn/models/, docs/models.md) take the same packed batch and give one value per face.
//
// Includes <torch/torch.h>: only src/texsal/nn may include this header.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "texsal/nn/model_base.h"
#include "texsal/nn/network.h"
#include "texsal/nn/network_config.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::nn {

/// The stage input shared by the comparison models (one module, not one per model): nothing at
/// "geometry"; at "color" the per-face colour encoder (FaceColorDescriptor, 3 -> 64 -> 64); at
/// "texture" the published texture alignment branch (FaceTexDescriptor, 64 per face). Its
/// per-face feature is concatenated with the model's own per-face feature before the model's head.
/// Parameter names: "FaceColor_Descriptor.*" / "FaceTex_Descriptor.*" under the model's
/// registered name for it ("stage").
class StageFeatureImpl : public torch::nn::Module {
 public:
  explicit StageFeatureImpl(const NetworkConfig& config);
  /// 0 at the geometry stage, else 64 (scaled by config.width).
  int64_t channels() const { return channels_; }
  /// [1,channels,N], or an undefined tensor at the geometry stage.
  torch::Tensor forward(const NetInputs& in);

  FaceTexDescriptor FaceTex_Descriptor{nullptr};
  FaceColorDescriptor FaceColor_Descriptor{nullptr};

 private:
  int64_t channels_ = 0;
};
TORCH_MODULE(StageFeature);

/// `feature` [1,C,N] with the stage feature appended ([1,C+S,N]); unchanged at "geometry".
torch::Tensor with_stage_feature(const torch::Tensor& feature, StageFeature& stage,
                                 const NetInputs& in);

struct ModelSpec {
  std::string name;     ///< as --model takes it
  std::string summary;  ///< one line: what it is and where it comes from
  /// Builds the model (PyTorch-default initialisation under the current torch seed).
  std::function<SaliencyModel(const NetworkConfig&)> make;
  /// Per-mesh preprocessing; empty when the model needs none. Throws InvalidInputError saying
  /// why a mesh cannot be used (e.g. "1,024 sample points need at least 1,024 faces; it has
  /// 812"); the caller prefixes the mesh's file name.
  std::function<std::shared_ptr<const ModelPrep>(const NetworkInputs&, const NetworkConfig&)>
      prepare;
};

/// Every model, in model_names() order.
const std::vector<ModelSpec>& model_registry();
/// Throws InvalidInputError listing the valid names.
const ModelSpec& find_model(const std::string& name);

/// make() of the config's model, after config.validate().
SaliencyModel make_model(const NetworkConfig& config);
/// prepare() of the config's model (nullptr when it has none).
std::shared_ptr<const ModelPrep> prepare_model_inputs(const NetworkInputs& inputs,
                                                      const NetworkConfig& config);

/// How errors name a model: "published TexMeshSaliency network", "TexMeshSaliency network
/// (geometry, width 0.5)", "pointnet model (texture)".
std::string model_title(const NetworkConfig& config);

/// Trainable parameters (requires_grad), the figure docs/models.md quotes.
int64_t count_trainable_parameters(const torch::nn::Module& model);

/// Per-face geometry used in place of a mesh's own: the trainer's rotated copies.
struct FaceGeometry {
  std::vector<float> centers, normals, corners;  ///< [F,3], [F,3], [F,9]
};

/// One packed batch (ModelBatch) of `inputs`, in order: colours at the color stage, the textures
/// (ImageNet-normalised when `normalize_texture`) and UV grids at the texture stage. `preps` holds
/// one entry per mesh or is empty (models without preprocessing); `geometry`, when given, one
/// FaceGeometry per mesh that replaces its centres, normals and corners. The tensors are copies.
/// Throws InvalidInputError for a mesh without faces, or without colours at the color stage.
ModelBatch pack_model_batch(const std::vector<const NetworkInputs*>& inputs,
                            const NetworkConfig& config, bool normalize_texture,
                            std::vector<std::shared_ptr<const ModelPrep>> preps = {},
                            const std::vector<FaceGeometry>* geometry = nullptr);

/// pack_model_batch of one mesh without augmentation (the predictor's, and the tests').
ModelBatch single_mesh_batch(const NetworkInputs& inputs, const NetworkConfig& config,
                             bool normalize_texture,
                             std::shared_ptr<const ModelPrep> prep = nullptr);

// The comparison models' constructors and preprocessing, one file each under nn/models/.
SaliencyModel make_pointnet(const NetworkConfig& config);
SaliencyModel make_pointnet2_ssg(const NetworkConfig& config);
SaliencyModel make_pointnet2_msg(const NetworkConfig& config);
SaliencyModel make_sal3d(const NetworkConfig& config);
SaliencyModel make_meshnet(const NetworkConfig& config);
SaliencyModel make_meshnet2(const NetworkConfig& config);
std::shared_ptr<const ModelPrep> prepare_pointnet2_ssg(const NetworkInputs& in,
                                                       const NetworkConfig& config);
std::shared_ptr<const ModelPrep> prepare_pointnet2_msg(const NetworkInputs& in,
                                                       const NetworkConfig& config);
std::shared_ptr<const ModelPrep> prepare_sal3d(const NetworkInputs& in,
                                               const NetworkConfig& config);
std::shared_ptr<const ModelPrep> prepare_meshnet2(const NetworkInputs& in,
                                                  const NetworkConfig& config);

}  // namespace texsal::nn
