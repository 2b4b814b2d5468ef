#include "texsal/render/viewer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <numeric>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/image.h"
#include "texsal/render/viewer_assets.h"
#include "texsal/texture/colormap.h"
#include "texsal/texture/sampling.h"

namespace texsal::render {

namespace {

// One little-endian buffer of typed sections, each 4-byte aligned; a section is [offset, count]
// in the page (a typed-array view).
class Blob {
 public:
  template <typename T>
  nlohmann::json add(const std::vector<T>& v) {
    return add_bytes(v.data(), v.size() * sizeof(T), v.size());
  }
  nlohmann::json add_bytes(const void* data, size_t bytes, size_t count) {
    bytes_.resize((bytes_.size() + 3) & ~size_t{3}, 0);
    const size_t offset = bytes_.size();
    bytes_.resize(offset + bytes);
    if (bytes) std::memcpy(bytes_.data() + offset, data, bytes);
    return nlohmann::json::array({offset, count});
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

std::string base64(const std::vector<uint8_t>& in) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 3 <= in.size(); i += 3) {
    const uint32_t n = (uint32_t{in[i]} << 16) | (uint32_t{in[i + 1]} << 8) | in[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(n >> s) & 63];
  }
  if (const size_t rest = in.size() - i) {
    uint32_t n = uint32_t{in[i]} << 16;
    if (rest == 2) n |= uint32_t{in[i + 1]} << 8;
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += rest == 2 ? kAlphabet[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// JSON inside <script>: "</" would end the element early and "<!--" would change how the HTML
// parser reads it. '<' is only ever inside a JSON string, where \u003c reads the same. (The
// bundled script is made safe the same way at build time, cmake/EmbedViewer.cmake.)
std::string json_in_script(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (const char c : json) {
    if (c == '<')
      out += "\\u003c";
    else
      out += c;
  }
  return out;
}

const char* wrap_name(WrapMode w) {
  switch (w) {
    case WrapMode::kClampToEdge:
      return "clamp";
    case WrapMode::kMirroredRepeat:
      return "mirror";
    case WrapMode::kRepeat:
      break;
  }
  return "repeat";
}

// Area-weighted vertex normals (smooth across UV seams: vertices are shared by position index).
std::vector<Eigen::Vector3f> vertex_normals(const TexturedMesh& mesh) {
  std::vector<Eigen::Vector3f> n(mesh.num_vertices(), Eigen::Vector3f::Zero());
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const int32_t a = mesh.face_vertex(f, 0), b = mesh.face_vertex(f, 1),
                  c = mesh.face_vertex(f, 2);
    const Eigen::Vector3f fn =
        (mesh.position(b) - mesh.position(a)).cross(mesh.position(c) - mesh.position(a));
    n[a] += fn;
    n[b] += fn;
    n[c] += fn;
  }
  for (Eigen::Vector3f& v : n) {
    const float len = v.norm();
    v = len > 0 ? Eigen::Vector3f(v / len) : Eigen::Vector3f(0.f, 0.f, 1.f);
  }
  return n;
}

}  // namespace

bool viewer_available() {
  return !assets::viewer_template().empty() && !assets::viewer_script().empty();
}

void require_viewer() {
  if (!viewer_available())
    throw InvalidInputError(
        "this texsal was built without the web viewer (its build found no web/node_modules): "
        "run scripts/setup, which installs the viewer's npm packages, then rebuild");
}

namespace {

// Images as the page reads them: the original encoded bytes, each distinct file once (simplify's
// output carries copies of its input's images).
class ImageTable {
 public:
  ImageTable(Blob& blob, nlohmann::json& list) : blob_(blob), list_(list) {}
  int32_t add(const Image& image) {
    if (image.empty()) return -1;
    std::string mime;
    std::vector<uint8_t> bytes = encoded_bytes(image, &mime);
    for (size_t i = 0; i < kept_.size(); ++i)
      if (kept_[i] == bytes) return static_cast<int32_t>(i);
    list_.push_back({{"name", image.name}, {"mime", mime}, {"bytes", blob_.add(bytes)}});
    kept_.push_back(std::move(bytes));
    return static_cast<int32_t>(kept_.size() - 1);
  }

 private:
  Blob& blob_;
  nlohmann::json& list_;
  std::vector<std::vector<uint8_t>> kept_;
};

// One model of the page: its triangles grouped by material (three.js draws one group per
// material; faces without a material share a plain grey one at the end), maps and fixations.
nlohmann::json model_json(const ViewerModel& model, const ViewerOptions& options, Blob& blob,
                          ImageTable& images) {
  const TexturedMesh& mesh = *model.mesh;
  const int32_t nf = mesh.num_faces();
  const int32_t nm = static_cast<int32_t>(mesh.materials.size());
  auto material_of = [&](int32_t f) {
    const int32_t m = mesh.face_materials.empty() ? kNone : mesh.face_materials[f];
    return m >= 0 && m < nm ? m : nm;
  };
  std::vector<int32_t> order(nf);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return material_of(a) < material_of(b); });

  const std::vector<Eigen::Vector3f> normals = vertex_normals(mesh);
  std::vector<float> position(9 * static_cast<size_t>(nf));
  std::vector<int8_t> normal(9 * static_cast<size_t>(nf));
  std::vector<float> uv(mesh.has_uvs() ? 6 * static_cast<size_t>(nf) : 0);
  nlohmann::json groups = nlohmann::json::array();
  for (int32_t t = 0; t < nf; ++t) {
    const int32_t f = order[t];
    const int32_t m = material_of(f);
    if (groups.empty() || groups.back()["material"] != m)
      groups.push_back({{"first", t}, {"count", 0}, {"material", m}});
    groups.back()["count"] = groups.back()["count"].get<int32_t>() + 1;
    for (int c = 0; c < 3; ++c) {
      const int32_t v = mesh.face_vertex(f, c);
      for (int k = 0; k < 3; ++k) {
        position[9 * t + 3 * c + k] = mesh.positions[3 * v + k];
        normal[9 * t + 3 * c + k] = static_cast<int8_t>(std::lround(127.f * normals[v][k]));
      }
      if (!uv.empty()) {
        Eigen::Vector2f p = mesh.corner_uv(f, c);
        if (m < nm) p = apply_uv_transform(mesh.materials[m].uv_transform, p);
        uv[6 * t + 2 * c] = p.x();
        uv[6 * t + 2 * c + 1] = p.y();
      }
    }
  }

  nlohmann::json j;
  j["name"] = model.name;
  j["faces"] = nf;
  j["position"] = blob.add(position);
  j["normal"] = blob.add(normal);
  if (!uv.empty()) j["uv"] = blob.add(uv);
  j["face"] = blob.add(order);
  j["groups"] = groups;
  j["materials"] = nlohmann::json::array();
  for (const Material& m : mesh.materials) {
    const int32_t i = m.base_color_image;
    const bool textured = mesh.has_uvs() && i >= 0 && i < static_cast<int32_t>(mesh.images.size());
    j["materials"].push_back({{"name", m.name},
                              {"color",
                               {linear_to_srgb(m.base_color[0]), linear_to_srgb(m.base_color[1]),
                                linear_to_srgb(m.base_color[2])}},
                              {"image", textured ? images.add(mesh.images[i]) : -1},
                              {"wrap", {wrap_name(m.wrap_u), wrap_name(m.wrap_v)}}});
  }
  j["materials"].push_back({{"name", "(none)"},
                            {"color", {0.8, 0.8, 0.8}},
                            {"image", -1},
                            {"wrap", {"repeat", "repeat"}}});
  j["maps"] = nlohmann::json::array();
  for (const ViewerMap& m : model.maps) {
    std::vector<float> unused;
    const std::array<float, 2> lohi = normalize_values(m.values, options.range, &unused);
    j["maps"].push_back(
        {{"label", m.label}, {"lo", lohi[0]}, {"hi", lohi[1]}, {"values", blob.add(m.values)}});
  }
  j["fixations"] = nlohmann::json::array();
  for (const ViewerOptions::Fixation& f : model.fixations) {
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
    for (int c = 0; c < 3; ++c) p += f.barycentric[c] * mesh.position(mesh.face_vertex(f.face, c));
    j["fixations"].push_back({p.x(), p.y(), p.z(), f.duration_s});
  }
  return j;
}

void check_model(const ViewerModel& model) {
  if (model.mesh == nullptr)
    throw InvalidInputError("viewer model '" + model.name + "' has no mesh");
  const TexturedMesh& mesh = *model.mesh;
  const int32_t nf = mesh.num_faces();
  if (nf <= 0) throw InvalidInputError(mesh.source_path + ": the mesh has no faces to show");
  for (const ViewerMap& m : model.maps)
    if (static_cast<int64_t>(m.values.size()) != nf)
      throw InvalidInputError("map '" + m.label + "' has " + std::to_string(m.values.size()) +
                              " values but " + mesh.source_path + " has " + std::to_string(nf) +
                              " faces");
  for (const ViewerOptions::Fixation& f : model.fixations)
    if (f.face < 0 || f.face >= nf)
      throw InvalidInputError("a fixation lies on face " + std::to_string(f.face) + " but " +
                              mesh.source_path + " has " + std::to_string(nf) + " faces");
}

}  // namespace

std::string viewer_html(const TexturedMesh& mesh, const std::vector<ViewerMap>& maps,
                        const ViewerOptions& options) {
  ViewerModel model;
  model.name = options.title.empty() ? std::string("mesh") : options.title;
  model.mesh = &mesh;
  model.maps = maps;
  model.fixations = options.fixations;
  return viewer_html(std::vector<ViewerModel>{std::move(model)}, options);
}

std::string viewer_html(const std::vector<ViewerModel>& models, const ViewerOptions& options) {
  require_viewer();
  if (models.empty()) throw InvalidInputError("the viewer needs at least one mesh");
  size_t nmaps = 0;
  int64_t nf = 0;
  for (const ViewerModel& m : models) {
    check_model(m);
    nmaps += m.maps.size();
    nf += m.mesh->num_faces();
  }
  const std::string mode = options.mode.empty() ? (nmaps == 0 ? "textured" : "heat") : options.mode;
  if (mode != "heat" && mode != "blend" && mode != "textured")
    throw InvalidInputError("viewer mode '" + mode + "': use heat, blend or textured");

  const std::string title = options.title.empty() ? std::string("mesh") : options.title;
  Blob blob;
  nlohmann::json meta;
  meta["name"] = title;
  meta["images"] = nlohmann::json::array();
  ImageTable images(blob, meta["images"]);
  meta["models"] = nlohmann::json::array();
  for (const ViewerModel& m : models)
    meta["models"].push_back(model_json(m, options, blob, images));
  meta["colormaps"] = nlohmann::json::object();
  for (const auto& [name, map] :
       {std::pair{"turbo", Colormap::kTurbo}, std::pair{"viridis", Colormap::kViridis}}) {
    std::vector<int> rgb;
    for (int i = 0; i < 256; ++i)
      for (const uint8_t c : colormap_rgb(map, i / 255.f)) rgb.push_back(c);
    meta["colormaps"][name] = rgb;
  }
  meta["colormap"] = options.range.colormap == Colormap::kViridis ? "viridis" : "turbo";
  meta["mode"] = mode;
  meta["blend"] = options.blend;
  meta["home"] = {{"azimuth", options.azimuth}, {"elevation", options.elevation}};
  meta["turntable"] = {{"axis", options.turntable_axis},
                       {"deg_per_s", options.turntable_deg_per_s}};

  char turntable[64];
  std::snprintf(turntable, sizeof turntable, "%g°/s", std::abs(options.turntable_deg_per_s));
  const std::string summary = !options.summary.empty()
                                  ? options.summary
                                  : std::to_string(nf) + " faces, " + std::to_string(nmaps) +
                                        (nmaps == 1 ? " map" : " maps");

  // Fill the template's placeholders, each once, in the template's own text (never inside what
  // was already put in).
  const std::string_view tpl = assets::viewer_template();
  const std::vector<std::pair<std::string, std::string>> fill = {
      {"@TEXSAL_VERSION@", html_escape(options.generator)},
      {"@TITLE@", html_escape(title)},
      {"@SUMMARY@", html_escape(summary)},
      {"@TURNTABLE@", turntable},
      {"@META@", json_in_script(meta.dump())},
      {"@BLOB@", base64(blob.bytes())},
      {"@SCRIPT@", std::string(assets::viewer_script())},
  };
  std::string html;
  html.reserve(tpl.size() + blob.bytes().size() * 4 / 3 + assets::viewer_script().size() + 4096);
  size_t at = 0;
  while (at < tpl.size()) {
    const size_t next = tpl.find('@', at);
    if (next == std::string_view::npos) {
      html.append(tpl.substr(at));
      break;
    }
    html.append(tpl.substr(at, next - at));
    bool filled = false;
    for (const auto& [key, value] : fill) {
      if (tpl.compare(next, key.size(), key) == 0) {
        html += value;
        at = next + key.size();
        filled = true;
        break;
      }
    }
    if (!filled) {
      html += '@';
      at = next + 1;
    }
  }
  return html;
}

void write_viewer(const std::string& path, const TexturedMesh& mesh,
                  const std::vector<ViewerMap>& maps, const ViewerOptions& options) {
  write_file_atomic(path, viewer_html(mesh, maps, options));
}

void write_viewer(const std::string& path, const std::vector<ViewerModel>& models,
                  const ViewerOptions& options) {
  write_file_atomic(path, viewer_html(models, options));
}

}  // namespace texsal::render
