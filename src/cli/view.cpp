// texsal view MESH [--values A.csv --label "..."]... -o OUT.html
// One self-contained HTML page (texsal/render/viewer.h): the textured mesh and its per-face maps
// in three.js, opening from file:// with no network: orbit, switch maps, texture / heat / blend,
// colour map and range, click a face for its values, the study's turntable, save a PNG.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/fixations_csv.h"
#include "cli/range_option.h"
#include "texsal/gaze/stimulus.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/viewer.h"
#include "texsal/saliency/face_values.h"

namespace texsal::cli {

namespace {

struct ViewArgs {
  std::string mesh;
  std::vector<std::string> values;
  std::vector<std::string> labels;
  std::string output;
  std::string mode;
  float blend = 0.6f;
  std::string colormap = "turbo";
  std::string range;
  std::string stimulus;
  std::string fixations;
  std::string title;
  double azimuth = 30, elevation = 15;
};

void add_view_command(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Write one self-contained HTML page to explore the mesh and its maps in a browser");
  cmd->add_option("mesh", a->mesh, "Mesh file (.obj, .gltf, .glb)")->required();
  cmd->add_option("--values", a->values,
                  "Per-face CSV (one value per line, the mesh's face order); repeat for more maps");
  cmd->add_option("--label", a->labels, "Label of each --values map, in the same order");
  cmd->add_option("-o,--output", a->output, "Output .html")->required();
  cmd->add_option("--mode", a->mode,
                  "Starting view: heat, blend or textured (default: heat with --values)");
  cmd->add_option("--blend", a->blend, "Weight of the heat map over the texture in blend mode")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--colormap", a->colormap, "Starting colour map: turbo or viridis")
      ->capture_default_str();
  cmd->add_option("--range", a->range,
                  "Starting colour range of each map: minmax (default), percentile or LO,HI");
  cmd->add_option("--stimulus", a->stimulus,
                  "Stimulus JSON: the turntable turns about its rotation axis at its speed");
  cmd->add_option("--fixations", a->fixations,
                  "fixations.csv from texsal gaze: drawn as dots sized by duration");
  cmd->add_option("--title", a->title, "Page heading (default: the mesh file's name)");
  cmd->add_option("--azimuth", a->azimuth, "Home view: degrees about +y; 0 looks at the +z side")
      ->capture_default_str();
  cmd->add_option("--elevation", a->elevation, "Home view: degrees above the horizontal")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  cmd->callback([a]() {
    if (file_extension(a->output) != ".html")
      throw InvalidInputError(a->output + ": texsal view writes .html");
    if (!a->labels.empty() && a->labels.size() != a->values.size())
      throw InvalidInputError("--label is given " + std::to_string(a->labels.size()) +
                              " times for " + std::to_string(a->values.size()) +
                              " --values maps; give one label per map, or none");
    if (!render::viewer_available())
      throw InvalidInputError(
          "this texsal was built without the web viewer (no web/node_modules at build time): "
          "run scripts/setup, which installs it, then rebuild");
    render::ViewerOptions vo;
    vo.range = parse_range(a->range, false);
    vo.range.colormap = parse_colormap(a->colormap);
    vo.blend = a->blend;
    vo.azimuth = a->azimuth;
    vo.elevation = a->elevation;
    vo.mode = a->mode;
    if (!vo.mode.empty() && vo.mode != "heat" && vo.mode != "blend" && vo.mode != "textured")
      throw InvalidInputError("--mode '" + vo.mode + "': use heat, blend or textured");
    if (vo.mode != "" && vo.mode != "textured" && a->values.empty())
      throw InvalidInputError("--mode " + vo.mode + " needs at least one --values map");

    const TexturedMesh mesh = load_mesh(a->mesh);
    if (!mesh.has_uvs() && vo.mode != "heat" && !(vo.mode.empty() && !a->values.empty()))
      std::fprintf(stderr,
                   "texsal: warning: %s has no texture coordinates: the textured view shows its "
                   "base colours with shading\n",
                   a->mesh.c_str());
    std::vector<render::ViewerMap> maps;
    for (size_t i = 0; i < a->values.size(); ++i) {
      const std::string label =
          a->labels.empty() ? std::filesystem::path(a->values[i]).stem().string() : a->labels[i];
      maps.push_back({label, read_face_values(a->values[i], mesh.num_faces())});
    }
    if (!a->stimulus.empty()) {
      const Stimulus s = read_stimulus(a->stimulus);
      vo.turntable_axis = {s.axis.x(), s.axis.y(), s.axis.z()};
      vo.turntable_deg_per_s = s.deg_per_s;
    }
    if (!a->fixations.empty()) vo.fixations = read_fixations_csv(a->fixations, mesh.num_faces());
    vo.title = a->title.empty() ? std::filesystem::path(a->mesh).filename().string() : a->title;
    vo.generator = std::string("texsal ") + TEXSAL_VERSION;
    ensure_parent_directory(a->output);
    const std::string html = render::viewer_html(mesh, maps, vo);
    write_file_atomic(a->output, html);
    std::printf("wrote %s: %.1f MB, %d faces, %zu map%s, %zu image%s\n", a->output.c_str(),
                html.size() / 1e6, mesh.num_faces(), maps.size(), maps.size() == 1 ? "" : "s",
                mesh.images.size(), mesh.images.size() == 1 ? "" : "s");
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(36, add_view_command);

}  // namespace texsal::cli
