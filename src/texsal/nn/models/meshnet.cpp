// Placeholder until the model is written: every entry point says so.
#include "texsal/mesh/error.h"
#include "texsal/nn/model.h"

namespace texsal::nn {
SaliencyModel make_meshnet(const NetworkConfig& c) { throw Error("model " + c.model + " is not built yet"); }
}  // namespace texsal::nn
