#include "support/test_helpers.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include <gtest/gtest.h>
#include <zlib.h>

namespace fs = std::filesystem;

namespace texsal::test {

std::string corpus_dir() {
  return TEXSAL_CORPUS_DIR;
}

std::string corpus_mesh(const std::string& rel) {
  return corpus_dir() + "/meshes/" + rel;
}

std::string reference_file(const std::string& rel) {
  return corpus_dir() + "/reference/spot/" + rel;
}

std::string gunzip_to(const std::string& gz, const std::string& out) {
  gzFile in = gzopen(gz.c_str(), "rb");
  if (!in) {
    ADD_FAILURE() << gz << ": missing; the test vectors belong to the repository";
    return "";
  }
  std::string bytes;
  char buf[1 << 16];
  int n = 0;
  while ((n = gzread(in, buf, sizeof buf)) > 0) bytes.append(buf, static_cast<size_t>(n));
  const bool ok = n == 0 && gzeof(in);
  gzclose(in);
  if (!ok || bytes.empty()) {
    ADD_FAILURE() << gz << ": not a complete gzip stream";
    return "";
  }
  return write_text(out, bytes);
}

std::string gunzip_to_temp(const std::string& gz) {
  std::string name = gz.substr(gz.find_last_of('/') + 1);
  if (name.size() > 3 && name.compare(name.size() - 3, 3, ".gz") == 0) name.resize(name.size() - 3);
  return gunzip_to(gz, temp_dir("gunzip") + "/" + name);
}

std::string reference_inputs() {
  static std::mutex mutex;
  static std::string dir;
  const std::lock_guard<std::mutex> lock(mutex);
  if (!dir.empty()) return dir;
  const std::string out = temp_dir("reference_inputs");
  for (const char* name : {"centers", "normals", "corners", "neighbors", "ring_1", "ring_2",
                           "ring_3", "uv_grid", "texture"}) {
    const std::string gz = reference_file(std::string("inputs/") + name + ".npy.gz");
    if (gunzip_to(gz, out + "/" + name + ".npy").empty()) return "";
  }
  dir = out;
  return dir;
}

std::vector<ManifestMesh> manifest_meshes() {
  std::ifstream in(corpus_dir() + "/MANIFEST.txt");
  std::vector<ManifestMesh> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cols;
    std::stringstream ss(line);
    std::string col;
    while (std::getline(ss, col, '|')) {
      const size_t a = col.find_first_not_of(' '), b = col.find_last_not_of(' ');
      cols.push_back(a == std::string::npos ? "" : col.substr(a, b - a + 1));
    }
    if (cols.size() < 7 || cols[3].empty()) continue;
    const size_t dot = cols[0].rfind('.');
    std::string ext = dot == std::string::npos ? "" : cols[0].substr(dot);
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".obj" && ext != ".gltf" && ext != ".glb") continue;
    if (cols[0].rfind("meshes/", 0) != 0) continue;
    ManifestMesh m{cols[0].substr(7), std::stol(cols[3])};
    const size_t inst = cols[6].find("inst_tris=");
    if (inst != std::string::npos) m.faces = std::stol(cols[6].substr(inst + 10));
    out.push_back(m);
  }
  return out;
}

std::string temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  const fs::path root = fs::temp_directory_path() / ("texsal-test-" + std::to_string(::getpid()));
  const fs::path dir = root / (tag + "-" + std::to_string(counter++));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string write_text(const std::string& path, const std::string& text) {
  fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool file_exists(const std::string& path) {
  return fs::exists(path);
}

std::vector<std::string> list_dir(const std::string& dir) {
  std::vector<std::string> names;
  if (!fs::exists(dir)) return names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

RunResult run_texsal(const std::string& args) {
  const std::string dir = temp_dir("run");
  const std::string out_path = dir + "/stdout", err_path = dir + "/stderr";
  const std::string cmd =
      std::string("'") + TEXSAL_BINARY + "' " + args + " >'" + out_path + "' 2>'" + err_path + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_text(out_path);
  r.err = read_text(err_path);
  return r;
}

namespace {
void add_vertex(TexturedMesh& m, double x, double y, double z) {
  m.positions.push_back(static_cast<float>(x));
  m.positions.push_back(static_cast<float>(y));
  m.positions.push_back(static_cast<float>(z));
}
void add_face(TexturedMesh& m, int a, int b, int c) {
  m.faces.insert(m.faces.end(), {a, b, c});
}
}  // namespace

TexturedMesh tetrahedron() {
  TexturedMesh m;
  add_vertex(m, 1, 1, 1);
  add_vertex(m, 1, -1, -1);
  add_vertex(m, -1, 1, -1);
  add_vertex(m, -1, -1, 1);
  add_face(m, 0, 1, 2);
  add_face(m, 0, 3, 1);
  add_face(m, 0, 2, 3);
  add_face(m, 1, 3, 2);
  m.face_materials.assign(4, kNone);
  m.source_path = "tetrahedron";
  return m;
}

TexturedMesh cube() {
  TexturedMesh m;
  for (int i = 0; i < 8; ++i) add_vertex(m, (i & 1) ? 1 : 0, (i & 2) ? 1 : 0, (i & 4) ? 1 : 0);
  // Quads (outward, counter-clockwise seen from outside), split into 2 triangles each.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int q = 0; q < 6; ++q) {
    const float u0 = static_cast<float>(q) / 6.f, u1 = static_cast<float>(q + 1) / 6.f;
    const int t = m.num_uvs();
    m.uvs.insert(m.uvs.end(), {u0, 0.f, u1, 0.f, u1, 1.f, u0, 1.f});
    add_face(m, quads[q][0], quads[q][1], quads[q][2]);
    m.face_uvs.insert(m.face_uvs.end(), {t, t + 1, t + 2});
    add_face(m, quads[q][0], quads[q][2], quads[q][3]);
    m.face_uvs.insert(m.face_uvs.end(), {t, t + 2, t + 3});
  }
  Material mat;
  mat.name = "cube";
  m.materials.push_back(mat);
  m.face_materials.assign(12, 0);
  m.source_path = "cube";
  return m;
}

TexturedMesh open_strip(int n) {
  TexturedMesh m;
  for (int i = 0; i <= n; ++i) {
    add_vertex(m, i, 0, 0);
    add_vertex(m, i, 1, 0);
    m.uvs.insert(m.uvs.end(), {static_cast<float>(i) / n, 0.f, static_cast<float>(i) / n, 1.f / n});
  }
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * i + 1, c = 2 * i + 2, d = 2 * i + 3;
    add_face(m, a, c, d);
    m.face_uvs.insert(m.face_uvs.end(), {a, c, d});
    add_face(m, a, d, b);
    m.face_uvs.insert(m.face_uvs.end(), {a, d, b});
  }
  m.face_materials.assign(2 * n, kNone);
  m.source_path = "open_strip";
  return m;
}

TexturedMesh seam_strip() {
  TexturedMesh m;
  // Face 0: (0,0) (1,0) (1,1); face 1: (0,0) (1,1) (0,1). The diagonal is shared in position but
  // each face has its own copies of the two diagonal vertices and its own UVs on them.
  add_vertex(m, 0, 0, 0);
  add_vertex(m, 1, 0, 0);
  add_vertex(m, 1, 1, 0);
  add_vertex(m, 0, 0, 0);
  add_vertex(m, 1, 1, 0);
  add_vertex(m, 0, 1, 0);
  add_face(m, 0, 1, 2);
  add_face(m, 3, 4, 5);
  m.uvs = {0.0f, 0.0f, 0.5f, 0.0f, 0.5f, 0.5f, 0.6f, 0.0f, 1.0f, 0.5f, 0.6f, 0.5f};
  m.face_uvs = {0, 1, 2, 3, 4, 5};
  m.face_materials.assign(2, kNone);
  m.source_path = "seam_strip";
  return m;
}

TexturedMesh nonmanifold_fan() {
  TexturedMesh m;
  add_vertex(m, 0, 0, 0);
  add_vertex(m, 0, 0, 1);
  add_vertex(m, 1, 0, 0);
  add_vertex(m, -1, 0.5, 0);
  add_vertex(m, -1, -0.5, 0);
  add_face(m, 0, 1, 2);
  add_face(m, 1, 0, 3);
  add_face(m, 0, 1, 4);
  m.face_materials.assign(3, kNone);
  m.source_path = "nonmanifold_fan";
  return m;
}

TexturedMesh icosphere(int level, double radius) {
  TexturedMesh m;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      mid[key] = static_cast<int>(v.size()) - 1;
      return static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> nf;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      nf.push_back({tri[0], a, c});
      nf.push_back({tri[1], b, a});
      nf.push_back({tri[2], c, b});
      nf.push_back({a, b, c});
    }
    f.swap(nf);
  }
  for (const auto& p : v) add_vertex(m, radius * p.x(), radius * p.y(), radius * p.z());
  for (const auto& tri : f) add_face(m, tri[0], tri[1], tri[2]);
  m.face_materials.assign(f.size(), kNone);
  m.source_path = "icosphere";
  return m;
}

Image make_image(int w, int h, unsigned (*rgb)(int x, int y)) {
  Image img;
  img.width = w;
  img.height = h;
  img.channels = 3;
  img.pixels.resize(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const unsigned c = rgb(x, y);
      uint8_t* p = img.pixels.data() + (static_cast<size_t>(y) * w + x) * 3;
      p[0] = (c >> 16) & 255;
      p[1] = (c >> 8) & 255;
      p[2] = c & 255;
    }
  img.name = "generated";
  return img;
}

}  // namespace texsal::test
