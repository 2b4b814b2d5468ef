// Small generated training datasets in the published layout, for the nn tests: wavy spheres
// (lat_long_sphere.h) with textures of red blobs and a target per face. Plus the trainer's
// metrics.jsonl reader. Header-only, like lat_long_sphere.h.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/textured_mesh.h"
#include "texsal/saliency/face_values.h"

namespace texsal::test {

/// Replaces m's first image by a size x size RGB texture of three red Gaussian blobs (wrapping in
/// x, centres drawn from `rng`) named tex.png; returns the redness in [0,1] per pixel, row 0 the
/// image's top row.
inline std::vector<float> paint_red_blobs(TexturedMesh* m, std::mt19937& rng, int size = 32) {
  std::uniform_real_distribution<double> u(0, 1);
  Image& img = m->images[0];
  img = Image();
  img.width = img.height = size;
  img.channels = 3;
  img.name = "tex.png";
  img.pixels.resize(static_cast<size_t>(size) * size * 3);
  double cx[3], cy[3];
  for (int k = 0; k < 3; ++k) {
    cx[k] = u(rng) * size;
    cy[k] = u(rng) * size;
  }
  std::vector<float> red(static_cast<size_t>(size) * size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      double r = 0;
      for (int k = 0; k < 3; ++k) {
        const double dx = std::min(std::abs(x - cx[k]), size - std::abs(x - cx[k]));
        r += std::exp(-(dx * dx + (y - cy[k]) * (y - cy[k])) / 18.0);
      }
      r = std::min(1.0, r);
      red[y * size + x] = static_cast<float>(r);
      uint8_t* p = &img.pixels[(y * size + x) * 3];
      p[0] = static_cast<uint8_t>(40 + 215 * r);
      p[1] = static_cast<uint8_t>(90 * (1 - r));
      p[2] = static_cast<uint8_t>(120 * (1 - r));
    }
  return red;
}

/// The value of `map` (size x size, row 0 the top) at face f's UV centroid.
inline float at_uv_centroid(const TexturedMesh& m, int f, const std::vector<float>& map,
                            int size = 32) {
  const Eigen::Vector2f uv = (m.corner_uv(f, 0) + m.corner_uv(f, 1) + m.corner_uv(f, 2)) / 3.f;
  const int x = std::clamp(static_cast<int>(uv.x() * size), 0, size - 1);
  const int y = std::clamp(static_cast<int>((1 - uv.y()) * size), 0, size - 1);
  return map[y * size + x];
}

/// Writes ROOT/MeshFile/C/<name>/<name>.obj (with its texture) and ROOT/SaliencyMap/C/<name>.csv.
inline void write_dataset_item(const std::string& root, const std::string& name,
                               const TexturedMesh& m, const std::vector<float>& target) {
  namespace fs = std::filesystem;
  const std::string dir = root + "/MeshFile/C/" + name;
  fs::create_directories(dir);
  save_mesh(m, dir + "/" + name + ".obj");
  fs::create_directories(root + "/SaliencyMap/C");
  write_face_values(root + "/SaliencyMap/C/" + name + ".csv", target);
}

/// One JSON object per non-empty line (the trainer's metrics.jsonl).
inline std::vector<nlohmann::json> read_jsonl(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

}  // namespace texsal::test
