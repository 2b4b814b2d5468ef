#include "texsal/mesh/gltf_io.h"

// The Debian libtinygltf is built with its stb image loader and the default file system callbacks;
// none of the TINYGLTF_NO_* macros change a struct layout, so the header is included as is.
// We replace the image loader (keep the encoded bytes, decode with texsal::decode_image) and the
// file system callbacks (no shell expansion of URIs, no search in the current directory).
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>
#include <utility>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/image.h"

namespace texsal {

namespace {

namespace fs = std::filesystem;
using Mat4 = Eigen::Matrix4d;

constexpr size_t kMaxAccessorCount = size_t{1} << 31;  // elements; keeps every offset in 64 bits
constexpr int kMaxNodeDepth = 1024;

std::string num(size_t v) {
  return std::to_string(v);
}
std::string num(int v) {
  return std::to_string(v);
}

/// tinygltf's multi-line err/warn text as one line.
std::string one_line(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\n' || c == '\r') {
      while (!out.empty() && out.back() == ' ') out.pop_back();
      if (!out.empty() && out.back() != ';') out += "; ";
    } else {
      out += c;
    }
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ';')) out.pop_back();
  return out;
}

std::string percent_decode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

// ---- tinygltf callbacks ------------------------------------------------------------------------

struct FsContext {
  std::string base_prefix;  ///< absolute folder of the glTF file, with a trailing '/'
};

bool fs_file_exists(const std::string& path, void* user) {
  const auto* ctx = static_cast<const FsContext*>(user);
  // tinygltf looks in the glTF's folder and then in the current directory: only the former counts.
  if (path.compare(0, ctx->base_prefix.size(), ctx->base_prefix) != 0) return false;
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

std::string fs_expand(const std::string& path, void*) {
  return path;
}  // no wordexp() on URIs

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void*) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (err) *err = std::strerror(errno);
    return false;
  }
  out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (in.bad()) {
    if (err) *err = "read failed";
    return false;
  }
  return true;
}

bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "texsal does not write through tinygltf's file callbacks";
  return false;
}

/// Keeps the encoded bytes of images given by URI (external file or data URI) in Image::image.
/// Images in buffer views are left alone: tinygltf hands us a pointer computed from an unchecked
/// offset, so they are read later, after the view has been bounds-checked.
bool keep_encoded_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                        const unsigned char* bytes, int size, void*) {
  if (image->bufferView < 0 && bytes && size > 0) image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

// ---- accessors ---------------------------------------------------------------------------------

int num_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    case TINYGLTF_TYPE_MAT2:
      return 4;
    case TINYGLTF_TYPE_MAT3:
      return 9;
    case TINYGLTF_TYPE_MAT4:
      return 16;
    default:
      return 0;
  }
}

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return "SCALAR";
    case TINYGLTF_TYPE_VEC2:
      return "VEC2";
    case TINYGLTF_TYPE_VEC3:
      return "VEC3";
    case TINYGLTF_TYPE_VEC4:
      return "VEC4";
    case TINYGLTF_TYPE_MAT2:
      return "MAT2";
    case TINYGLTF_TYPE_MAT3:
      return "MAT3";
    case TINYGLTF_TYPE_MAT4:
      return "MAT4";
    default:
      return "unknown";
  }
}

size_t component_size(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;  // DOUBLE is a tinygltf extension, not glTF 2.0
  }
}

template <typename T>
T load_le(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // unaligned-safe; glTF is little-endian like every texsal target
  return v;
}

/// One component, normalised as glTF 2.0 section 3.11 says when `normalized`.
double decode_component(const uint8_t* p, int component_type, bool normalized) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const double v = load_le<int8_t>(p);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const double v = load_le<uint8_t>(p);
      return normalized ? v / 255.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      const double v = load_le<int16_t>(p);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const double v = load_le<uint16_t>(p);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT:
      return load_le<int32_t>(p);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return load_le<uint32_t>(p);
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return load_le<float>(p);
    default:
      return 0.0;
  }
}

struct AccessorValues {
  size_t count = 0;
  int components = 0;
  std::vector<double> values;  ///< count x components, normalised
  double at(size_t i, int c) const { return values[i * components + c]; }
};

/// The accessor index of the primitive's attribute `name`, or -1 if it has none.
int attribute_index(const tinygltf::Primitive& prim, const std::string& name) {
  auto it = prim.attributes.find(name);
  return it == prim.attributes.end() ? -1 : it->second;
}

WrapMode wrap_mode(int gl) {
  switch (gl) {
    case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE:
      return WrapMode::kClampToEdge;
    case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT:
      return WrapMode::kMirroredRepeat;
    default:
      return WrapMode::kRepeat;
  }
}

int gl_wrap(WrapMode mode) {
  switch (mode) {
    case WrapMode::kClampToEdge:
      return TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    case WrapMode::kMirroredRepeat:
      return TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT;
    default:
      return TINYGLTF_TEXTURE_WRAP_REPEAT;
  }
}

/// glTF KHR_texture_transform (defined on v-down coordinates) -> texsal UvTransform (v up): the
/// conjugate by v -> 1 - v. Rotation and scale are unchanged; the offset becomes
/// (ox + sin(r) sy, 1 - oy - cos(r) sy). See gltf_io.h.
UvTransform uv_transform_from_gltf(double ox, double oy, double rotation, double sx, double sy) {
  UvTransform t;
  const double c = std::cos(rotation), s = std::sin(rotation);
  t.offset = {static_cast<float>(ox + s * sy), static_cast<float>(1.0 - oy - c * sy)};
  t.scale = {static_cast<float>(sx), static_cast<float>(sy)};
  t.rotation = static_cast<float>(rotation);
  return t;
}

/// Inverse of uv_transform_from_gltf: returns glTF offset (ox, oy).
std::array<double, 2> gltf_offset_from_uv_transform(const UvTransform& t) {
  const double c = std::cos(t.rotation), s = std::sin(t.rotation);
  const double sy = t.scale[1];
  return {t.offset[0] - s * sy, 1.0 - t.offset[1] - c * sy};
}

// ---- loader ------------------------------------------------------------------------------------

class GltfLoader {
 public:
  GltfLoader(const std::string& path, const LoadOptions& options)
      : path_(path), options_(options) {}

  TexturedMesh load();

 private:
  struct Instance {
    int node;
    int mesh;
    Mat4 world;
  };

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InvalidInputError(path_ + ": " + where + ": " + what);
  }
  void warn(const std::string& message) {
    if (warned_.insert(message).second)
      std::cerr << "warning: " << path_ << ": " << message << "\n";
  }

  void parse();
  void check_extensions();
  void build_parents();
  Mat4 local_matrix(int node) const;
  Mat4 global_matrix(int node) const;
  void collect(int node, const Mat4& parent, int depth, std::vector<char>& on_path,
               std::vector<Instance>& out) const;
  std::vector<Instance> collect_instances();
  void build_materials(const std::vector<char>& used);
  int load_image(int gltf_image, const std::string& user, bool required);
  int default_material();
  /// Appends one primitive of one instance to mesh_ (positions, UVs, colours, faces in index
  /// order); skips point/line primitives. The declarations below are its steps, in run order.
  void emit_primitive(const Instance& inst, size_t prim_index);

  /// Per vertex of a primitive: world position (#V x 3) and whether its transform mirrors.
  struct WorldVertices {
    std::vector<double> xyz;
    std::vector<char> mirrored;
  };
  /// POSITION, checked to be a finite VEC3 accessor.
  AccessorValues read_positions(const tinygltf::Primitive& prim, const std::string& where) const;
  /// Throws unless accessor values `a` (attribute `what`) have one element per vertex (nv).
  void check_count(const AccessorValues& a, size_t nv, const std::string& where,
                   const std::string& what) const;
  /// Adds the POSITION morph targets at their default weights (node weights override mesh's).
  void apply_morph_targets(const Instance& inst, const tinygltf::Primitive& prim,
                           const std::string& where, AccessorValues& pos) const;
  /// The instance's world matrix, or rest-pose skinning (the skinned node's own transform
  /// ignored, glTF 2.0 section 3.7.3.3), applied to pos; throws if a result is not finite.
  WorldVertices world_vertices(const Instance& inst, const tinygltf::Primitive& prim,
                               const std::string& where, const AccessorValues& pos) const;
  /// Sets vertex i of `world` to m * pos[i] and its mirrored flag to det(m) < 0.
  static void set_world_vertex(const Mat4& m, const AccessorValues& pos, size_t i,
                               WorldVertices& world);
  /// Per joint of skin `skin_index`: the joint node's global matrix * its inverse bind matrix.
  std::vector<Mat4> joint_matrices(int skin_index) const;
  /// Per vertex: the weight-normalised blend of joint matrices over every JOINTS_n/WEIGHTS_n
  /// set, or the instance's world matrix for a vertex without positive weights.
  std::vector<Mat4> skin_matrices(const Instance& inst, const tinygltf::Primitive& prim,
                                  const std::string& where, size_t nv) const;
  /// Adds weight * joint matrix of one JOINTS_set/WEIGHTS_set pair to blend, weight to total.
  void add_joint_weights(int joints_index, int weights_index, int set, int skin,
                         const std::vector<Mat4>& joint, const std::string& where,
                         std::vector<Mat4>& blend, std::vector<double>& total) const;
  /// The indices (or 0..nv-1 without an indices accessor), each checked to be < nv.
  std::vector<uint32_t> primitive_indices(const tinygltf::Primitive& prim, const std::string& where,
                                          size_t nv) const;
  /// Triangles of a TRIANGLES / STRIP / FAN index list in index order (strip and fan triangles
  /// that repeat an index dropped); warns about trailing TRIANGLES indices.
  std::vector<std::array<uint32_t, 3>> triangulate(const std::vector<uint32_t>& idx, int mode,
                                                   const std::string& where);
  /// The primitive's material (checked), or the "default" one; *set = the TEXCOORD_n it uses.
  int primitive_material(const tinygltf::Primitive& prim, const std::string& where, int* set);
  /// Appends TEXCOORD_set (v flipped to point up) to mesh_.uvs; returns its first uv index.
  int32_t append_uvs(int uv_index, int set, const std::string& where, size_t nv);
  /// Appends COLOR_0 (clamped to [0, 1], alpha dropped), or white, to colors_.
  void append_colors(const tinygltf::Primitive& prim, const std::string& where, size_t nv);
  /// Appends the triangles as faces (two corners swapped where mirrored), UVs and material.
  void append_faces(const std::vector<std::array<uint32_t, 3>>& tris,
                    const std::vector<char>& mirrored, int32_t base_v, int32_t base_uv,
                    int material);

  struct Bytes {
    const uint8_t* data;
    size_t size;
  };
  Bytes view_bytes(int view, const std::string& where) const;
  AccessorValues read_accessor(int index, const std::string& where) const;
  void apply_sparse(const tinygltf::Accessor& acc, const std::string& where,
                    AccessorValues& out) const;
  const tinygltf::Accessor& accessor(int index, const std::string& where) const;
  std::vector<uint32_t> read_indices(int index, const std::string& where) const;

  std::string path_;
  LoadOptions options_;
  std::string base_dir_;
  FsContext fs_ctx_;
  tinygltf::Model model_;
  TexturedMesh mesh_;
  std::vector<int> parents_;
  std::vector<int> texcoord_set_;   ///< per glTF material: the TEXCOORD_n its base colour uses
  std::map<int, int> image_index_;  ///< glTF image -> mesh_.images index (kNone if dropped)
  int default_material_ = kNone;
  std::vector<float> colors_;  ///< #V x 3, white where a primitive has no COLOR_0
  bool any_colors_ = false;
  size_t skipped_primitives_ = 0;
  std::set<std::string> warned_;
};

void GltfLoader::parse() {
  std::error_code ec;
  if (!fs::exists(path_, ec)) throw IOError(path_ + ": no such file; check the path");
  const std::vector<uint8_t> bytes = read_file_bytes(path_);
  if (bytes.empty()) throw InvalidInputError(path_ + ": the file is empty; re-export it");
  if (bytes.size() > std::numeric_limits<uint32_t>::max()) {
    throw InvalidInputError(path_ +
                            ": larger than 4 GB, which glTF 2.0 (and tinygltf) cannot address");
  }

  base_dir_ = fs::absolute(fs::path(path_), ec).parent_path().string();
  fs_ctx_.base_prefix = base_dir_ + (base_dir_.empty() || base_dir_.back() != '/' ? "/" : "");

  tinygltf::TinyGLTF gltf;
  gltf.SetImageLoader(&keep_encoded_image, nullptr);
  tinygltf::FsCallbacks callbacks{&fs_file_exists, &fs_expand, &fs_read, &fs_write, &fs_ctx_};
  gltf.SetFsCallbacks(callbacks);

  std::string err, warn_text;
  bool ok = false;
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  if (!binary && file_extension(path_) == ".glb") {
    // A .glb that is JSON is read as .gltf; anything else is not glTF at all.
    const auto first =
        std::find_if(bytes.begin(), bytes.end(), [](uint8_t c) { return !std::isspace(c); });
    if (first == bytes.end() || *first != '{') {
      throw InvalidInputError(
          path_ + ": not a binary glTF: the file does not start with \"glTF\" (" +
          num(bytes.size()) + " bytes); it is damaged or another format, re-export it");
    }
  }
  try {
    if (binary) {
      // Check the GLB framing ourselves: tinygltf 2.7 lets the BIN chunk run 8 bytes past the end.
      const std::string fix = "; the file is truncated: re-export or re-download it";
      if (bytes.size() < 20) {
        throw InvalidInputError(path_ + ": truncated GLB: " + num(bytes.size()) +
                                " bytes, shorter than the 20-byte header" + fix);
      }
      const uint32_t version = load_le<uint32_t>(bytes.data() + 4);
      const uint32_t length = load_le<uint32_t>(bytes.data() + 8);
      const uint32_t json_length = load_le<uint32_t>(bytes.data() + 12);
      const uint32_t json_type = load_le<uint32_t>(bytes.data() + 16);
      if (version != 2) {
        throw InvalidInputError(
            path_ + ": GLB version " + std::to_string(version) +
            "; texsal reads glTF 2.0 (convert the file with a glTF 1 to 2 tool)");
      }
      if (length > bytes.size()) {
        throw InvalidInputError(path_ + ": truncated GLB: the header says " +
                                std::to_string(length) + " bytes but the file has " +
                                num(bytes.size()) + fix);
      }
      if (json_type != 0x4E4F534Au || uint64_t{20} + json_length > length) {
        throw InvalidInputError(path_ + ": truncated or corrupt GLB: the JSON chunk (" +
                                std::to_string(json_length) + " bytes) does not fit in " +
                                std::to_string(length) + " bytes" + fix);
      }
      const uint64_t bin_header = uint64_t{20} + json_length;
      if (bin_header + 8 <= length) {
        const uint32_t bin_length = load_le<uint32_t>(bytes.data() + bin_header);
        if (bin_header + 8 + bin_length > length) {
          throw InvalidInputError(path_ + ": truncated GLB: the BIN chunk (" +
                                  std::to_string(bin_length) + " bytes at offset " +
                                  std::to_string(bin_header + 8) + ") runs past the end (" +
                                  std::to_string(length) + " bytes)" + fix);
        }
      }
      ok = gltf.LoadBinaryFromMemory(&model_, &err, &warn_text, bytes.data(), length, base_dir_);
    } else {
      ok = gltf.LoadASCIIFromString(&model_, &err, &warn_text,
                                    reinterpret_cast<const char*>(bytes.data()),
                                    static_cast<unsigned int>(bytes.size()), base_dir_);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    ok = false;
    err += std::string("tinygltf threw: ") + e.what();
  }
  if (!ok) {
    const std::string detail = one_line(err.empty() ? warn_text : err);
    if (detail.find("File size mismatch") != std::string::npos) {
      throw InvalidInputError(
          path_ + ": an external buffer does not have the byteLength the file gives (tinygltf: " +
          detail + "); the .bin is truncated or belongs to another export");
    }
    if (detail.find("File not found") != std::string::npos ||
        detail.find("File read error") != std::string::npos) {
      throw IOError(
          path_ + ": cannot load an external buffer (tinygltf: " + detail +
          "); copy the .bin file(s) beside the .gltf, with the names its \"buffers\" give");
    }
    throw InvalidInputError(path_ + ": not a valid glTF 2.0 " + (binary ? "GLB" : ".gltf") +
                            " file (tinygltf: " + detail +
                            "); re-export it or check it with the Khronos glTF validator");
  }
  // Image URIs that cannot be read are reported by load_image with the material that uses them.
  std::string kept;
  for (size_t start = 0; start < warn_text.size();) {
    size_t end = warn_text.find('\n', start);
    if (end == std::string::npos) end = warn_text.size();
    const std::string line = warn_text.substr(start, end - start);
    if (line.find("image") == std::string::npos &&
        line.find("File not found") == std::string::npos) {
      kept += line + "\n";
    }
    start = end + 1;
  }
  if (!one_line(kept).empty()) warn("tinygltf: " + one_line(kept));
}

void GltfLoader::check_extensions() {
  static const std::set<std::string> kUnsupported = {
      "KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression"};
  for (const std::string& ext : model_.extensionsRequired) {
    if (kUnsupported.count(ext)) {
      throw InvalidInputError(path_ + ": requires " + ext +
                              ", which texsal cannot decode; decompress the file first (e.g. "
                              "`gltf-transform copy in.glb out.glb` or `gltfpack -noq`)");
    }
  }
}

void GltfLoader::build_parents() {
  const int n = static_cast<int>(model_.nodes.size());
  parents_.assign(n, -1);
  for (int p = 0; p < n; ++p) {
    for (int c : model_.nodes[p].children) {
      if (c < 0 || c >= n) {
        fail("node " + num(p), "has child " + num(c) + " but the file has " + num(n) + " nodes");
      }
      if (parents_[c] == -1) parents_[c] = p;
    }
  }
}

Mat4 GltfLoader::local_matrix(int n) const {
  const tinygltf::Node& node = model_.nodes[n];
  const std::string where = "node " + num(n) + (node.name.empty() ? "" : " '" + node.name + "'");
  Mat4 m = Mat4::Identity();
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16)
      fail(where, "matrix has " + num(node.matrix.size()) + " numbers, expected 16");
    for (int i = 0; i < 16; ++i) m(i % 4, i / 4) = node.matrix[i];  // column-major
  } else {
    Eigen::Vector3d t = Eigen::Vector3d::Zero(), s = Eigen::Vector3d::Ones();
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    if (!node.translation.empty()) {
      if (node.translation.size() != 3) fail(where, "translation must have 3 numbers");
      t = {node.translation[0], node.translation[1], node.translation[2]};
    }
    if (!node.scale.empty()) {
      if (node.scale.size() != 3) fail(where, "scale must have 3 numbers");
      s = {node.scale[0], node.scale[1], node.scale[2]};
    }
    if (!node.rotation.empty()) {
      if (node.rotation.size() != 4)
        fail(where, "rotation must be a quaternion of 4 numbers (x, y, z, w)");
      q = Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1],
                             node.rotation[2]);
      if (!(q.norm() > 0.0)) fail(where, "rotation quaternion has zero length");
      q.normalize();
    }
    m.block<3, 3>(0, 0) = q.toRotationMatrix() * s.asDiagonal();
    m.block<3, 1>(0, 3) = t;
  }
  if (!m.allFinite()) fail(where, "its transform has a non-finite number (nan or inf)");
  return m;
}

Mat4 GltfLoader::global_matrix(int node) const {
  Mat4 m = local_matrix(node);
  int steps = 0;
  for (int p = parents_[node]; p != -1; p = parents_[p]) {
    if (++steps > static_cast<int>(parents_.size())) {
      fail("node " + num(node), "its ancestors form a cycle; the node hierarchy must be a tree");
    }
    m = local_matrix(p) * m;
  }
  return m;
}

void GltfLoader::collect(int n, const Mat4& parent, int depth, std::vector<char>& on_path,
                         std::vector<Instance>& out) const {
  if (n < 0 || n >= static_cast<int>(model_.nodes.size())) {
    fail("scene",
         "refers to node " + num(n) + " but the file has " + num(model_.nodes.size()) + " nodes");
  }
  if (on_path[n]) fail("node " + num(n), "is its own ancestor; the node hierarchy must be a tree");
  if (depth > kMaxNodeDepth)
    fail("node " + num(n), "the node hierarchy is deeper than 1024 levels");
  on_path[n] = 1;
  const tinygltf::Node& node = model_.nodes[n];
  const Mat4 world = parent * local_matrix(n);
  if (node.mesh >= 0) {
    if (node.mesh >= static_cast<int>(model_.meshes.size())) {
      fail("node " + num(n), "refers to mesh " + num(node.mesh) + " but the file has " +
                                 num(model_.meshes.size()) + " meshes");
    }
    out.push_back({n, node.mesh, world});
  }
  for (int c : node.children) collect(c, world, depth + 1, on_path, out);
  on_path[n] = 0;
}

std::vector<GltfLoader::Instance> GltfLoader::collect_instances() {
  std::vector<int> roots;
  if (!model_.scenes.empty()) {
    int scene = model_.defaultScene;
    if (scene < 0 || scene >= static_cast<int>(model_.scenes.size())) {
      if (scene >= 0) warn("default scene " + num(scene) + " does not exist; loading scene 0");
      scene = 0;
    }
    roots = model_.scenes[scene].nodes;
  } else {
    for (int n = 0; n < static_cast<int>(model_.nodes.size()); ++n) {
      if (parents_[n] == -1) roots.push_back(n);
    }
  }
  std::vector<Instance> instances;
  std::vector<char> on_path(model_.nodes.size(), 0);
  for (int r : roots) collect(r, Mat4::Identity(), 0, on_path, instances);
  return instances;
}

int GltfLoader::load_image(int gltf_image, const std::string& user, bool required) {
  if (auto it = image_index_.find(gltf_image); it != image_index_.end() && it->second != kNone) {
    return it->second;
  }
  const tinygltf::Image& gi = model_.images[gltf_image];
  const std::string label =
      !gi.name.empty() ? gi.name : fs::path(percent_decode(gi.uri)).filename().string();
  const std::string what =
      path_ + ": image " + num(gltf_image) + (label.empty() ? "" : " '" + label + "'");
  const std::string drop = "; the texture is dropped (require_images is off)";
  std::string source_path;
  Bytes bytes{nullptr, 0};
  if (gi.bufferView >= 0) {
    bytes = view_bytes(gi.bufferView, "image " + num(gltf_image));
  } else if (!gi.image.empty()) {
    bytes = {gi.image.data(), gi.image.size()};
    if (!gi.uri.empty())
      source_path = (fs::path(base_dir_) / percent_decode(gi.uri)).lexically_normal().string();
  } else {
    const std::string file =
        (fs::path(base_dir_) / percent_decode(gi.uri)).lexically_normal().string();
    const std::string message = "image " + num(gltf_image) + " '" + gi.uri + "' used by " + user +
                                " cannot be read from " + file;
    if (required) {
      throw IOError(path_ + ": " + message +
                    "; copy the image beside the .gltf, or load with require_images = false");
    }
    warn(message + drop);
    image_index_[gltf_image] = kNone;
    return kNone;
  }
  Image image;
  try {
    image = decode_image(bytes.data, bytes.size, what);
  } catch (const InvalidInputError& e) {
    if (required) throw;
    warn(std::string(e.what()).substr(path_.size() + 2) + drop);
    image_index_[gltf_image] = kNone;
    return kNone;
  }
  image.name = label.empty() ? "image" + num(gltf_image) : label;
  image.source_path = source_path;
  if (image.mime_type.empty()) image.mime_type = gi.mimeType;
  mesh_.images.push_back(std::move(image));
  const int index = static_cast<int>(mesh_.images.size()) - 1;
  image_index_[gltf_image] = index;
  return index;
}

void GltfLoader::build_materials(const std::vector<char>& used) {
  for (size_t m = 0; m < model_.materials.size(); ++m) {
    const tinygltf::Material& gm = model_.materials[m];
    const std::string where = "material " + num(m) + (gm.name.empty() ? "" : " '" + gm.name + "'");
    Material mat;
    mat.name = gm.name.empty() ? "material" + num(m) : gm.name;
    const auto& factor = gm.pbrMetallicRoughness.baseColorFactor;
    if (factor.size() == 4) {
      for (int k = 0; k < 4; ++k) {
        if (!std::isfinite(factor[k])) fail(where, "baseColorFactor has a non-finite number");
        mat.base_color[k] = static_cast<float>(factor[k]);
      }
    } else {
      warn(where + ": baseColorFactor must have 4 numbers; using white");
    }
    const tinygltf::TextureInfo& info = gm.pbrMetallicRoughness.baseColorTexture;
    int set = std::max(0, info.texCoord);
    if (info.index >= 0) {
      if (info.index >= static_cast<int>(model_.textures.size())) {
        fail(where, "baseColorTexture refers to texture " + num(info.index) + " but the file has " +
                        num(model_.textures.size()) + " textures");
      }
      const tinygltf::Texture& tex = model_.textures[info.index];
      if (tex.sampler >= 0) {
        if (tex.sampler >= static_cast<int>(model_.samplers.size())) {
          fail("texture " + num(info.index),
               "refers to sampler " + num(tex.sampler) + " which does not exist");
        }
        mat.wrap_u = wrap_mode(model_.samplers[tex.sampler].wrapS);
        mat.wrap_v = wrap_mode(model_.samplers[tex.sampler].wrapT);
      }
      if (auto it = info.extensions.find("KHR_texture_transform"); it != info.extensions.end()) {
        const tinygltf::Value& v = it->second;
        auto number = [&](const tinygltf::Value& x, double fallback) {
          return x.IsNumber() ? x.GetNumberAsDouble() : fallback;
        };
        double ox = 0, oy = 0, sx = 1, sy = 1, rot = 0;
        if (v.Has("offset") && v.Get("offset").ArrayLen() == 2) {
          ox = number(v.Get("offset").Get(0), 0.0);
          oy = number(v.Get("offset").Get(1), 0.0);
        }
        if (v.Has("scale") && v.Get("scale").ArrayLen() == 2) {
          sx = number(v.Get("scale").Get(0), 1.0);
          sy = number(v.Get("scale").Get(1), 1.0);
        }
        if (v.Has("rotation")) rot = number(v.Get("rotation"), 0.0);
        if (v.Has("texCoord")) set = std::max(0, v.Get("texCoord").GetNumberAsInt());
        if (!std::isfinite(ox) || !std::isfinite(oy) || !std::isfinite(sx) || !std::isfinite(sy) ||
            !std::isfinite(rot)) {
          fail(where, "KHR_texture_transform has a non-finite number");
        }
        mat.uv_transform = uv_transform_from_gltf(ox, oy, rot, sx, sy);
      }
      if (tex.source < 0 || tex.source >= static_cast<int>(model_.images.size())) {
        if (tex.source >= 0) {
          fail("texture " + num(info.index), "refers to image " + num(tex.source) +
                                                 " but the file has " + num(model_.images.size()) +
                                                 " images");
        }
        warn("texture " + num(info.index) + " of " + where +
             " has no PNG/JPEG source (KHR_texture_basisu or EXT_texture_webp?); the texture is "
             "dropped");
      } else if (options_.load_images) {
        mat.base_color_image = load_image(tex.source, where, used[m] && options_.require_images);
      }
    }
    texcoord_set_.push_back(set);
    mesh_.materials.push_back(std::move(mat));
  }
}

int GltfLoader::default_material() {
  if (default_material_ == kNone) {
    Material mat;
    mat.name = "default";
    mesh_.materials.push_back(mat);
    default_material_ = static_cast<int>(mesh_.materials.size()) - 1;
  }
  return default_material_;
}

GltfLoader::Bytes GltfLoader::view_bytes(int view, const std::string& where) const {
  if (view < 0 || view >= static_cast<int>(model_.bufferViews.size())) {
    fail(where, "refers to buffer view " + num(view) + " but the file has " +
                    num(model_.bufferViews.size()) + " buffer views");
  }
  const tinygltf::BufferView& bv = model_.bufferViews[view];
  if (bv.buffer < 0 || bv.buffer >= static_cast<int>(model_.buffers.size())) {
    fail(where, "buffer view " + num(view) + " refers to buffer " + num(bv.buffer) +
                    " but the file has " + num(model_.buffers.size()) + " buffers");
  }
  const std::vector<unsigned char>& data = model_.buffers[bv.buffer].data;
  if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset) {
    fail(where, "buffer view " + num(view) + " covers bytes " + num(bv.byteOffset) + ".." +
                    num(bv.byteOffset + bv.byteLength) + " but buffer " + num(bv.buffer) + " has " +
                    num(data.size()) +
                    " bytes; the file is truncated or its buffer views are wrong");
  }
  return {data.data() + bv.byteOffset, bv.byteLength};
}

const tinygltf::Accessor& GltfLoader::accessor(int index, const std::string& where) const {
  if (index < 0 || index >= static_cast<int>(model_.accessors.size())) {
    fail(where, "refers to accessor " + num(index) + " but the file has " +
                    num(model_.accessors.size()) + " accessors");
  }
  return model_.accessors[index];
}

AccessorValues GltfLoader::read_accessor(int index, const std::string& where_in) const {
  const tinygltf::Accessor& acc = accessor(index, where_in);
  const std::string where = where_in + " (accessor " + num(index) + ")";
  const int nc = num_components(acc.type);
  const size_t cs = component_size(acc.componentType);
  if (nc == 0 || cs == 0) {
    fail(where,
         "unsupported component type " + num(acc.componentType) + " or type " + num(acc.type));
  }
  if (acc.type >= TINYGLTF_TYPE_MAT2 && acc.type <= TINYGLTF_TYPE_MAT4 && cs < 4) {
    fail(where, "matrices of 8- or 16-bit components are not supported; use floats");
  }
  if (acc.count > kMaxAccessorCount) fail(where, "count " + num(acc.count) + " is too large");
  AccessorValues out;
  out.count = acc.count;
  out.components = nc;
  out.values.assign(acc.count * nc,
                    0.0);  // no buffer view: zeros (then sparse values), as glTF says
  const size_t elem = cs * nc;
  if (acc.bufferView >= 0 && acc.count > 0) {
    const Bytes view = view_bytes(acc.bufferView, where);
    size_t stride = model_.bufferViews[acc.bufferView].byteStride;
    if (stride == 0) stride = elem;
    if (stride < elem) {
      fail(where, "byteStride " + num(stride) + " of buffer view " + num(acc.bufferView) +
                      " is smaller than one " + type_name(acc.type) + " element (" + num(elem) +
                      " bytes)");
    }
    if (acc.byteOffset > view.size || view.size - acc.byteOffset < elem ||
        (acc.count - 1) > (view.size - acc.byteOffset - elem) / stride) {
      fail(where, "reads " + num(acc.count) + " elements of " + num(elem) + " bytes (stride " +
                      num(stride) + ") from byte " + num(acc.byteOffset) +
                      ", past the end of buffer view " + num(acc.bufferView) + " (" +
                      num(view.size) + " bytes); the file is truncated or its accessors are wrong");
    }
    const uint8_t* base = view.data + acc.byteOffset;
    double* dst = out.values.data();
    for (size_t i = 0; i < acc.count; ++i) {
      const uint8_t* p = base + i * stride;
      for (int c = 0; c < nc; ++c)
        *dst++ = decode_component(p + c * cs, acc.componentType, acc.normalized);
    }
  }
  if (acc.sparse.isSparse) apply_sparse(acc, where, out);
  return out;
}

void GltfLoader::apply_sparse(const tinygltf::Accessor& acc, const std::string& where,
                              AccessorValues& out) const {
  const int n = acc.sparse.count;
  if (n < 1 || static_cast<size_t>(n) > acc.count) {
    fail(where, "sparse count " + num(n) + " must be in 1.." + num(acc.count));
  }
  const int index_type = acc.sparse.indices.componentType;
  const size_t is = component_size(index_type);
  if (index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
    fail(where, "sparse indices must be unsigned byte, short or int");
  }
  const size_t cs = component_size(acc.componentType);
  const size_t elem = cs * out.components;
  const Bytes iv = view_bytes(acc.sparse.indices.bufferView, where + " sparse indices");
  const Bytes vv = view_bytes(acc.sparse.values.bufferView, where + " sparse values");
  const int io = acc.sparse.indices.byteOffset, vo = acc.sparse.values.byteOffset;
  if (io < 0 || static_cast<size_t>(io) > iv.size || (iv.size - io) / is < static_cast<size_t>(n)) {
    fail(where,
         "sparse indices run past the end of buffer view " + num(acc.sparse.indices.bufferView));
  }
  if (vo < 0 || static_cast<size_t>(vo) > vv.size ||
      (vv.size - vo) / elem < static_cast<size_t>(n)) {
    fail(where,
         "sparse values run past the end of buffer view " + num(acc.sparse.values.bufferView));
  }
  for (int k = 0; k < n; ++k) {
    const size_t target =
        static_cast<size_t>(decode_component(iv.data + io + k * is, index_type, false));
    if (target >= acc.count) {
      fail(where,
           "sparse index " + num(target) + " is out of range (count " + num(acc.count) + ")");
    }
    const uint8_t* p = vv.data + vo + k * elem;
    for (int c = 0; c < out.components; ++c) {
      out.values[target * out.components + c] =
          decode_component(p + c * cs, acc.componentType, acc.normalized);
    }
  }
}

std::vector<uint32_t> GltfLoader::read_indices(int index, const std::string& where) const {
  const tinygltf::Accessor& acc = accessor(index, where);
  if (acc.type != TINYGLTF_TYPE_SCALAR ||
      (acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
       acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
       acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
    fail(where + " (accessor " + num(index) + ")",
         "indices must be SCALAR unsigned byte, short or int (got type " +
             std::string(type_name(acc.type)) + ", component type " + num(acc.componentType) + ")");
  }
  const AccessorValues v = read_accessor(index, where);
  std::vector<uint32_t> out(v.count);
  for (size_t i = 0; i < v.count; ++i) out[i] = static_cast<uint32_t>(v.values[i]);
  return out;
}

void GltfLoader::emit_primitive(const Instance& inst, size_t prim_index) {
  const tinygltf::Primitive& prim = model_.meshes[inst.mesh].primitives[prim_index];
  const std::string where = "mesh " + num(inst.mesh) + " primitive " + num(prim_index);
  const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  if (mode < TINYGLTF_MODE_TRIANGLES) {
    ++skipped_primitives_;
    return;
  }
  if (mode > TINYGLTF_MODE_TRIANGLE_FAN) fail(where, "unknown mode " + num(mode));

  // Each step validates what it reads before the next step runs: errors come in a fixed order.
  AccessorValues pos = read_positions(prim, where);
  apply_morph_targets(inst, prim, where, pos);
  const WorldVertices world = world_vertices(inst, prim, where, pos);
  const std::vector<std::array<uint32_t, 3>> tris =
      triangulate(primitive_indices(prim, where, pos.count), mode, where);
  int set = 0;
  const int material = primitive_material(prim, where, &set);
  const int uv_index = attribute_index(prim, "TEXCOORD_" + num(set));
  if (uv_index < 0 && set != 0) {
    warn(where + ": its material uses TEXCOORD_" + num(set) +
         ", which the primitive lacks; no UVs");
  }

  const size_t nv = pos.count;
  const int32_t base_v = static_cast<int32_t>(mesh_.positions.size() / 3);
  if (static_cast<uint64_t>(base_v) + nv >
      static_cast<uint64_t>(std::numeric_limits<int32_t>::max())) {
    fail(where, "the mesh has more than 2^31 vertices");
  }
  for (double x : world.xyz) mesh_.positions.push_back(static_cast<float>(x));
  const int32_t base_uv = uv_index < 0 ? kNone : append_uvs(uv_index, set, where, nv);
  append_colors(prim, where, nv);
  append_faces(tris, world.mirrored, base_v, base_uv, material);
}

AccessorValues GltfLoader::read_positions(const tinygltf::Primitive& prim,
                                          const std::string& where) const {
  const int pos_index = attribute_index(prim, "POSITION");
  if (pos_index < 0) fail(where, "has no POSITION attribute");
  AccessorValues pos = read_accessor(pos_index, where + " POSITION");
  if (pos.components != 3 || model_.accessors[pos_index].type != TINYGLTF_TYPE_VEC3) {
    fail(where + " POSITION (accessor " + num(pos_index) + ")", "must be VEC3");
  }
  for (size_t i = 0; i < pos.values.size(); ++i) {
    if (!std::isfinite(pos.values[i])) {
      fail(where + " POSITION (accessor " + num(pos_index) + ")",
           "vertex " + num(i / 3) +
               " has a non-finite coordinate (nan or inf); fix or re-export the mesh");
    }
  }
  return pos;
}

void GltfLoader::check_count(const AccessorValues& a, size_t nv, const std::string& where,
                             const std::string& what) const {
  if (a.count != nv) {
    fail(where + " " + what, "has " + num(a.count) + " elements but POSITION has " + num(nv));
  }
}

void GltfLoader::apply_morph_targets(const Instance& inst, const tinygltf::Primitive& prim,
                                     const std::string& where, AccessorValues& pos) const {
  const tinygltf::Mesh& gmesh = model_.meshes[inst.mesh];
  const tinygltf::Node& node = model_.nodes[inst.node];
  const std::vector<double>& weights = node.weights.empty() ? gmesh.weights : node.weights;
  for (size_t t = 0; t < prim.targets.size() && t < weights.size(); ++t) {
    auto it = prim.targets[t].find("POSITION");
    if (weights[t] == 0.0 || it == prim.targets[t].end()) continue;
    const AccessorValues d =
        read_accessor(it->second, where + " morph target " + num(t) + " POSITION");
    check_count(d, pos.count, where, "morph target " + num(t) + " POSITION");
    if (d.components != 3) fail(where + " morph target " + num(t), "POSITION must be VEC3");
    for (size_t i = 0; i < pos.values.size(); ++i) pos.values[i] += weights[t] * d.values[i];
  }
}

GltfLoader::WorldVertices GltfLoader::world_vertices(const Instance& inst,
                                                     const tinygltf::Primitive& prim,
                                                     const std::string& where,
                                                     const AccessorValues& pos) const {
  const tinygltf::Node& node = model_.nodes[inst.node];
  const bool skinned = node.skin >= 0 && attribute_index(prim, "JOINTS_0") >= 0 &&
                       attribute_index(prim, "WEIGHTS_0") >= 0;
  const size_t nv = pos.count;
  WorldVertices world;
  world.xyz.resize(nv * 3);
  world.mirrored.assign(nv, 0);
  if (skinned) {
    const std::vector<Mat4> blend = skin_matrices(inst, prim, where, nv);
    for (size_t i = 0; i < nv; ++i) set_world_vertex(blend[i], pos, i, world);
  } else {
    for (size_t i = 0; i < nv; ++i) set_world_vertex(inst.world, pos, i, world);
  }
  for (size_t i = 0; i < world.xyz.size(); ++i) {
    if (!std::isfinite(static_cast<float>(world.xyz[i]))) {
      fail(where + " in node " + num(inst.node),
           "vertex " + num(i / 3) + " is not finite after the node transform; fix the node matrix");
    }
  }
  return world;
}

void GltfLoader::set_world_vertex(const Mat4& m, const AccessorValues& pos, size_t i,
                                  WorldVertices& world) {
  const Eigen::Vector4d p = m * Eigen::Vector4d(pos.at(i, 0), pos.at(i, 1), pos.at(i, 2), 1.0);
  world.xyz[3 * i] = p.x();
  world.xyz[3 * i + 1] = p.y();
  world.xyz[3 * i + 2] = p.z();
  world.mirrored[i] = m.block<3, 3>(0, 0).determinant() < 0.0;
}

std::vector<Mat4> GltfLoader::joint_matrices(int skin_index) const {
  const tinygltf::Skin& skin = model_.skins[skin_index];
  const std::string swhere = "skin " + num(skin_index);
  std::vector<Mat4> joint(skin.joints.size(), Mat4::Identity());
  AccessorValues ibm;
  if (skin.inverseBindMatrices >= 0) {
    ibm = read_accessor(skin.inverseBindMatrices, swhere + " inverseBindMatrices");
    if (ibm.components != 16 || ibm.count < skin.joints.size()) {
      fail(swhere, "inverseBindMatrices must be one MAT4 per joint");
    }
  }
  for (size_t j = 0; j < skin.joints.size(); ++j) {
    const int jn = skin.joints[j];
    if (jn < 0 || jn >= static_cast<int>(model_.nodes.size())) {
      fail(swhere, "joint " + num(j) + " refers to node " + num(jn) + " which does not exist");
    }
    Mat4 inv = Mat4::Identity();
    if (ibm.count) {
      for (int k = 0; k < 16; ++k) inv(k % 4, k / 4) = ibm.at(j, k);
    }
    joint[j] = global_matrix(jn) * inv;
  }
  return joint;
}

std::vector<Mat4> GltfLoader::skin_matrices(const Instance& inst, const tinygltf::Primitive& prim,
                                            const std::string& where, size_t nv) const {
  const tinygltf::Node& node = model_.nodes[inst.node];
  if (node.skin >= static_cast<int>(model_.skins.size())) {
    fail("node " + num(inst.node), "refers to skin " + num(node.skin) + " which does not exist");
  }
  const std::vector<Mat4> joint = joint_matrices(node.skin);
  std::vector<Mat4> blend(nv, Mat4::Zero());
  std::vector<double> total(nv, 0.0);
  for (int set = 0;; ++set) {
    const int ji = attribute_index(prim, "JOINTS_" + num(set));
    const int wi = attribute_index(prim, "WEIGHTS_" + num(set));
    if (ji < 0 || wi < 0) break;
    add_joint_weights(ji, wi, set, node.skin, joint, where, blend, total);
  }
  for (size_t i = 0; i < nv; ++i) {
    blend[i] = total[i] > 0.0 ? Mat4(blend[i] / total[i]) : inst.world;
  }
  return blend;
}

void GltfLoader::add_joint_weights(int joints_index, int weights_index, int set, int skin,
                                   const std::vector<Mat4>& joint, const std::string& where,
                                   std::vector<Mat4>& blend, std::vector<double>& total) const {
  const size_t nv = blend.size();
  const AccessorValues js = read_accessor(joints_index, where + " JOINTS_" + num(set));
  const AccessorValues ws = read_accessor(weights_index, where + " WEIGHTS_" + num(set));
  check_count(js, nv, where, "JOINTS_" + num(set));
  check_count(ws, nv, where, "WEIGHTS_" + num(set));
  if (js.components != 4 || ws.components != 4) fail(where, "JOINTS_n and WEIGHTS_n must be VEC4");
  for (size_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 4; ++k) {
      const double w = ws.at(i, k);
      if (!(w > 0.0)) continue;
      const double j = js.at(i, k);
      if (j < 0 || j >= static_cast<double>(joint.size())) {
        fail(where + " JOINTS_" + num(set), "vertex " + num(i) + " uses joint " +
                                                num(static_cast<size_t>(j)) + " but skin " +
                                                num(skin) + " has " + num(joint.size()));
      }
      blend[i] += w * joint[static_cast<size_t>(j)];
      total[i] += w;
    }
  }
}

std::vector<uint32_t> GltfLoader::primitive_indices(const tinygltf::Primitive& prim,
                                                    const std::string& where, size_t nv) const {
  std::vector<uint32_t> idx;
  if (prim.indices >= 0) {
    idx = read_indices(prim.indices, where + " indices");
    for (size_t k = 0; k < idx.size(); ++k) {
      if (idx[k] >= nv) {
        fail(where + " indices (accessor " + num(prim.indices) + ")",
             "index " + std::to_string(idx[k]) + " at position " + num(k) +
                 " is out of range: POSITION has " + num(nv) + " vertices; the file is corrupt");
      }
    }
  } else {
    idx.resize(nv);
    for (size_t i = 0; i < nv; ++i) idx[i] = static_cast<uint32_t>(i);
  }
  return idx;
}

std::vector<std::array<uint32_t, 3>> GltfLoader::triangulate(const std::vector<uint32_t>& idx,
                                                             int mode, const std::string& where) {
  std::vector<std::array<uint32_t, 3>> tris;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    tris.reserve(idx.size() / 3);
    for (size_t k = 0; k + 2 < idx.size(); k += 3) tris.push_back({idx[k], idx[k + 1], idx[k + 2]});
    if (idx.size() % 3 != 0) warn(where + ": " + num(idx.size() % 3) + " trailing indices ignored");
  } else {
    // Strip: {v_i, v_i+(1+i%2), v_i+(2-i%2)}; fan: {v_i+1, v_i+2, v_0} (glTF 2.0 section 3.7.2.1).
    // Triangles that repeat an index (strip stitching) are dropped: they are not surface.
    for (size_t i = 0; i + 2 < idx.size(); ++i) {
      std::array<uint32_t, 3> t;
      if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        t = {idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]};
      } else {
        t = {idx[i + 1], idx[i + 2], idx[0]};
      }
      if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) tris.push_back(t);
    }
  }
  return tris;
}

int GltfLoader::primitive_material(const tinygltf::Primitive& prim, const std::string& where,
                                   int* set) {
  if (prim.material < 0) return default_material();
  if (prim.material >= static_cast<int>(model_.materials.size())) {
    fail(where, "refers to material " + num(prim.material) + " but the file has " +
                    num(model_.materials.size()) + " materials");
  }
  *set = texcoord_set_[prim.material];
  return prim.material;
}

int32_t GltfLoader::append_uvs(int uv_index, int set, const std::string& where, size_t nv) {
  const AccessorValues uv = read_accessor(uv_index, where + " TEXCOORD_" + num(set));
  check_count(uv, nv, where, "TEXCOORD_" + num(set));
  if (uv.components != 2) fail(where + " TEXCOORD_" + num(set), "must be VEC2");
  const int32_t base_uv = static_cast<int32_t>(mesh_.uvs.size() / 2);
  for (size_t i = 0; i < nv; ++i) {
    const double u = uv.at(i, 0), v = uv.at(i, 1);
    if (!std::isfinite(u) || !std::isfinite(v)) {
      fail(where + " TEXCOORD_" + num(set),
           "vertex " + num(i) + " has a non-finite texture coordinate");
    }
    mesh_.uvs.push_back(static_cast<float>(u));
    mesh_.uvs.push_back(static_cast<float>(1.0 - v));  // glTF v points down; texsal v points up
  }
  return base_uv;
}

void GltfLoader::append_colors(const tinygltf::Primitive& prim, const std::string& where,
                               size_t nv) {
  const int color_index = attribute_index(prim, "COLOR_0");
  if (color_index < 0) {
    colors_.insert(colors_.end(), nv * 3, 1.f);
    return;
  }
  const AccessorValues col = read_accessor(color_index, where + " COLOR_0");
  check_count(col, nv, where, "COLOR_0");
  if (col.components != 3 && col.components != 4) fail(where + " COLOR_0", "must be VEC3 or VEC4");
  for (size_t i = 0; i < nv; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double x = col.at(i, c);
      colors_.push_back(std::isfinite(x) ? static_cast<float>(std::clamp(x, 0.0, 1.0)) : 1.f);
    }
  }
  any_colors_ = true;
}

void GltfLoader::append_faces(const std::vector<std::array<uint32_t, 3>>& tris,
                              const std::vector<char>& mirrored, int32_t base_v, int32_t base_uv,
                              int material) {
  for (const auto& t : tris) {
    // A mirroring transform turns counter-clockwise into clockwise: swap two corners back.
    const bool flip = mirrored[t[0]] + mirrored[t[1]] + mirrored[t[2]] >= 2;
    const std::array<uint32_t, 3> c = flip ? std::array<uint32_t, 3>{t[0], t[2], t[1]} : t;
    for (int k = 0; k < 3; ++k) {
      mesh_.faces.push_back(base_v + static_cast<int32_t>(c[k]));
      mesh_.face_uvs.push_back(base_uv == kNone ? kNone : base_uv + static_cast<int32_t>(c[k]));
    }
    mesh_.face_materials.push_back(material);
  }
}

TexturedMesh GltfLoader::load() {
  parse();
  check_extensions();
  build_parents();
  const std::vector<Instance> instances = collect_instances();

  std::vector<char> used(model_.materials.size(), 0);
  for (const Instance& inst : instances) {
    for (const tinygltf::Primitive& prim : model_.meshes[inst.mesh].primitives) {
      const bool triangles = prim.mode < 0 || prim.mode >= TINYGLTF_MODE_TRIANGLES;
      if (triangles && prim.material >= 0 && prim.material < static_cast<int>(used.size())) {
        used[prim.material] = 1;
      }
    }
  }
  build_materials(used);

  for (const Instance& inst : instances) {
    for (size_t p = 0; p < model_.meshes[inst.mesh].primitives.size(); ++p) emit_primitive(inst, p);
  }
  if (skipped_primitives_ > 0) {
    warn("skipped " + num(skipped_primitives_) +
         " point or line primitive(s): texsal reads triangles (modes 4, 5, 6) only");
  }
  if (mesh_.faces.empty()) {
    throw InvalidInputError(path_ + ": the default scene has no triangles (" +
                            num(instances.size()) +
                            " mesh instance(s)); export the mesh with triangle primitives");
  }
  if (any_colors_) mesh_.colors = std::move(colors_);
  if (mesh_.uvs.empty()) mesh_.face_uvs.clear();
  mesh_.source_path = path_;
  validate(mesh_);
  return std::move(mesh_);
}

// ---- writer ------------------------------------------------------------------------------------

class GlbWriter {
 public:
  explicit GlbWriter(const TexturedMesh& mesh) : mesh_(mesh) {}
  void write(const std::string& path);

 private:
  int add_view(const void* data, size_t size, int target) {
    while (bin_.size() % 4 != 0) bin_.push_back(0);
    tinygltf::BufferView bv;
    bv.buffer = 0;
    bv.byteOffset = bin_.size();
    bv.byteLength = size;
    bv.target = target;
    const auto* bytes = static_cast<const unsigned char*>(data);
    bin_.insert(bin_.end(), bytes, bytes + size);
    model_.bufferViews.push_back(bv);
    return static_cast<int>(model_.bufferViews.size()) - 1;
  }
  int add_accessor(int view, int component_type, int type, size_t count) {
    tinygltf::Accessor acc;
    acc.bufferView = view;
    acc.componentType = component_type;
    acc.type = type;
    acc.count = count;
    model_.accessors.push_back(acc);
    return static_cast<int>(model_.accessors.size()) - 1;
  }
  void add_images_and_materials();
  void add_run(int32_t f0, int32_t f1, tinygltf::Mesh& gmesh);

  const TexturedMesh& mesh_;
  tinygltf::Model model_;
  std::vector<unsigned char> bin_;
};

void GlbWriter::add_images_and_materials() {
  // Images in order of first use by materials 0, 1, ...: the order load_gltf gives them back.
  std::vector<int> image_slot(mesh_.images.size(), -1);
  bool uses_transform = false;
  for (const Material& m : mesh_.materials) {
    tinygltf::Material gm;
    gm.name = m.name;
    gm.pbrMetallicRoughness.baseColorFactor = {m.base_color[0], m.base_color[1], m.base_color[2],
                                               m.base_color[3]};
    gm.pbrMetallicRoughness.metallicFactor = 0.0;  // texsal materials are diffuse albedo
    gm.pbrMetallicRoughness.roughnessFactor = 1.0;
    if (m.base_color_image != kNone) {
      int& slot = image_slot[m.base_color_image];
      if (slot < 0) {
        const Image& img = mesh_.images[m.base_color_image];
        std::string mime;
        const std::vector<uint8_t> bytes = encoded_bytes(img, &mime);
        tinygltf::Image gi;
        gi.name = img.name;
        gi.mimeType = mime;
        gi.bufferView = add_view(bytes.data(), bytes.size(), 0);
        model_.images.push_back(std::move(gi));
        slot = static_cast<int>(model_.images.size()) - 1;
      }
      tinygltf::Sampler sampler;
      sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
      sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
      sampler.wrapS = gl_wrap(m.wrap_u);
      sampler.wrapT = gl_wrap(m.wrap_v);
      model_.samplers.push_back(sampler);
      tinygltf::Texture tex;
      tex.sampler = static_cast<int>(model_.samplers.size()) - 1;
      tex.source = slot;
      model_.textures.push_back(tex);
      gm.pbrMetallicRoughness.baseColorTexture.index = static_cast<int>(model_.textures.size()) - 1;
      if (!m.uv_transform.is_identity()) {
        const UvTransform& t = m.uv_transform;
        const std::array<double, 2> o = gltf_offset_from_uv_transform(t);
        tinygltf::Value::Object ext;
        ext["offset"] =
            tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(o[0]), tinygltf::Value(o[1])});
        ext["rotation"] = tinygltf::Value(static_cast<double>(t.rotation));
        ext["scale"] = tinygltf::Value(
            tinygltf::Value::Array{tinygltf::Value(static_cast<double>(t.scale[0])),
                                   tinygltf::Value(static_cast<double>(t.scale[1]))});
        gm.pbrMetallicRoughness.baseColorTexture.extensions["KHR_texture_transform"] =
            tinygltf::Value(std::move(ext));
        uses_transform = true;
      }
    }
    model_.materials.push_back(std::move(gm));
  }
  if (uses_transform) {
    // Required: the UVs are only right with the transform applied.
    model_.extensionsUsed.push_back("KHR_texture_transform");
    model_.extensionsRequired.push_back("KHR_texture_transform");
  }
}

void GlbWriter::add_run(int32_t f0, int32_t f1, tinygltf::Mesh& gmesh) {
  const bool with_uvs =
      !mesh_.face_uvs.empty() &&
      std::any_of(mesh_.face_uvs.begin() + 3 * f0, mesh_.face_uvs.begin() + 3 * f1,
                  [](int32_t t) { return t != kNone; });
  const bool with_colors = !mesh_.colors.empty();
  std::unordered_map<uint64_t, uint32_t> vertex_of;
  std::vector<float> positions, uvs, colors;
  std::vector<uint32_t> indices;
  indices.reserve(3 * static_cast<size_t>(f1 - f0));
  for (int32_t f = f0; f < f1; ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t v = mesh_.faces[3 * f + c];
      const int32_t t = with_uvs ? mesh_.face_uvs[3 * f + c] : kNone;
      const uint64_t key =
          (static_cast<uint64_t>(static_cast<uint32_t>(v)) << 32) | static_cast<uint32_t>(t);
      auto [it, inserted] = vertex_of.emplace(key, static_cast<uint32_t>(positions.size() / 3));
      if (inserted) {
        positions.insert(positions.end(), mesh_.positions.begin() + 3 * v,
                         mesh_.positions.begin() + 3 * v + 3);
        if (with_uvs) {
          const float u = t == kNone ? 0.f : mesh_.uvs[2 * t];
          const float w = t == kNone ? 0.f : mesh_.uvs[2 * t + 1];
          uvs.push_back(u);
          uvs.push_back(1.f - w);  // back to glTF's v-down convention
        }
        if (with_colors)
          colors.insert(colors.end(), mesh_.colors.begin() + 3 * v,
                        mesh_.colors.begin() + 3 * v + 3);
      }
      indices.push_back(it->second);
    }
  }
  const size_t nv = positions.size() / 3;
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  const int32_t material = mesh_.face_materials.empty() ? kNone : mesh_.face_materials[f0];
  prim.material = material == kNone ? -1 : material;

  const int pos =
      add_accessor(add_view(positions.data(), positions.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                   TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()),
      hi(3, -std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], static_cast<double>(positions[3 * i + k]));
      hi[k] = std::max(hi[k], static_cast<double>(positions[3 * i + k]));
    }
  }
  model_.accessors[pos].minValues = lo;
  model_.accessors[pos].maxValues = hi;
  prim.attributes["POSITION"] = pos;
  if (with_uvs) {
    prim.attributes["TEXCOORD_0"] =
        add_accessor(add_view(uvs.data(), uvs.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                     TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, nv);
  }
  if (with_colors) {
    prim.attributes["COLOR_0"] =
        add_accessor(add_view(colors.data(), colors.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                     TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
  }
  prim.indices = add_accessor(
      add_view(indices.data(), indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
      TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, indices.size());
  gmesh.primitives.push_back(std::move(prim));
}

void GlbWriter::write(const std::string& path) {
  model_.asset.version = "2.0";
  model_.asset.generator = "texsal";
  add_images_and_materials();

  tinygltf::Mesh gmesh;
  gmesh.name = mesh_.source_path.empty() ? "mesh" : fs::path(mesh_.source_path).stem().string();
  const int32_t nf = mesh_.num_faces();
  auto material_of = [&](int32_t f) {
    return mesh_.face_materials.empty() ? kNone : mesh_.face_materials[f];
  };
  for (int32_t f0 = 0, f1 = 0; f0 < nf; f0 = f1) {
    // One primitive per run of consecutive faces with the same material: keeps the face order.
    f1 = f0 + 1;
    while (f1 < nf && material_of(f1) == material_of(f0)) ++f1;
    add_run(f0, f1, gmesh);
  }
  model_.meshes.push_back(std::move(gmesh));
  tinygltf::Node node;
  node.mesh = 0;
  node.name = model_.meshes[0].name;
  model_.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model_.scenes.push_back(scene);
  model_.defaultScene = 0;

  if (bin_.size() > std::numeric_limits<uint32_t>::max() - 1024) {
    throw InvalidInputError(path + ": the binary buffer would exceed the 4 GB limit of GLB");
  }
  tinygltf::Buffer buffer;
  buffer.data = std::move(bin_);
  model_.buffers.push_back(std::move(buffer));

  AtomicFile file(path);
  tinygltf::TinyGLTF gltf;
  bool ok = false;
  try {
    ok = gltf.WriteGltfSceneToStream(&model_, file.stream(), false, true);
  } catch (const std::exception& e) {
    throw IOError(path + ": writing the GLB failed (" + e.what() + ")");
  }
  if (!ok) throw IOError(path + ": writing the GLB failed");
  file.commit();
}

}  // namespace

TexturedMesh load_gltf(const std::string& path, const LoadOptions& options) {
  GltfLoader loader(path, options);
  return loader.load();
}

void save_glb(const TexturedMesh& mesh, const std::string& path) {
  validate(mesh);
  GlbWriter writer(mesh);
  writer.write(path);
}

}  // namespace texsal
