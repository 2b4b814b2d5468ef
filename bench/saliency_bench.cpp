// Training-free saliency timings: `geometry` (Lee et al. 2005) and `texture` (surface colour
// contrast), each from a loaded mesh to the per-face map (topology and curvature included), on
// ToyCar (108,936 faces, glTF, 8 textures) and on a generated closed 32,868-face mesh with a
// 1024^2 texture (the published dataset's size). Goal: < 2 s each on 2 cores.
//
//   build/bench/saliency_bench [runs=5]
#include <tbb/info.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "bench_util.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/classical.h"

using namespace texsal;

namespace {

struct Timing {
  double wall = 0;  ///< median wall seconds
  double cpu = 0;   ///< median process CPU seconds (all threads)
};

// Wall time depends on what else runs on the machine; CPU time divided by the core count is what
// the wall time would be on idle cores (the parallel parts scale almost perfectly).
Timing time_method(const TexturedMesh& mesh, SaliencyMethod method, int runs, double* weight) {
  std::vector<double> cpu;
  Timing t;
  t.wall = bench::median_seconds(runs, [&] {
    const std::clock_t a = std::clock();
    const SaliencyPrediction p = predict_classical(mesh, method);
    cpu.push_back(static_cast<double>(std::clock() - a) / CLOCKS_PER_SEC);
    if (weight) *weight = p.texture_weight;
  });
  std::sort(cpu.begin(), cpu.end());
  t.cpu = cpu[cpu.size() / 2];
  return t;
}

void run(const std::string& label, const TexturedMesh& mesh, int runs, unsigned cores) {
  double weight = 0;
  const Timing g = time_method(mesh, SaliencyMethod::kGeometry, runs, nullptr);
  const Timing t = time_method(mesh, SaliencyMethod::kTexture, runs, nullptr);
  const Timing c = time_method(mesh, SaliencyMethod::kClassical, runs, &weight);
  std::printf("%s: %d faces, %d vertices\n", label.c_str(), mesh.num_faces(), mesh.num_vertices());
  std::printf("  %-28s %9s %9s %14s\n", "", "wall ms", "cpu ms", "cpu/cores ms");
  auto row = [&](const char* name, const Timing& x) {
    std::printf("  %-28s %9.1f %9.1f %14.1f%s\n", name, 1e3 * x.wall, 1e3 * x.cpu,
                1e3 * x.cpu / cores, x.cpu / cores < 2.0 ? "" : "  (over 2 s)");
  };
  row("geometry", g);
  row("texture", t);
  row("classical (both + combine)", c);
  std::printf("  classical texture weight %.3f\n", weight);
}

}  // namespace

int main(int argc, char** argv) {
  if (!bench::take_assets_flag(argc, argv)) return 2;
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  const unsigned cores = std::max(1, tbb::info::default_concurrency());
  std::printf("saliency_bench: median of %d runs, %u hardware threads, oneTBB concurrency %u\n",
              runs, std::thread::hardware_concurrency(), cores);
  run("generated closed sphere (32,868 faces, 1024^2 texture)", bench::lat_long_sphere(), runs,
      cores);
  const std::string toycar = bench::asset("gltf-sample-assets/ToyCar/glTF/ToyCar.gltf");
  if (!toycar.empty()) run("ToyCar (glTF, 8 textures)", load_mesh(toycar), runs, cores);
  return 0;
}
