// texsal render's ray tracer: one 1024x1024 frame of a 32,868-face mesh (the published dataset's
// face count: ToyCar_32868.glb of the corpus, 3 materials, 1024^2 and 512^2 textures), per mode,
// on 1 thread and on all cores; the median of `runs` frames after one warm-up. The scene build
// (Embree BVH, smooth normals) is timed on its own. Values: the faces' centroid heights.
//
//   build/bench/render_bench [runs=5] [size=1024] [--assets DIR]
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "bench_util.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/renderer.h"

int main(int argc, char** argv) {
  using namespace texsal;
  if (!bench::take_assets_flag(argc, argv)) return 2;
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  const int size = argc > 2 ? std::atoi(argv[2]) : 1024;
  const std::string path = bench::asset("derived/ToyCar_32868.glb");
  if (path.empty()) return 1;
  const TexturedMesh mesh = load_mesh(path);
  std::vector<float> values(mesh.num_faces());
  for (int32_t f = 0; f < mesh.num_faces(); ++f)
    values[f] =
        (mesh.position(mesh.face_vertex(f, 0)).y() + mesh.position(mesh.face_vertex(f, 1)).y() +
         mesh.position(mesh.face_vertex(f, 2)).y()) /
        3;
  const double build = bench::median_seconds(runs, [&] { render::Renderer r(mesh); });
  const render::Renderer renderer(mesh);
  const render::Camera camera = render::orbit_camera(renderer.sphere(), {}, 1.0);
  std::printf("render_bench: %s, %d faces, %dx%d, median of %d frames, %u hardware threads\n",
              path.c_str(), mesh.num_faces(), size, size, runs,
              std::thread::hardware_concurrency());
  std::printf("scene build (BVH + normals): %.3f s\n\n", build);
  std::printf("| mode | smooth | threads | frame | covered |\n|---|---|---:|---:|---:|\n");
  const struct {
    const char* name;
    render::Shading mode;
    bool smooth;
  } modes[] = {{"heat", render::Shading::kHeat, false},
               {"heat", render::Shading::kHeat, true},
               {"textured", render::Shading::kTextured, false},
               {"blend", render::Shading::kBlend, false}};
  for (const auto& m : modes) {
    for (const int threads : {1, 0}) {
      render::RenderOptions o;
      o.width = o.height = size;
      o.mode = m.mode;
      o.smooth_heat = m.smooth;
      o.threads = threads;
      render::Frame frame = renderer.render(camera, o, &values);  // warm-up
      const double t =
          bench::median_seconds(runs, [&] { frame = renderer.render(camera, o, &values); });
      std::printf("| %s | %s | %s | %.3f s | %.1f%% |\n", m.name, m.smooth ? "yes" : "no",
                  threads == 0 ? "all" : "1", t, 100.0 * frame.covered_pixels / (size * size));
    }
  }
  return 0;
}
