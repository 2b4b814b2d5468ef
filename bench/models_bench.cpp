// Every model of the registry on one mesh of the published dataset's size (32,868 faces, a
// 1024x1024 texture): its per-mesh preprocessing, an inference forward and a training step
// (forward + backward + AdamW at batch 1, L1), medians of `repeats` runs after a warm-up, at each
// stage asked for. docs/models.md quotes the table it prints.
//
//   build/bench/models_bench [repeats=3] [threads=0 (all cores)] [stages=geometry]
//                            [models=all, comma-separated] [segments=166]
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "published_size.h"
#include "texsal/nn/network_config.h"
#include "texsal/nn/trainer.h"

using namespace texsal;

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 3;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
  const std::vector<std::string> stages = bench::split_commas(argc > 3 ? argv[3] : "geometry");
  std::vector<std::string> models =
      argc > 4 && std::string(argv[4]) != "all" ? bench::split_commas(argv[4]) : nn::model_names();
  const int segments = argc > 5 ? std::atoi(argv[5]) : 166;
  const bench::PublishedSizeSample sample = bench::published_size_sample(segments);
  const NetworkInputs& in = sample.inputs;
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
        const nn::ModelTimings t = nn::time_model(in, sample.target, c, repeats, threads);
        std::printf("| %s | %s | %lld | %.3f s | %.3f s | %.3f s |\n", model.c_str(), stage.c_str(),
                    static_cast<long long>(t.parameters), bench::median(t.prepare),
                    bench::median(t.inference), bench::median(t.step));
      } catch (const std::exception& e) {
        std::printf("| %s | %s | failed: %s | | | |\n", model.c_str(), stage.c_str(), e.what());
      }
      std::fflush(stdout);
    }
  }
  return 0;
}
