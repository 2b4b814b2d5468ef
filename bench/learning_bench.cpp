// Learning, not just running: two generated datasets whose ground truth is a known function of
// the input, held-out test meshes, short CPU trainings (nn::train, the real trainer), test CC.
//  - "curvature": bumpy spheres (random Gaussian bumps per mesh), target = the face's signed mean
//    curvature (mesh/curvature.h) smoothed over its neighbours, scaled per mesh to [0,1] between
//    its 5th and 95th percentiles; plain texture.
//  - "texture": the same kind of shapes with textures of random hard-edged discs; target = the
//    colour edge strength (Sobel of the luminance, blurred) at the face's UV centroid, which the
//    geometry cannot tell.
// Runs: meshnet, pointnet2-ssg and texmeshnet at the geometry stage on "curvature"; texmeshnet at
// the geometry and texture stages on "texture". Prints one line per run (train loss first/last,
// test CC, SIM, KLD, SE, seconds) and a Markdown table at the end.
//
//   build/bench/learning_bench [epochs=150] [meshes=20] [runs=all: name,name,...] [dir=/tmp/...]
//                              [threads=0]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench_util.h"
#include "texsal/mesh/curvature.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/nn/trainer.h"
#include "texsal/saliency/face_values.h"

using namespace texsal;
namespace fs = std::filesystem;

namespace {

constexpr int kTex = 128;

// Gaussian bumps on the unit directions of a lat-long sphere (about 2.4k faces).
TexturedMesh bumpy_sphere(std::mt19937& rng, int segments) {
  TexturedMesh m = bench::lat_long_sphere(segments, segments / 2 + 4, kTex);
  std::uniform_real_distribution<double> u(-1, 1), a(0.08, 0.3), w(0.15, 0.45);
  const int bumps = 5;
  std::vector<Eigen::Vector3d> c(bumps);
  std::vector<double> amp(bumps), width(bumps);
  for (int k = 0; k < bumps; ++k) {
    Eigen::Vector3d d(u(rng), u(rng), u(rng));
    c[k] = d.normalized();
    amp[k] = a(rng) * (u(rng) < 0 ? -0.5 : 1);
    width[k] = w(rng);
  }
  for (size_t v = 0; v < m.positions.size() / 3; ++v) {
    Eigen::Vector3d p(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]);
    const Eigen::Vector3d d = p.normalized();
    double r = 1;
    for (int k = 0; k < bumps; ++k)
      r += amp[k] * std::exp(-(d - c[k]).squaredNorm() / (width[k] * width[k]));
    p = d * r;
    for (int i = 0; i < 3; ++i) m.positions[3 * v + i] = static_cast<float>(p[i]);
  }
  return m;
}

// A texture of random hard-edged discs; returns its luminance.
std::vector<float> disc_texture(std::mt19937& rng, Image* img) {
  std::uniform_real_distribution<double> u(0, 1);
  *img = Image();
  img->width = img->height = kTex;
  img->channels = 3;
  img->name = "tex.png";
  img->pixels.assign(kTex * kTex * 3, 0);
  std::vector<float> lum(kTex * kTex, 0.5f);
  for (int i = 0; i < kTex * kTex; ++i)
    for (int ch = 0; ch < 3; ++ch) img->pixels[3 * i + ch] = 128;
  for (int d = 0; d < 14; ++d) {
    const double cx = u(rng) * kTex, cy = u(rng) * kTex, r = 4 + u(rng) * 14;
    const uint8_t col[3] = {static_cast<uint8_t>(255 * u(rng)), static_cast<uint8_t>(255 * u(rng)),
                            static_cast<uint8_t>(255 * u(rng))};
    for (int y = 0; y < kTex; ++y)
      for (int x = 0; x < kTex; ++x) {
        const double dx = std::min(std::abs(x - cx), kTex - std::abs(x - cx)), dy = y - cy;
        if (dx * dx + dy * dy > r * r) continue;
        for (int ch = 0; ch < 3; ++ch) img->pixels[3 * (y * kTex + x) + ch] = col[ch];
      }
  }
  for (int i = 0; i < kTex * kTex; ++i) {
    const uint8_t* p = &img->pixels[3 * i];
    lum[i] = (0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]) / 255.f;
  }
  return lum;
}

// Sobel magnitude of `lum` (wrapping in x), then a 5x5 box blur.
std::vector<float> edge_strength(const std::vector<float>& lum) {
  auto at = [&](int x, int y) {
    x = (x % kTex + kTex) % kTex;
    y = std::clamp(y, 0, kTex - 1);
    return lum[y * kTex + x];
  };
  std::vector<float> g(kTex * kTex), out(kTex * kTex);
  for (int y = 0; y < kTex; ++y)
    for (int x = 0; x < kTex; ++x) {
      const float gx = at(x + 1, y - 1) + 2 * at(x + 1, y) + at(x + 1, y + 1) - at(x - 1, y - 1) -
                       2 * at(x - 1, y) - at(x - 1, y + 1);
      const float gy = at(x - 1, y + 1) + 2 * at(x, y + 1) + at(x + 1, y + 1) - at(x - 1, y - 1) -
                       2 * at(x, y - 1) - at(x + 1, y - 1);
      g[y * kTex + x] = std::sqrt(gx * gx + gy * gy);
    }
  for (int y = 0; y < kTex; ++y)
    for (int x = 0; x < kTex; ++x) {
      float s = 0;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx)
          s += g[std::clamp(y + dy, 0, kTex - 1) * kTex + ((x + dx) % kTex + kTex) % kTex];
      out[y * kTex + x] = s / 25;
    }
  return out;
}

void scale_to_unit(std::vector<float>* v) {
  std::vector<float> s = *v;
  std::sort(s.begin(), s.end());
  const float hi = std::max(1e-6f, s[s.size() * 95 / 100]);
  for (float& x : *v) x = 0.02f + 0.96f * std::min(1.f, x / hi);
}

// ROOT/MeshFile/C/meshNN/meshNN.obj + SaliencyMap/C/meshNN.csv; the last 20 % are the test split.
std::string make_dataset(const std::string& root, const std::string& kind, int n) {
  std::mt19937 rng(kind == "curvature" ? 101 : 202);
  for (int i = 0; i < n; ++i) {
    TexturedMesh m = bumpy_sphere(rng, 40 + 2 * (i % 4));
    std::vector<float> target(m.num_faces());
    if (kind == "curvature") {
      // Signed mean curvature, smoothed over edge neighbours (8 passes): high on bump tops, low
      // in dents and at bump feet; the sphere's own 1/r is a constant offset CC ignores.
      const Topology topo = build_topology(m);
      const Curvature c = compute_curvature(m, topo);
      std::vector<float> h = c.face_mean;
      for (int pass = 0; pass < 8; ++pass) {
        std::vector<float> next(h.size());
        for (int f = 0; f < m.num_faces(); ++f) {
          float sum = h[f];
          int count = 1;
          for (int k = 0; k < 3; ++k) {
            const int32_t g = topo.edge_neighbors[3 * f + k];
            if (g >= 0 && g != f) {
              sum += h[g];
              ++count;
            }
          }
          next[f] = sum / count;
        }
        h.swap(next);
      }
      std::vector<float> sorted = h;
      std::sort(sorted.begin(), sorted.end());
      const float lo = sorted[sorted.size() / 20];
      for (int f = 0; f < m.num_faces(); ++f) target[f] = std::max(0.f, h[f] - lo);
      m.images[0].name = "tex.png";
    } else {
      const std::vector<float> lum = disc_texture(rng, &m.images[0]);
      const std::vector<float> edges = edge_strength(lum);
      for (int f = 0; f < m.num_faces(); ++f) {
        const Eigen::Vector2f uv =
            (m.corner_uv(f, 0) + m.corner_uv(f, 1) + m.corner_uv(f, 2)) / 3.f;
        const int x = std::clamp(static_cast<int>(uv.x() * kTex), 0, kTex - 1);
        const int y = std::clamp(static_cast<int>((1 - uv.y()) * kTex), 0, kTex - 1);
        target[f] = edges[y * kTex + x];
      }
    }
    scale_to_unit(&target);
    char name[16];
    std::snprintf(name, sizeof name, "mesh%02d", i);
    fs::create_directories(root + "/MeshFile/C/" + name);
    save_mesh(m, root + "/MeshFile/C/" + name + "/" + name + ".obj");
    fs::create_directories(root + "/SaliencyMap/C");
    write_face_values(root + "/SaliencyMap/C/" + std::string(name) + ".csv", target);
  }
  return root;
}

struct Run {
  std::string name, dataset, model, stage;
  double width;
};

}  // namespace

int main(int argc, char** argv) {
  const int epochs = argc > 1 ? std::atoi(argv[1]) : 150;
  const int meshes = argc > 2 ? std::atoi(argv[2]) : 20;
  const std::string only = argc > 3 ? argv[3] : "all";
  const std::string dir =
      argc > 4 ? argv[4] : (fs::temp_directory_path() / "texsal_learning").string();
  const int threads = argc > 5 ? std::atoi(argv[5]) : 0;
  const std::vector<Run> runs = {
      {"meshnet-geometry-curvature", "curvature", "meshnet", "geometry", 0.5},
      {"pointnet2-ssg-geometry-curvature", "curvature", "pointnet2-ssg", "geometry", 1.0},
      {"texmeshnet-geometry-curvature", "curvature", "texmeshnet", "geometry", 0.5},
      {"texmeshnet-geometry-texture", "texture", "texmeshnet", "geometry", 0.5},
      {"texmeshnet-texture-texture", "texture", "texmeshnet", "texture", 0.5},
  };
  std::printf("learning_bench: %d meshes per dataset (80 %% train, 20 %% test), %d epochs, %s\n",
              meshes, epochs, dir.c_str());
  std::string table =
      "| run | model | stage | dataset | width | loss first -> last | test CC | SIM | "
      "KLD | SE | seconds |\n|---|---|---|---|---|---|---:|---:|---:|---:|---:|\n";
  for (const Run& r : runs) {
    if (only != "all" && ("," + only + ",").find("," + r.name + ",") == std::string::npos) continue;
    const std::string root = dir + "/" + r.dataset;
    if (!fs::exists(root + "/SaliencyMap")) make_dataset(root, r.dataset, meshes);
    nn::TrainOptions o;
    o.dataset_root = root;
    o.run_dir = dir + "/runs/" + r.name;
    fs::remove_all(o.run_dir);
    o.cache_dir = dir + "/cache";
    o.network.model = r.model;
    o.network.stage = r.stage;
    o.network.width = r.width;
    o.epochs = epochs;
    o.lr = 3e-3;
    o.schedule = "cosine";
    o.cosine_t_max = epochs;
    o.kld_weight = r.model == "texmeshnet" ? 0.2 : 0;
    o.texture_size = kTex;
    o.validation_fraction = 0;
    o.checkpoint_every = 0;
    o.seed = 1;
    o.threads = threads;
    o.batch_size = 2;
    const auto start = std::chrono::steady_clock::now();
    nn::TrainResult res;
    try {
      res = nn::train(o);
    } catch (const std::exception& e) {
      std::printf("%s: failed: %s\n", r.name.c_str(), e.what());
      continue;
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto& m = res.test.mean;
    char line[512];
    std::snprintf(line, sizeof line,
                  "| %s | %s | %s | %s | %g | %.4f -> %.4f | %.3f | %.3f | %.3f | %.4f | %.0f |\n",
                  r.name.c_str(), r.model.c_str(), r.stage.c_str(), r.dataset.c_str(), r.width,
                  res.history.front().train_loss, res.history.back().train_loss, m.cc.value,
                  m.sim.value, m.kld.value, m.se_pooled, secs);
    std::printf("%s", line);
    std::fflush(stdout);
    table += line;
  }
  std::printf("\n%s", table.c_str());
  return 0;
}
