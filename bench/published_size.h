// The training benches' mesh: a closed lat-long sphere of the published dataset's size (32,868
// faces at 166 segments, a 1024x1024 texture), its network inputs and a smooth target.
#pragma once

#include <vector>

#include "bench_util.h"
#include "texsal/mesh/topology.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::bench {

struct PublishedSizeSample {
  NetworkInputs inputs;
  std::vector<float> target;  ///< 0.5 + 0.4 y of each face centre
};

inline PublishedSizeSample published_size_sample(int segments = 166) {
  const TexturedMesh mesh = lat_long_sphere(segments, 100, 1024);
  PublishedSizeSample s;
  s.inputs = prepare_network_inputs(mesh, build_topology(mesh));
  s.target.resize(static_cast<size_t>(s.inputs.num_faces));
  for (size_t f = 0; f < s.target.size(); ++f)
    s.target[f] = 0.5f + 0.4f * s.inputs.centers[3 * f + 1];
  return s;
}

}  // namespace texsal::bench
