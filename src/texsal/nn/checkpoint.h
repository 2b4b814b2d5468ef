// State dicts of the network to and from torch.save checkpoint files (torch_archive.h), in the
// published format: parameter and buffer names as the published model's, with DataParallel's
// "module." prefix. Includes torch (through network.h): only src/texsal/nn may include this.
#pragma once

#include <string>

#include "texsal/nn/network.h"
#include "texsal/nn/torch_archive.h"

namespace texsal::nn {

/// Copies a state dict into any model (keys with or without the "module." prefix). Throws
/// InvalidInputError naming `path`, the model (`what`, e.g. NetworkConfig::describe()) and the
/// missing, unexpected and mis-shaped keys. Returns true when the keys had the prefix.
bool load_state_dict(torch::nn::Module& net, const StateDict& dict, const std::string& path,
                     const std::string& what);
/// The published network: `what` is "published" or its describe().
bool load_state_dict(TexMeshSaliencyNet& net, const StateDict& dict, const std::string& path);

/// A model's parameters and buffers (CPU copies, contiguous), keys prefixed with `prefix`
/// ("module." as the published training script saves them).
StateDict state_dict_of(const torch::nn::Module& net, const std::string& prefix = "module.");
inline StateDict state_dict_of(const TexMeshSaliencyNet& net,
                               const std::string& prefix = "module.") {
  return state_dict_of(*net, prefix);
}

torch::Tensor to_tensor(const ArchiveTensor& t);

}  // namespace texsal::nn
