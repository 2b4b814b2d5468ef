// State dicts of the network to and from torch.save checkpoint files (torch_archive.h), in the
// published format: parameter and buffer names as the published model's, with DataParallel's
// "module." prefix. Includes torch (through network.h): only src/texsal/nn may include this.
#pragma once

#include <string>

#include "texsal/nn/network.h"
#include "texsal/nn/torch_archive.h"

namespace texsal::nn {

/// Copies a state dict into the network (keys with or without the "module." prefix). Throws
/// InvalidInputError naming `path` and the missing, unexpected and mis-shaped keys. Returns true
/// when the keys had the prefix.
bool load_state_dict(TexMeshSaliencyNet& net, const StateDict& dict, const std::string& path);

/// The network's parameters and buffers (CPU copies, contiguous), keys prefixed with `prefix`
/// ("module." as the published training script saves them).
StateDict state_dict_of(const TexMeshSaliencyNet& net, const std::string& prefix = "module.");

torch::Tensor to_tensor(const ArchiveTensor& t);

}  // namespace texsal::nn
