// texsal view at scale: the page for a 108,936-face mesh with a 2048^2 texture (ToyCar.gltf of the
// corpus, every material's base colour replaced by IridescenceLamp_BaseColor.png, 2048x2048), and
// for spot: the time to write it (median of runs), its size, and the time headless chromium takes
// to open it to the page's ready flag (web/bench/open.mjs: navigation, base64 decode, texture
// decode and upload, first frame; SwiftShader's software WebGL on this machine).
//
//   build/bench/viewer_bench [runs=5] [--assets DIR]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_util.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/viewer.h"

namespace {

void bench_page(const std::string& name, const texsal::TexturedMesh& mesh, int runs) {
  using namespace texsal;
  std::vector<render::ViewerMap> maps(2);
  maps[0].label = "height";
  maps[1].label = "index";
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    maps[0].values.push_back(mesh.position(mesh.face_vertex(f, 0)).y());
    maps[1].values.push_back(static_cast<float>(f));
  }
  render::ViewerOptions options;
  options.title = name;
  std::string html;
  const double t =
      bench::median_seconds(runs, [&] { html = render::viewer_html(mesh, maps, options); });
  const std::string out =
      (std::filesystem::temp_directory_path() / ("texsal-viewer-bench-" + name + ".html")).string();
  write_file_atomic(out, html);
  std::printf("%s: %d faces, %zu images, page %.2f MB, written in %.3f s (median of %d)\n",
              name.c_str(), mesh.num_faces(), mesh.images.size(), html.size() / 1e6, t, runs);
  std::fflush(stdout);
  const std::string cmd =
      "node \"" TEXSAL_SOURCE_DIR "/web/bench/open.mjs\" \"" + out + "\" " + std::to_string(runs);
  const int rc = std::system(cmd.c_str());
  std::filesystem::remove(out);
  if (rc != 0) std::printf("(%s: opening it in chromium failed)\n", name.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  using namespace texsal;
  if (!bench::take_assets_flag(argc, argv)) return 2;
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  const std::string car = bench::asset("gltf-sample-assets/ToyCar/glTF/ToyCar.gltf");
  const std::string tex =
      bench::asset("gltf-sample-assets/IridescenceLamp/glTF/IridescenceLamp_BaseColor.png");
  if (car.empty() || tex.empty()) return 1;
  TexturedMesh mesh = load_mesh(car);
  mesh.images.assign(1, load_image(tex));
  for (Material& m : mesh.materials) m.base_color_image = 0;
  std::printf("viewer_bench: %s with %s (%dx%d) on every material\n", car.c_str(), tex.c_str(),
              mesh.images[0].width, mesh.images[0].height);
  bench_page("toycar-2048", mesh, runs);
  bench_page("spot", load_mesh(TEXSAL_SOURCE_DIR "/data/samples/spot/spot_textured.obj"), runs);
  return 0;
}
