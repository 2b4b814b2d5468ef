// Placeholder until the model is written: every entry point says so.
#include "texsal/mesh/error.h"
#include "texsal/nn/model.h"

namespace texsal::nn {
SaliencyModel make_meshnet2(const NetworkConfig& c) { throw Error("model " + c.model + " is not built yet"); }
std::shared_ptr<const ModelPrep> prepare_meshnet2(const NetworkInputs&, const NetworkConfig& c) { throw Error("model " + c.model + " is not built yet"); }
}  // namespace texsal::nn
