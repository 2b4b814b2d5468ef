// Loads a textured mesh, predicts its saliency with texsal's training-free method, and prints how
// much of the map its most salient tenth of the faces holds and how the texture-only map agrees.
//   saliency_summary MESH
#include <algorithm>
#include <cstdio>
#include <functional>
#include <vector>

#include <texsal/mesh/error.h>
#include <texsal/mesh/mesh_io.h>
#include <texsal/saliency/classical.h>
#include <texsal/saliency/metrics.h>
#include <texsal/version.h>

int main(int argc, char** argv) try {
  if (argc != 2) {
    std::fprintf(stderr, "usage: saliency_summary MESH\n");
    return 2;
  }
  const texsal::TexturedMesh mesh = texsal::load_mesh(argv[1]);
  const auto both = texsal::predict_classical(mesh, texsal::SaliencyMethod::kClassical);
  const auto texture = texsal::predict_classical(mesh, texsal::SaliencyMethod::kTexture);
  std::vector<float> v = both.values;
  std::sort(v.begin(), v.end(), std::greater<float>());
  double top = 0, all = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    all += v[i];
    if (i < v.size() / 10) top += v[i];
  }
  std::printf(
      "texsal %s: %d faces, texture weight %.2f; the top 10%% of faces hold %.1f%% of the "
      "saliency; CC with the texture-only map %.3f\n",
      TEXSAL_VERSION_STRING, mesh.num_faces(), both.texture_weight, 100 * top / all,
      texsal::metric_cc(both.values, texture.values).value);
} catch (const texsal::Error& e) {
  std::fprintf(stderr, "saliency_summary: %s\n", e.what());
  return 1;
}
