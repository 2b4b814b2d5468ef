// The options that texsal render and texsal view share: the mesh, its --values/--label maps,
// what the surface shows (--mode, --blend), the colour map and range, the home view's angles and
// the fixations; with their checks and the no-UV warning. Header-only.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "texsal/mesh/error.h"
#include "texsal/mesh/textured_mesh.h"
#include "texsal/render/renderer.h"

namespace texsal::cli {

struct MapArgs {
  std::string mesh;
  std::vector<std::string> values;
  std::vector<std::string> labels;
  std::string mode;  ///< "" = heat with --values, else textured
  float blend = 0.6f;
  std::string colormap = "turbo";
  std::string range;
  double azimuth = 30, elevation = 15;
  std::string fixations;
};

/// Adds the shared options to `cmd`.
inline void add_map_options(CLI::App* cmd, MapArgs& a) {
  cmd->add_option("mesh", a.mesh, "Mesh file (.obj, .gltf, .glb)")->required();
  cmd->add_option("--values", a.values,
                  "Per-face CSV (one value per line, the mesh's face order); repeat for more maps");
  cmd->add_option("--label", a.labels, "Label of each --values map, in the same order");
  cmd->add_option("--mode", a.mode,
                  "textured, heat or blend (default: heat with --values, else textured)");
  cmd->add_option("--blend", a.blend, "Weight of the heat map over the texture in blend mode")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--colormap", a.colormap, "turbo or viridis")->capture_default_str();
  cmd->add_option("--range", a.range,
                  "Colour range of each map: minmax (default), percentile or LO,HI");
  cmd->add_option("--azimuth", a.azimuth, "Degrees about +y; 0 looks at the +z side")
      ->capture_default_str();
  cmd->add_option("--elevation", a.elevation, "Degrees above the horizontal")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  cmd->add_option("--fixations", a.fixations,
                  "fixations.csv from texsal gaze: dots on the surface, sized by duration");
}

/// The surface's shading from --mode. Throws InvalidInputError for an unknown mode, a heat or
/// blend mode without maps, or a --label count that is not the --values count (and not 0).
inline render::Shading checked_mode(const MapArgs& a) {
  if (!a.labels.empty() && a.labels.size() != a.values.size())
    throw InvalidInputError("--label is given " + std::to_string(a.labels.size()) + " times for " +
                            std::to_string(a.values.size()) +
                            " --values maps; give one label per map, or none");
  const std::string mode = a.mode.empty() ? (a.values.empty() ? "textured" : "heat") : a.mode;
  render::Shading s;
  if (mode == "textured") {
    s = render::Shading::kTextured;
  } else if (mode == "heat") {
    s = render::Shading::kHeat;
  } else if (mode == "blend") {
    s = render::Shading::kBlend;
  } else {
    throw InvalidInputError("--mode '" + mode + "': use heat, blend or textured");
  }
  if (s != render::Shading::kTextured && a.values.empty())
    throw InvalidInputError("--mode " + mode + " needs at least one --values map");
  return s;
}

/// The warning for a mesh without UVs whose texture would show (textured and blend modes).
inline void warn_without_uvs(const TexturedMesh& mesh, const MapArgs& a, render::Shading s) {
  if (s != render::Shading::kHeat && !mesh.has_uvs())
    std::fprintf(stderr,
                 "texsal: warning: %s has no texture coordinates: the texture cannot show, so "
                 "the surface shows its base colours with shading\n",
                 a.mesh.c_str());
}

}  // namespace texsal::cli
