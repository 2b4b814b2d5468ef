// texsal render MESH [--values A.csv --label "..."]... -o OUT.png
// Publication figures: the textured mesh, heat maps of per-face values, or heat maps blended over
// the texture, one row per map and one column per turntable view, each row with its label and
// colour bar. Ray-traced with Embree (texsal/render).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/figure.h"
#include "cli/fixations_csv.h"
#include "cli/map_options.h"
#include "cli/range_option.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/renderer.h"
#include "texsal/saliency/face_values.h"

namespace texsal::cli {

namespace {

struct RenderArgs : MapArgs {
  std::string output;
  int views = 1;
  double distance = 0, fov = 30;
  std::string size = "800x800";
  bool smooth = false;
  bool transparent = false;
  std::string background = "ffffff";
  int samples = 3;
  int threads = 0;
};

void parse_size(const std::string& s, int* w, int* h) {
  const size_t x = s.find('x');
  try {
    if (x == std::string::npos) throw std::invalid_argument("no x");
    size_t used = 0;
    *w = std::stoi(s.substr(0, x), &used);
    if (used != x) throw std::invalid_argument("width");
    *h = std::stoi(s.substr(x + 1), &used);
    if (used != s.size() - x - 1) throw std::invalid_argument("height");
  } catch (const std::exception&) {
    throw InvalidInputError("--size '" + s + "': use WIDTHxHEIGHT in pixels, e.g. 800x800");
  }
  if (*w < 16 || *h < 16 || *w > 8192 || *h > 8192)
    throw InvalidInputError("--size '" + s + "': each side must lie between 16 and 8192 pixels");
}

std::array<uint8_t, 3> parse_rgb(const std::string& hex) {
  std::string h = hex;
  if (!h.empty() && h[0] == '#') h = h.substr(1);
  if (h.size() != 6 || h.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
    throw InvalidInputError("--background '" + hex + "': use six hex digits, e.g. ffffff");
  std::array<uint8_t, 3> c;
  for (int k = 0; k < 3; ++k)
    c[k] = static_cast<uint8_t>(std::stoi(h.substr(2 * k, 2), nullptr, 16));
  return c;
}

void add_render_command(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Draw the textured mesh and heat maps of per-face values as a PNG figure");
  add_map_options(cmd, *a);
  cmd->add_option("-o,--output", a->output, "Output .png")->required();
  cmd->add_option("--views", a->views, "Turntable views per map (azimuth steps of 360/N)")
      ->check(CLI::Range(1, 36))
      ->capture_default_str();
  cmd->add_option("--distance", a->distance,
                  "Eye distance in bounding radii (0: fit the mesh to the view)")
      ->capture_default_str();
  cmd->add_option("--fov", a->fov, "Vertical field of view, degrees")->capture_default_str();
  cmd->add_option("--size", a->size, "Each view's size, WIDTHxHEIGHT")->capture_default_str();
  cmd->add_flag("--smooth", a->smooth, "Interpolate the heat map between vertices");
  cmd->add_flag("--transparent", a->transparent, "Transparent background");
  cmd->add_option("--background", a->background, "Background colour, hex RRGGBB")
      ->capture_default_str();
  cmd->add_option("--samples", a->samples,
                  "Anti-aliasing: samples x samples rays on silhouettes and creases")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Threads (0: all cores)")->capture_default_str();
  cmd->callback([a]() {
    if (file_extension(a->output) != ".png")
      throw InvalidInputError(a->output + ": texsal render writes .png");
    render::RenderOptions ro;
    ro.mode = checked_mode(*a);
    parse_size(a->size, &ro.width, &ro.height);
    ro.colormap = parse_colormap(a->colormap);
    ro.background = parse_rgb(a->background);
    ro.transparent = a->transparent;
    ro.smooth_heat = a->smooth;
    ro.samples = a->samples;
    ro.threads = a->threads;
    ro.blend = a->blend;
    const HeatmapOptions range = parse_range(a->range, false);
    const render::OrbitOptions base{a->azimuth, a->elevation, a->distance, a->fov};
    (void)render::orbit_camera(render::BoundingSphere{}, base, 1.0);  // checks fov and distance

    const TexturedMesh mesh = load_mesh(a->mesh);
    warn_without_uvs(mesh, *a, ro.mode);
    std::vector<std::vector<float>> maps;
    for (const std::string& v : a->values) maps.push_back(read_face_values(v, mesh.num_faces()));
    FigureOptions fo;
    fo.render = ro;
    fo.orbit = base;
    fo.views = a->views;
    fo.range = range;
    if (!a->fixations.empty()) fo.fixations = read_fixations_csv(a->fixations, mesh.num_faces());
    std::vector<FigureRow> rows;
    for (size_t i = 0; i < maps.size(); ++i)
      rows.push_back({a->labels.empty() ? std::string() : a->labels[i], &maps[i]});
    const render::Renderer renderer(mesh);
    const Image figure = compose_figure(renderer, rows, fo);
    const int nrows = std::max<int>(1, static_cast<int>(maps.size()));
    ensure_parent_directory(a->output);
    const std::vector<uint8_t> png = encode_png(figure);
    write_file_atomic(a->output, png.data(), png.size());
    std::printf("wrote %s: %dx%d, %d map%s x %d view%s of %s (%d faces)\n", a->output.c_str(),
                figure.width, figure.height, nrows, nrows == 1 ? "" : "s", a->views,
                a->views == 1 ? "" : "s", a->mesh.c_str(), mesh.num_faces());
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(35, add_render_command);

}  // namespace texsal::cli
