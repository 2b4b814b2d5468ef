// Point-cloud primitives (texsal/geometry/point_ops.h) at the published dataset's size: the
// 32,868 normalised face centres of tests/data/meshes/derived/ToyCar_32868.glb, as the comparison
// models see them. Google Benchmark; each case is repeated 5 times and reports mean / median /
// stddev of the wall time (ball query and kNN use the hardware threads for 2048+ queries).
//
//   build/bench/geometry_bench [--assets DIR] [--benchmark_filter=REGEX] [...]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>
#include <vector>

#include "bench_util.h"
#include "texsal/geometry/point_ops.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/mesh_io.h"

using namespace texsal;
using namespace texsal::geometry;

namespace {

/// ToyCar_32868's face centres after the network normalisation (unit ball), or empty if the mesh
/// is not in the assets folder.
const std::vector<float>& centres() {
  static const std::vector<float> c = [] {
    const std::string path = bench::asset("derived/ToyCar_32868.glb");
    if (path.empty()) return std::vector<float>{};
    LoadOptions lo;
    lo.load_images = false;
    const TexturedMesh mesh = load_mesh(path, lo);
    const std::vector<float> p =
        apply_normalization(mesh.positions, network_normalization(mesh.positions));
    return compute_face_geometry(p, mesh.faces).centers;
  }();
  return c;
}

PointsView view(const std::vector<float>& c) {
  return {c.data(), static_cast<int64_t>(c.size() / 3)};
}

std::vector<float> gather(const std::vector<float>& c, const std::vector<int64_t>& idx) {
  std::vector<float> out;
  out.reserve(3 * idx.size());
  for (int64_t i : idx) out.insert(out.end(), c.begin() + 3 * i, c.begin() + 3 * i + 3);
  return out;
}

bool have_centres(benchmark::State& state) {
  if (centres().empty()) {
    state.SkipWithError("derived/ToyCar_32868.glb not in the assets folder");
    return false;
  }
  return true;
}

void BM_Fps1024(benchmark::State& state) {
  if (!have_centres(state)) return;
  for (auto _ : state) benchmark::DoNotOptimize(farthest_point_sampling(view(centres()), 1024));
  state.counters["points"] = static_cast<double>(centres().size() / 3);
}

void BM_BallQuery1024(benchmark::State& state) {
  if (!have_centres(state)) return;
  const std::vector<float> q = gather(centres(), farthest_point_sampling(view(centres()), 1024));
  for (auto _ : state) benchmark::DoNotOptimize(ball_query(view(centres()), view(q), 0.1f, 32));
}

void BM_KdTreeBuild(benchmark::State& state) {
  if (!have_centres(state)) return;
  for (auto _ : state) {
    KdTree tree(view(centres()));
    benchmark::DoNotOptimize(tree);
  }
}

// One-shot kNN: builds the tree, then the 16 nearest of every point (itself first).
void BM_Knn16All(benchmark::State& state) {
  if (!have_centres(state)) return;
  std::vector<float> d;
  for (auto _ : state) benchmark::DoNotOptimize(knn(view(centres()), view(centres()), 16, &d));
}

// PointNet2-SSG (yanx27 pointnet2_sem_seg.py) preprocessing: SA1..SA4 FPS + ball query, then
// FP4..FP1 3-NN interpolation with squared distances, every level from the previous one.
void BM_Pointnet2SsgChain(benchmark::State& state) {
  if (!have_centres(state)) return;
  constexpr int64_t kNpoint[4] = {1024, 256, 64, 16};
  constexpr float kRadius[4] = {0.1f, 0.2f, 0.4f, 0.8f};
  for (auto _ : state) {
    std::vector<std::vector<float>> level{centres()};
    for (int s = 0; s < 4; ++s) {
      const std::vector<float>& xyz = level.back();
      std::vector<float> next = gather(xyz, farthest_point_sampling(view(xyz), kNpoint[s]));
      benchmark::DoNotOptimize(ball_query(view(xyz), view(next), kRadius[s], 32));
      level.push_back(std::move(next));
    }
    for (int s = 4; s > 0; --s) {
      benchmark::DoNotOptimize(three_nn_interpolation(view(level[s]), view(level[s - 1]), true));
    }
  }
}

void BM_Pointnet2SsgInterpolation(benchmark::State& state) {
  if (!have_centres(state)) return;
  std::vector<std::vector<float>> level{centres()};
  for (int64_t n : {1024, 256, 64, 16}) {
    level.push_back(gather(level.back(), farthest_point_sampling(view(level.back()), n)));
  }
  for (auto _ : state) {
    for (int s = 4; s > 0; --s) {
      benchmark::DoNotOptimize(three_nn_interpolation(view(level[s]), view(level[s - 1]), true));
    }
  }
}

void configure(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);
}

BENCHMARK(BM_Fps1024)->Apply(configure);
BENCHMARK(BM_BallQuery1024)->Apply(configure);
BENCHMARK(BM_KdTreeBuild)->Apply(configure);
BENCHMARK(BM_Knn16All)->Apply(configure);
BENCHMARK(BM_Pointnet2SsgChain)->Apply(configure);
BENCHMARK(BM_Pointnet2SsgInterpolation)->Apply(configure);

}  // namespace

int main(int argc, char** argv) {
  if (!bench::take_assets_flag(argc, argv)) return 2;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  std::printf("geometry_bench: %zu face centres of derived/ToyCar_32868.glb (normalised)\n",
              centres().size() / 3);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
