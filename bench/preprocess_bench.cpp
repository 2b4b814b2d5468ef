// Load + topology + features, per stage, on ToyCar (108,936 faces, glTF) and on a generated closed
// 32,868-face mesh with a 1024^2 texture (the published dataset's size), saved as OBJ+PNG first so
// loading is measured from files. Prints the median of several runs per stage.
//
//   build/bench/preprocess_bench [runs=5]
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "bench_util.h"
#include "texsal/mesh/curvature.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/texture/network_inputs.h"
#include "texsal/texture/uv_grid.h"

using namespace texsal;

namespace {

void run(const std::string& label, const std::string& path, int runs) {
  TexturedMesh mesh;
  const double t_load = bench::median_seconds(runs, [&] { mesh = load_mesh(path); });
  Topology topo;
  const double t_topo = bench::median_seconds(runs, [&] { topo = build_topology(mesh); });
  Rings rings;
  const double t_rings = bench::median_seconds(runs, [&] { rings = compute_rings(topo); });
  FaceGeometry geo;
  const double t_geo =
      bench::median_seconds(runs, [&] { geo = compute_face_geometry(mesh.positions, mesh.faces); });
  Curvature curv;
  const double t_curv = bench::median_seconds(runs, [&] { curv = compute_curvature(mesh, topo); });
  std::vector<float> grid, var;
  const double t_grid = bench::median_seconds(runs, [&] { grid = compute_uv_grids(mesh); });
  const double t_var = bench::median_seconds(runs, [&] { var = face_color_variance(mesh); });
  NetworkInputOptions opt;
  opt.reject_degenerate = false;
  NetworkInputs in;
  const double t_inputs =
      bench::median_seconds(runs, [&] { in = prepare_network_inputs(mesh, topo, opt); });
  const double total = t_load + t_topo + t_rings + t_geo + t_curv + t_grid + t_var;
  std::printf("%s: %d faces, %d vertices (%d welded), %lld boundary edges\n", label.c_str(),
              mesh.num_faces(), mesh.num_vertices(), topo.weld.num_welded,
              static_cast<long long>(topo.num_boundary_edges));
  std::printf("  %-34s %9.2f ms\n", "load (parse + decode textures)", 1e3 * t_load);
  std::printf("  %-34s %9.2f ms\n", "weld + topology (edge neighbours)", 1e3 * t_topo);
  std::printf("  %-34s %9.2f ms\n", "rings 1/2/3", 1e3 * t_rings);
  std::printf("  %-34s %9.2f ms\n", "face geometry", 1e3 * t_geo);
  std::printf("  %-34s %9.2f ms\n", "curvature (Gaussian + mean)", 1e3 * t_curv);
  std::printf("  %-34s %9.2f ms\n", "uv grids 9x9", 1e3 * t_grid);
  std::printf("  %-34s %9.2f ms\n", "texture colour variance", 1e3 * t_var);
  std::printf("  %-34s %9.2f ms\n", "total (sum of the above)", 1e3 * total);
  std::printf("  %-34s %9.2f ms\n", "network inputs (rings+grids+tex)", 1e3 * t_inputs);
  std::printf("  topology + rings: %.2f ms vs published Python ~2700 ms for rings: %.0fx faster\n",
              1e3 * (t_topo + t_rings), 2.7 / (t_topo + t_rings));
}

}  // namespace

int main(int argc, char** argv) {
  if (!bench::take_assets_flag(argc, argv)) return 2;
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  std::printf("preprocess_bench: median of %d runs, %u hardware threads, single-threaded code\n",
              runs, std::thread::hardware_concurrency());
  const std::string dir = (std::filesystem::temp_directory_path() / "texsal-bench-sphere").string();
  std::filesystem::create_directories(dir);
  save_mesh(bench::lat_long_sphere(), dir + "/sphere32868.obj");
  run("generated closed sphere (OBJ + 1024^2 PNG)", dir + "/sphere32868.obj", runs);
  const std::string toycar = bench::asset("gltf-sample-assets/ToyCar/glTF/ToyCar.gltf");
  if (!toycar.empty()) run("ToyCar (glTF, 8 textures)", toycar, runs);
  return 0;
}
