#include "texsal/nn/training_data.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal::nn {

namespace {

constexpr char kMagic[8] = {'T', 'X', 'S', 'L', 'C', 'A', 'C', 'H'};
constexpr uint32_t kVersion = 2;

struct Fnv {
  uint64_t h = 1469598103934665603ull;
  void add(const void* data, size_t n) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  }
  void add_file(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      add(path.string().data(), path.string().size());  // a missing file still changes the key
      return;
    }
    const std::vector<uint8_t> bytes = read_file_bytes(path.string());
    add(bytes.data(), bytes.size());
  }
};

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

// The files an OBJ references: mtllib files, and the map_* textures inside them.
std::vector<fs::path> obj_references(const fs::path& obj) {
  std::vector<fs::path> out;
  std::ifstream in(obj);
  std::string line;
  const fs::path dir = obj.parent_path();
  while (std::getline(in, line)) {
    if (line.rfind("mtllib", 0) != 0) continue;
    const fs::path mtl = dir / trim(line.substr(6));
    out.push_back(mtl);
    std::ifstream m(mtl);
    std::string l;
    while (std::getline(m, l)) {
      l = trim(l);
      if (l.rfind("map_", 0) != 0) continue;
      const size_t space = l.find_last_of(" \t");
      if (space != std::string::npos) out.push_back(mtl.parent_path() / l.substr(space + 1));
    }
  }
  return out;
}

std::vector<fs::path> gltf_references(const fs::path& gltf) {
  std::vector<fs::path> out;
  try {
    std::ifstream in(gltf);
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const char* key : {"buffers", "images"}) {
      if (!j.contains(key)) continue;
      for (const auto& e : j[key]) {
        const std::string uri = e.value("uri", std::string());
        if (!uri.empty() && uri.rfind("data:", 0) != 0) out.push_back(gltf.parent_path() / uri);
      }
    }
  } catch (const std::exception&) {
    // A broken file fails later, in load_mesh, with a proper message.
  }
  return out;
}

template <typename T>
void put(std::vector<uint8_t>& out, const T& v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

template <typename T>
void put_vector(std::vector<uint8_t>& out, const std::vector<T>& v) {
  put<uint64_t>(out, v.size());
  const auto* p = reinterpret_cast<const uint8_t*>(v.data());
  out.insert(out.end(), p, p + v.size() * sizeof(T));
}

struct Reader {
  const std::vector<uint8_t>& bytes;
  size_t pos = 0;
  template <typename T>
  bool get(T* v) {
    if (bytes.size() - pos < sizeof(T)) return false;
    std::memcpy(v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
    return true;
  }
  template <typename T>
  bool get_vector(std::vector<T>* v) {
    uint64_t n = 0;
    if (!get(&n) || n > (bytes.size() - pos) / sizeof(T)) return false;
    v->resize(n);
    std::memcpy(v->data(), bytes.data() + pos, n * sizeof(T));
    pos += n * sizeof(T);
    return true;
  }
};

}  // namespace

uint64_t mesh_content_hash(const std::string& mesh_path, const std::string& salt) {
  Fnv fnv;
  const fs::path path(mesh_path);
  fnv.add_file(path);
  const std::string ext = file_extension(mesh_path);
  std::vector<fs::path> refs;
  if (ext == ".obj") refs = obj_references(path);
  if (ext == ".gltf") refs = gltf_references(path);
  for (const fs::path& r : refs) fnv.add_file(r);
  fnv.add(salt.data(), salt.size());
  return fnv.h;
}

std::vector<uint8_t> serialize_inputs(const NetworkInputs& in) {
  std::vector<uint8_t> out(kMagic, kMagic + 8);
  put(out, kVersion);
  put(out, in.num_faces);
  put(out, in.texture_height);
  put(out, in.texture_width);
  put(out, in.texture_material);
  put(out, in.boundary_edges);
  put(out, in.nonmanifold_edges);
  put(out, in.textured_materials);
  put_vector(out, in.centers);
  put_vector(out, in.normals);
  put_vector(out, in.corners);
  put_vector(out, in.neighbors);
  put_vector(out, in.ring_1);
  put_vector(out, in.ring_2);
  put_vector(out, in.ring_3);
  put_vector(out, in.uv_grid);
  put_vector(out, in.texture);
  put_vector(out, in.colors);
  put_vector(out, in.positions);
  put_vector(out, in.areas);
  return out;
}

bool deserialize_inputs(const std::vector<uint8_t>& bytes, NetworkInputs* in) {
  if (bytes.size() < 12 || std::memcmp(bytes.data(), kMagic, 8) != 0) return false;
  Reader r{bytes, 8};
  uint32_t version = 0;
  if (!r.get(&version) || version != kVersion) return false;
  bool ok = r.get(&in->num_faces) && r.get(&in->texture_height) && r.get(&in->texture_width) &&
            r.get(&in->texture_material) && r.get(&in->boundary_edges) &&
            r.get(&in->nonmanifold_edges) && r.get(&in->textured_materials) &&
            r.get_vector(&in->centers) && r.get_vector(&in->normals) &&
            r.get_vector(&in->corners) && r.get_vector(&in->neighbors) &&
            r.get_vector(&in->ring_1) && r.get_vector(&in->ring_2) && r.get_vector(&in->ring_3) &&
            r.get_vector(&in->uv_grid) && r.get_vector(&in->texture) && r.get_vector(&in->colors) &&
            r.get_vector(&in->positions) && r.get_vector(&in->areas);
  const auto f = static_cast<size_t>(in->num_faces);
  ok = ok && r.pos == bytes.size() && in->centers.size() == 3 * f && in->normals.size() == 3 * f &&
       in->corners.size() == 9 * f && in->neighbors.size() == 3 * f && in->ring_1.size() == 3 * f &&
       in->ring_2.size() == 6 * f && in->ring_3.size() == 12 * f && in->uv_grid.size() == 243 * f &&
       in->texture.size() == static_cast<size_t>(3 * in->texture_height * in->texture_width) &&
       in->colors.size() == 3 * f && in->areas.size() == f;
  return ok;
}

SampleCache::SampleCache(std::string dir, NetworkInputOptions options)
    : dir_(std::move(dir)), options_(options) {
  std::ostringstream s;
  s << "v" << kVersion << " size " << options.texture_size << " imagenet "
    << options.imagenet_normalize << " degenerate " << options.reject_degenerate << " expand "
    << options.grid_expand;
  salt_ = s.str();
}

std::string SampleCache::cache_path(const DatasetItem& item) const {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx",
                static_cast<unsigned long long>(mesh_content_hash(item.mesh_path, salt_)));
  return (fs::path(dir_) / (item.name + "-" + hex + ".bin")).string();
}

TrainingSample SampleCache::load(const DatasetItem& item, bool* cache_hit) const {
  TrainingSample s;
  s.name = item.name;
  bool hit = false;
  std::string path;
  if (!dir_.empty()) {
    path = cache_path(item);
    std::error_code ec;
    if (fs::is_regular_file(path, ec)) hit = deserialize_inputs(read_file_bytes(path), &s.inputs);
  }
  if (!hit) {
    const TexturedMesh mesh = load_mesh(item.mesh_path);
    if (mesh.num_faces() < 1) {
      throw InvalidInputError(item.mesh_path + ": has no faces; remove it from the dataset");
    }
    const Topology topo = build_topology(mesh);
    s.inputs = prepare_network_inputs(mesh, topo, options_);
    if (!path.empty()) {
      ensure_directory(dir_);
      const std::vector<uint8_t> bytes = serialize_inputs(s.inputs);
      write_file_atomic(path, bytes.data(), bytes.size());
    }
  }
  if (cache_hit) *cache_hit = hit;
  if (!fs::exists(item.saliency_csv)) {
    throw IOError(item.saliency_csv + ": no saliency map for mesh " + item.mesh_path +
                  "; add it, or leave the mesh out (--skip-bad)");
  }
  s.target = read_face_values(item.saliency_csv, static_cast<long>(s.inputs.num_faces));
  if (!item.fixation_csv.empty()) {
    s.fixations = read_face_values(item.fixation_csv, static_cast<long>(s.inputs.num_faces));
  }
  return s;
}

}  // namespace texsal::nn
