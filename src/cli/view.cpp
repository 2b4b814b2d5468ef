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
#include "cli/map_options.h"
#include "cli/range_option.h"
#include "texsal/gaze/stimulus.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/viewer.h"
#include "texsal/saliency/face_values.h"

namespace texsal::cli {

namespace {

struct ViewArgs : MapArgs {
  std::string output;
  std::string stimulus;
  std::string title;
};

void add_view_command(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Write one self-contained HTML page to explore the mesh and its maps in a browser");
  add_map_options(cmd, *a);
  cmd->add_option("-o,--output", a->output, "Output .html")->required();
  cmd->add_option("--stimulus", a->stimulus,
                  "Stimulus JSON: the turntable turns about its rotation axis at its speed");
  cmd->add_option("--title", a->title, "Page heading (default: the mesh file's name)");
  cmd->callback([a]() {
    if (file_extension(a->output) != ".html")
      throw InvalidInputError(a->output + ": texsal view writes .html");
    render::require_viewer();
    const render::Shading shading = checked_mode(*a);
    render::ViewerOptions vo;
    vo.range = parse_range(a->range, false);
    vo.range.colormap = parse_colormap(a->colormap);
    vo.blend = a->blend;
    vo.azimuth = a->azimuth;
    vo.elevation = a->elevation;
    vo.mode = a->mode;
    const TexturedMesh mesh = load_mesh(a->mesh);
    warn_without_uvs(mesh, *a, shading);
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
