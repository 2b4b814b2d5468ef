// texsal info MESH [--json]: what a mesh file holds and how its topology looks.
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"

namespace texsal::cli {

namespace {

struct InfoArgs {
  std::string mesh;
  bool json = false;
};

nlohmann::json mesh_info(const TexturedMesh& mesh, const Topology& topo) {
  nlohmann::json j;
  j["file"] = mesh.source_path;
  j["faces"] = mesh.num_faces();
  j["vertices"] = mesh.num_vertices();
  j["welded_vertices"] = topo.weld.num_welded;
  j["uvs"] = mesh.num_uvs();
  j["vertex_colors"] = !mesh.colors.empty();
  j["edges"] = topo.num_edges;
  j["boundary_edges"] = topo.num_boundary_edges;
  j["nonmanifold_edges"] = topo.num_nonmanifold_edges;
  j["components"] = topo.num_components;
  j["closed_manifold"] = topo.is_closed_manifold();
  j["degenerate_faces"] = count_degenerate_faces(mesh);
  const auto [lo, hi] = bounding_box(mesh);
  j["bbox_min"] = {lo.x(), lo.y(), lo.z()};
  j["bbox_max"] = {hi.x(), hi.y(), hi.z()};
  j["bbox_diagonal"] = (hi - lo).norm();

  // UV range over the corners that have UVs.
  double ulo = std::numeric_limits<double>::infinity(), vlo = ulo, uhi = -ulo, vhi = -ulo;
  int64_t corners_without_uv = 0;
  for (size_t k = 0; k < mesh.face_uvs.size(); ++k) {
    const int32_t t = mesh.face_uvs[k];
    if (t == kNone) {
      ++corners_without_uv;
      continue;
    }
    ulo = std::min<double>(ulo, mesh.uvs[2 * t]);
    uhi = std::max<double>(uhi, mesh.uvs[2 * t]);
    vlo = std::min<double>(vlo, mesh.uvs[2 * t + 1]);
    vhi = std::max<double>(vhi, mesh.uvs[2 * t + 1]);
  }
  if (mesh.face_uvs.empty()) corners_without_uv = 3LL * mesh.num_faces();
  if (ulo <= uhi) {
    j["uv_range"] = {{"u", {ulo, uhi}}, {"v", {vlo, vhi}}};
  } else {
    j["uv_range"] = nullptr;
  }
  j["corners_without_uv"] = corners_without_uv;

  std::vector<int64_t> faces_per_material(mesh.materials.size(), 0);
  int64_t faces_without_material = 0;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const int32_t m = mesh.face_materials.empty() ? kNone : mesh.face_materials[f];
    if (m == kNone) {
      ++faces_without_material;
    } else {
      ++faces_per_material[m];
    }
  }
  j["faces_without_material"] = faces_without_material;
  nlohmann::json mats = nlohmann::json::array();
  for (size_t m = 0; m < mesh.materials.size(); ++m) {
    const Material& mat = mesh.materials[m];
    nlohmann::json jm;
    jm["name"] = mat.name;
    jm["faces"] = faces_per_material[m];
    jm["base_color"] = mat.base_color;
    jm["image"] = mat.base_color_image == kNone ? nlohmann::json(nullptr)
                                                : nlohmann::json(mat.base_color_image);
    mats.push_back(jm);
  }
  j["materials"] = mats;
  nlohmann::json imgs = nlohmann::json::array();
  for (const Image& img : mesh.images) {
    imgs.push_back({{"name", img.name},
                    {"width", img.width},
                    {"height", img.height},
                    {"channels", img.channels},
                    {"mime_type", img.mime_type}});
  }
  j["textures"] = imgs;
  return j;
}

void print_text(const nlohmann::json& j) {
  std::printf("%s\n", j["file"].get<std::string>().c_str());
  std::printf("  faces            %lld\n", j["faces"].get<long long>());
  std::printf("  vertices         %lld (%lld after welding duplicates)\n",
              j["vertices"].get<long long>(), j["welded_vertices"].get<long long>());
  std::printf("  edges            %lld: %lld boundary, %lld non-manifold%s\n",
              j["edges"].get<long long>(), j["boundary_edges"].get<long long>(),
              j["nonmanifold_edges"].get<long long>(),
              j["closed_manifold"].get<bool>() ? " (closed 2-manifold)" : "");
  std::printf("  components       %lld\n", j["components"].get<long long>());
  std::printf("  degenerate faces %lld\n", j["degenerate_faces"].get<long long>());
  const auto& lo = j["bbox_min"];
  const auto& hi = j["bbox_max"];
  std::printf("  bounding box     [%g, %g, %g] .. [%g, %g, %g], diagonal %g\n", lo[0].get<double>(),
              lo[1].get<double>(), lo[2].get<double>(), hi[0].get<double>(), hi[1].get<double>(),
              hi[2].get<double>(), j["bbox_diagonal"].get<double>());
  if (j["uv_range"].is_null()) {
    std::printf("  uv range         none (no texture coordinates)\n");
  } else {
    const auto& r = j["uv_range"];
    std::printf("  uv range         u [%g, %g], v [%g, %g]%s\n", r["u"][0].get<double>(),
                r["u"][1].get<double>(), r["v"][0].get<double>(), r["v"][1].get<double>(),
                (r["u"][0].get<double>() < 0 || r["u"][1].get<double>() > 1 ||
                 r["v"][0].get<double>() < 0 || r["v"][1].get<double>() > 1)
                    ? " (outside [0,1]: tiling)"
                    : "");
  }
  if (j["corners_without_uv"].get<long long>() > 0) {
    std::printf("  corners w/o uv   %lld\n", j["corners_without_uv"].get<long long>());
  }
  std::printf("  vertex colours   %s\n", j["vertex_colors"].get<bool>() ? "yes" : "no");
  std::printf("  materials        %zu\n", j["materials"].size());
  for (const auto& m : j["materials"]) {
    std::string image = "no texture";
    if (!m["image"].is_null()) {
      const auto& t = j["textures"][m["image"].get<size_t>()];
      image = t["name"].get<std::string>() + " " + std::to_string(t["width"].get<int>()) + "x" +
              std::to_string(t["height"].get<int>());
    }
    std::printf("    %-24s %8lld faces  %s\n", m["name"].get<std::string>().c_str(),
                m["faces"].get<long long>(), image.c_str());
  }
  if (j["faces_without_material"].get<long long>() > 0) {
    std::printf("    (no material)            %8lld faces\n",
                j["faces_without_material"].get<long long>());
  }
}

}  // namespace

namespace {
void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd =
      app.add_subcommand("info", "Print faces, materials, textures, UVs and topology of a mesh");
  cmd->add_option("mesh", args->mesh, "Mesh file (.obj, .gltf, .glb)")->required();
  cmd->add_flag("--json", args->json, "Print JSON instead of text");
  cmd->callback([args]() {
    const TexturedMesh mesh = load_mesh(args->mesh);
    const Topology topo = build_topology(mesh);
    const nlohmann::json j = mesh_info(mesh, topo);
    if (args->json) {
      std::printf("%s\n", j.dump(2).c_str());
    } else {
      print_text(j);
    }
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(10, add_info_command);

}  // namespace texsal::cli
