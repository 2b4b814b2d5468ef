// Every model of the registry on one mesh of the published dataset's size (32,868 faces, a
// 1024x1024 texture): its per-mesh preprocessing, an inference forward and a training step
// (forward + backward + AdamW at batch 1, L1), medians of `repeats` runs after a warm-up, at each
// stage asked for. docs/models.md quotes the table it prints.
//
//   build/bench/models_bench [repeats=3] [threads=0 (all cores)] [stages=geometry]
//                            [models=all, comma-separated] [segments=166]
#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_util.h"
#include "texsal/mesh/topology.h"
#include "texsal/nn/network_config.h"
#include "texsal/nn/trainer.h"
#include "texsal/texture/network_inputs.h"

using namespace texsal;

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 3;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
  const std::vector<std::string> stages = split(argc > 3 ? argv[3] : "geometry");
  std::vector<std::string> models =
      argc > 4 && std::string(argv[4]) != "all" ? split(argv[4]) : nn::model_names();
  const int segments = argc > 5 ? std::atoi(argv[5]) : 166;
  const TexturedMesh mesh = bench::lat_long_sphere(segments, 100, 1024);
  const Topology topo = build_topology(mesh);
  const NetworkInputs in = prepare_network_inputs(mesh, topo);
  std::vector<float> target(static_cast<size_t>(in.num_faces));
  for (size_t f = 0; f < target.size(); ++f) target[f] = 0.5f + 0.4f * in.centers[3 * f + 1];
  std::printf(
      "models_bench: %lld faces, texture %lldx%lld, %u hardware threads, threads=%d, median of %d "
      "runs after 1 warm-up\n\n",
      static_cast<long long>(in.num_faces), static_cast<long long>(in.texture_height),
      static_cast<long long>(in.texture_width), std::thread::hardware_concurrency(), threads,
      repeats);
  std::printf(
      "| model | stage | trainable parameters | preprocessing | forward | training step |\n");
  std::printf("|---|---|---:|---:|---:|---:|\n");
  for (const std::string& model : models) {
    for (const std::string& stage : stages) {
      nn::NetworkConfig c;
      c.model = model;
      c.stage = stage;
      try {
        const nn::ModelTimings t = nn::time_model(in, target, c, repeats, threads);
        std::printf("| %s | %s | %lld | %.3f s | %.3f s | %.3f s |\n", model.c_str(), stage.c_str(),
                    static_cast<long long>(t.parameters), median(t.prepare), median(t.inference),
                    median(t.step));
      } catch (const std::exception& e) {
        std::printf("| %s | %s | failed: %s | | | |\n", model.c_str(), stage.c_str(), e.what());
      }
      std::fflush(stdout);
    }
  }
  return 0;
}
