// Saliency prediction with the published network or any comparison model (nn/model.h): load a
// checkpoint, run inference on a mesh's network inputs. Torch-free interface (pimpl), so the CLI
// does not include LibTorch.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "texsal/nn/network_config.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::nn {

struct PredictorOptions {
  std::string device = "cpu";  ///< "cpu", "cuda" or "cuda:N"
  int threads = 0;             ///< intra-op threads; 0 = the machine's hardware threads
  /// Inference with BatchNorm folded into the convolutions and the texture branch as batched
  /// GEMMs over the 9x9 patches (same outputs within float rounding). false: the module graph
  /// exactly as the published code runs it. CPU only: on CUDA the module graph always runs.
  bool fast = true;
  /// The model of a checkpoint without texsal's record (a reference implementation's
  /// torch.save(state_dict)): "" = texmeshnet. For a texsal checkpoint it must be "" or the
  /// recorded model.
  std::string model;
  /// Point models' input channels for such a checkpoint ("" = "normal").
  std::string point_features;
};

/// The preprocessing a checkpoint expects, from texsal's own checkpoints ("texsal.json" record);
/// published checkpoints get the published eval-time defaults.
struct CheckpointInfo {
  std::string path;
  bool published_format = true;  ///< keys had the DataParallel "module." prefix
  bool imagenet_normalize = false;
  std::string stage = "texture";
  int texture_size = 1024;
  NetworkConfig network;  ///< the architecture (texsal's record; published: the default)
  int64_t num_parameters = 0;
};

/// Per-module wall times of the last predict() call, in seconds (the benchmark prints them).
struct PredictTimings {
  double to_tensors = 0, texture_conv = 0, texture_patches = 0, tex_conv = 0, geometry = 0,
         mesh_conv = 0, head = 0, total = 0;
};

class SaliencyPredictor {
 public:
  /// Throws InvalidInputError naming the file for a checkpoint of another architecture (missing,
  /// unexpected and mis-shaped keys listed by name, and the model the keys belong to when they
  /// are another registered model's), a truncated or non-checkpoint file, a texsal checkpoint of
  /// another model than options.model (naming both); and Error for an unavailable device.
  SaliencyPredictor(const std::string& weights, const PredictorOptions& options = {});
  ~SaliencyPredictor();
  SaliencyPredictor(SaliencyPredictor&&) noexcept;
  SaliencyPredictor& operator=(SaliencyPredictor&&) noexcept;

  /// One value per face, in the mesh's face order: (0,1) for texmeshnet, the comparison models'
  /// outputs clamped at 0 (a saliency map is non-negative). InvalidInputError when
  /// the model's preprocessing cannot take the mesh (saying why).
  std::vector<float> predict(const NetworkInputs& inputs);

  const CheckpointInfo& info() const;
  const PredictTimings& last_timings() const;
  /// The network input options matching the checkpoint's preprocessing.
  NetworkInputOptions input_options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// True when this build of LibTorch can use CUDA.
bool cuda_available();

}  // namespace texsal::nn
