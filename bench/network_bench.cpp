// The published network's inference on a closed 32,868-face mesh with a 1024x1024 texture (the
// published dataset's size): the forward pass alone with per-module times, and `texsal predict`
// end to end from the mesh file to the CSV with its peak RSS. The weights are the conformance
// checkpoint (random, in the published format); speed does not depend on their values.
//
//   build/bench/network_bench [runs=5] [threads=0 (all cores)]
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "bench_util.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/nn/predictor.h"
#include "texsal/texture/network_inputs.h"

using namespace texsal;

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
  const std::string weights = bench::corpus_dir() + "/reference/spot/weights.pt";
  const std::string dir =
      (std::filesystem::temp_directory_path() / "texsal-bench-network").string();
  std::filesystem::create_directories(dir);
  const std::string mesh_path = dir + "/sphere32868.obj";
  save_mesh(bench::lat_long_sphere(), mesh_path);
  std::printf("network_bench: %u hardware threads, %d runs (median), threads=%d\n",
              std::thread::hardware_concurrency(), runs, threads);

  const TexturedMesh mesh = load_mesh(mesh_path);
  const Topology topo = build_topology(mesh);
  const NetworkInputs in = prepare_network_inputs(mesh, topo);
  for (bool fast : {true, false}) {
    nn::PredictorOptions opt;
    opt.threads = threads;
    opt.fast = fast;
    nn::SaliencyPredictor predictor(weights, opt);
    const auto first_start = std::chrono::steady_clock::now();
    predictor.predict(in);
    const double first =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - first_start).count();
    const nn::PredictTimings first_t = predictor.last_timings();
    std::vector<nn::PredictTimings> t;
    const double median = bench::median_seconds(runs, [&] {
      predictor.predict(in);
      t.push_back(predictor.last_timings());
    });
    auto med = [&](double nn::PredictTimings::*field) {
      std::vector<double> v;
      for (const auto& x : t) v.push_back(x.*field);
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    auto row = [&](const char* name, double nn::PredictTimings::*field) {
      std::printf("  %-34s %.3f s (first call %.3f s)\n", name, med(field), first_t.*field);
    };
    std::printf("%s forward, %lld faces: median %.3f s (first call %.3f s)\n",
                fast ? "fast (folded)" : "module graph", static_cast<long long>(in.num_faces),
                median, first);
    if (fast) {
      row("texture_conv (1024^2 latent map)", &nn::PredictTimings::texture_conv);
      row("patch sampling (8x8 per face)", &nn::PredictTimings::texture_patches);
      row("tex_conv on the patches", &nn::PredictTimings::tex_conv);
      row("geometry streams", &nn::PredictTimings::geometry);
      row("mesh_conv1 + mesh_conv2", &nn::PredictTimings::mesh_conv);
      row("head (fusion, concat, conv_out)", &nn::PredictTimings::head);
    }
  }

  // End to end: the CLI on the file, as a user runs it, under GNU time for its own peak RSS
  // (getrusage of children would report this process's size, inherited at fork).
  const std::string exe = TEXSAL_BINARY_PATH;
  const std::string rss_file = dir + "/time.txt";
  const std::string cmd = "/usr/bin/time -f '%M' -o '" + rss_file + "' '" + exe + "' predict '" +
                          mesh_path + "' --weights '" + weights + "' -o '" + dir + "/out.csv' " +
                          (threads > 0 ? "--threads " + std::to_string(threads) : std::string()) +
                          " 2>/dev/null";
  long peak_kb = 0;
  const double e2e = bench::median_seconds(runs, [&] {
    if (std::system(cmd.c_str()) != 0) std::printf("  texsal predict failed\n");
    FILE* fp = std::fopen(rss_file.c_str(), "r");
    long kb = 0;
    if (fp && std::fscanf(fp, "%ld", &kb) == 1) peak_kb = std::max(peak_kb, kb);
    if (fp) std::fclose(fp);
  });
  std::printf(
      "end to end (texsal predict: load, preprocess, forward, CSV): median %.3f s, "
      "peak RSS %.2f GiB\n",
      e2e, static_cast<double>(peak_kb) / (1024.0 * 1024.0));
  std::printf(
      "published Python (torch 1.13, 2 threads): 23 s/forward glibc, 5.2 s with tcmalloc, "
      "peak RSS 2.1-2.7 GiB\n");
  return 0;
}
