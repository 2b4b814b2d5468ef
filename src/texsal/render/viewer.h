// The self-contained web viewer of `texsal view`: one HTML file that holds the page script, the
// three.js it was bundled with, the mesh (per-corner positions, normals and UVs), its textures (the
// original encoded bytes) and every per-face map, and opens from file:// with no network. The
// page's source is web/src/ (viewer.html, viewer.js); the build bundles it with three.js
// (web/package.json pins the versions) and links it into this module (viewer_assets.h).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/texture/heatmap.h"

namespace texsal::render {

struct ViewerMap {
  std::string label;
  std::vector<float> values;  ///< one per face, the mesh's face order
};

struct ViewerOptions {
  std::string title;     ///< the page's heading (e.g. the mesh file's name)
  std::string summary;   ///< a line under it; empty: "<F> faces, <N> maps"
  std::string mode;      ///< starting view: "heat", "blend" or "textured"; empty: heat with maps
  float blend = 0.6f;    ///< weight of the heat map over the texture in blend mode
  HeatmapOptions range;  ///< colour map and range rule of every map (range editable in the page)
  /// The home view, as texsal render's --azimuth and --elevation (degrees).
  double azimuth = 30, elevation = 15;
  /// The study's turntable (a stimulus JSON's rotation): axis in the mesh's frame, degrees/s.
  std::array<double, 3> turntable_axis{0.0, 1.0, 0.0};
  double turntable_deg_per_s = -15.0;
  /// Fixations drawn as dots on the surface: face, barycentric coordinates, duration in seconds.
  struct Fixation {
    int32_t face = 0;
    std::array<float, 3> barycentric{1.f / 3, 1.f / 3, 1.f / 3};
    float duration_s = 0.f;
  };
  std::vector<Fixation> fixations;
  std::string generator = "texsal";  ///< written into the page's <meta name="generator">
};

/// One mesh of a page with several side by side (e.g. simplify's input and output): its maps go
/// by label, so choosing a map shows each mesh's map of that label, on one colour range.
struct ViewerModel {
  std::string name;                    ///< shown above it
  const TexturedMesh* mesh = nullptr;  ///< not owned; must outlive the call
  std::vector<ViewerMap> maps;
  std::vector<ViewerOptions::Fixation> fixations;
};

/// Whether this build holds the viewer's page and three.js (the build needs Node.js and the npm
/// packages that scripts/setup installs into web/node_modules).
bool viewer_available();
/// Throws InvalidInputError saying how to get the viewer when !viewer_available().
void require_viewer();

/// The whole HTML page. Throws InvalidInputError for a mesh without faces, a map of the wrong
/// length (naming its label) or a fixation on a face the mesh does not have, and
/// InvalidInputError when !viewer_available().
std::string viewer_html(const TexturedMesh& mesh, const std::vector<ViewerMap>& maps,
                        const ViewerOptions& options);

/// The page for several meshes side by side, in a row across the home view. options.fixations is
/// not used (each model has its own). Throws as above, naming the mesh.
std::string viewer_html(const std::vector<ViewerModel>& models, const ViewerOptions& options);

/// viewer_html, written atomically to `path`.
void write_viewer(const std::string& path, const TexturedMesh& mesh,
                  const std::vector<ViewerMap>& maps, const ViewerOptions& options);
void write_viewer(const std::string& path, const std::vector<ViewerModel>& models,
                  const ViewerOptions& options);

}  // namespace texsal::render
