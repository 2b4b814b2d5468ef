// What the comparison-model tests share: configurations, small meshes' inputs, single and packed
// batches through the library's packer (model.h), and the reference vectors' expected outputs.
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include "texsal/mesh/topology.h"
#include "texsal/nn/model.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::nn::test_util {

inline NetworkConfig config_for(const std::string& model, const std::string& stage = "geometry",
                                double width = 1.0) {
  NetworkConfig c;
  c.model = model;
  c.stage = stage;
  c.width = width;
  return c;
}

/// The network inputs of `mesh` with a 16 x 16 texture (the geometry stages do not read it).
inline NetworkInputs inputs_of(const TexturedMesh& mesh) {
  NetworkInputOptions opt;
  opt.texture_size = 16;
  return prepare_network_inputs(mesh, build_topology(mesh), opt);
}

/// One mesh with the model's preprocessing.
inline ModelBatch batch_of(const NetworkInputs& in, const NetworkConfig& config) {
  return single_mesh_batch(in, config, false, prepare_model_inputs(in, config));
}

/// Two meshes packed into one batch (NetInputs::segments), each with the model's preprocessing.
inline ModelBatch packed_batch_of(const NetworkInputs& a, const NetworkInputs& b,
                                  const NetworkConfig& config) {
  return pack_model_batch({&a, &b}, config, false,
                          {prepare_model_inputs(a, config), prepare_model_inputs(b, config)});
}

/// A reference vector's expected.csv: one value per line.
inline std::vector<double> read_column(const std::string& path) {
  std::ifstream f(path);
  std::vector<double> v;
  double x;
  while (f >> x) v.push_back(x);
  return v;
}

}  // namespace texsal::nn::test_util
