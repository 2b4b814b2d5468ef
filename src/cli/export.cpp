// texsal export MESH [--values FACE.csv | --feature NAME] -o OUT.{glb,ply,obj}
// A heat-map coloured mesh from a per-face CSV or a per-face feature; with neither, the mesh
// re-saved.
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "cli/range_option.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/curvature.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/ply_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/saliency/face_values.h"
#include "texsal/texture/heatmap.h"
#include "texsal/texture/uv_grid.h"

namespace texsal::cli {

namespace {

struct ExportArgs {
  std::string mesh;
  std::string values;
  std::string feature;
  std::string output;
  std::string csv;
  std::string colormap = "turbo";
  std::string range;
};

const char* kFeatures = "gaussian-curvature, mean-curvature, color-variance, area";

std::vector<float> face_feature(const TexturedMesh& mesh, const std::string& name) {
  if (name == "area") return compute_face_geometry(mesh.positions, mesh.faces).areas;
  if (name == "color-variance") return face_color_variance(mesh);
  if (name == "gaussian-curvature" || name == "mean-curvature") {
    const Topology topo = build_topology(mesh);
    const Curvature k = compute_curvature(mesh, topo);
    return name == "gaussian-curvature" ? k.face_gaussian : k.face_mean;
  }
  throw InvalidInputError("--feature '" + name + "' is unknown; use one of: " + kFeatures);
}

}  // namespace

namespace {
void add_export_command(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export", "Write a heat-map coloured mesh (.glb or .ply) from per-face values or a feature");
  cmd->add_option("mesh", a->mesh, "Mesh file (.obj, .gltf, .glb)")->required();
  auto* values = cmd->add_option(
      "--values", a->values, "Per-face CSV (one value per line, #F lines, the mesh's face order)");
  cmd->add_option("--feature", a->feature, std::string("Per-face feature to show: ") + kFeatures)
      ->excludes(values);
  cmd->add_option("-o,--output", a->output,
                  "Output .glb or .ply (heat map), or .obj/.glb (re-save)")
      ->required();
  cmd->add_option("--csv", a->csv, "Also write the shown per-face values to this CSV");
  cmd->add_option("--colormap", a->colormap, "turbo or viridis")->capture_default_str();
  cmd->add_option("--range", a->range,
                  "Colour range: minmax (default for --values), percentile (1st-99th, default for "
                  "--feature) or LO,HI");
  cmd->callback([a]() {
    const std::string ext = file_extension(a->output);
    const bool heat = !a->values.empty() || !a->feature.empty();
    if (heat && ext != ".glb" && ext != ".ply") {
      throw InvalidInputError(a->output + ": a heat map is written as .glb or .ply");
    }
    if (!heat && ext != ".glb" && ext != ".ply" && ext != ".obj") {
      throw InvalidInputError(a->output + ": use .obj, .glb or .ply");
    }
    HeatmapOptions opt = parse_range(a->range, !a->feature.empty());
    opt.colormap = parse_colormap(a->colormap);
    LoadOptions load;
    load.load_images = !heat || a->feature == "color-variance";
    const TexturedMesh mesh = load_mesh(a->mesh, load);
    ensure_parent_directory(a->output);
    if (!a->csv.empty()) ensure_parent_directory(a->csv);
    if (!heat) {
      if (ext == ".ply") {
        save_ply(mesh, a->output);
      } else {
        save_mesh(mesh, a->output);
      }
      std::printf("wrote %s (%d faces)\n", a->output.c_str(), mesh.num_faces());
      return;
    }
    const std::vector<float> v = a->values.empty() ? face_feature(mesh, a->feature)
                                                   : read_face_values(a->values, mesh.num_faces());
    if (!a->csv.empty()) write_face_values(a->csv, v);
    std::vector<float> t;
    const auto range = normalize_values(v, opt, &t);
    if (ext == ".ply") {
      std::vector<uint8_t> rgb(v.size() * 3);
      for (size_t f = 0; f < v.size(); ++f) {
        const auto c = colormap_rgb(opt.colormap, t[f]);
        rgb[3 * f] = c[0];
        rgb[3 * f + 1] = c[1];
        rgb[3 * f + 2] = c[2];
      }
      TexturedMesh geometry = mesh;
      geometry.colors.clear();
      save_ply(geometry, a->output, rgb);
    } else {
      save_mesh(make_heatmap_mesh(mesh, v, opt), a->output);
    }
    std::printf("wrote %s: %d faces, %s coloured %s over [%g, %g]\n", a->output.c_str(),
                mesh.num_faces(), a->values.empty() ? a->feature.c_str() : a->values.c_str(),
                a->colormap.c_str(), static_cast<double>(range[0]), static_cast<double>(range[1]));
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(30, add_export_command);

}  // namespace texsal::cli
