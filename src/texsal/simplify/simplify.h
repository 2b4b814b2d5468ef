// Saliency-guided edge-collapse simplification of textured meshes (the paper's application).
//
// Quadrics over position and UV (quadric.h, Garland & Heckbert 1998) live on wedges: a wedge is a
// (welded position, UV, material) triple, so a vertex on a UV seam or material boundary has one
// wedge per side and each side keeps its own UV. Topology is taken on welded positions (weld.h).
//
// Vertex kinds (as in meshoptimizer), from the "special" edges at a vertex (an edge is special if
// it is a boundary edge, or its two faces use different wedges at either end: a UV seam or a
// material boundary):
//   manifold  no special edge: one wedge; may move anywhere (optimal 5D placement);
//   curve     exactly two special edges of one type: may only slide along them, so a seam or an
//             unlocked boundary keeps its polyline and every side keeps its chart;
//   locked    anything else (seam corners and ends, non-manifold edges, open boundaries while
//             `lock_boundary`): never moves.
// Placement: a manifold pair goes to the 5D optimum of its summed quadric (falling back to the
// ends or the midpoint when the system is singular, the optimum is more than an edge length away,
// or it is invalid); a curve pair to the end or midpoint of its edge, each side's UV interpolated
// on its own chart; anything into a locked or curve vertex stays at that vertex.
// A collapse (r -> s) is taken only if it keeps the link condition (no new non-manifold edge, no
// duplicate face), turns no face normal by more than acos(min_normal_cos) nor leaves one more
// than 90 degrees from its input face, creates no face of near-zero area, and flips no UV
// triangle. Priority queue with lazy deletion, rebuilt when it runs dry (up to 16 passes).
// Cost O(#F log #F) on meshes of bounded valence; single-threaded.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// Default saliency strength: a vertex of normalised saliency s in [0, 1] gets the importance
/// weight 1 + kDefaultSaliencyStrength * s (see SimplifyOptions::strength).
inline constexpr double kDefaultSaliencyStrength = 24.0;

struct SimplifyOptions {
  /// Target face count; if < 0, `target_ratio` * #F (rounded) is used.
  int64_t target_faces = -1;
  /// Fraction of the input faces to keep, in (0, 1]; used when target_faces < 0.
  double target_ratio = 0.5;
  /// Per-face saliency, #F values in the mesh's face order, or empty for plain quadrics.
  /// Mapping: values are clamped at 0 and divided by their maximum (s_f in [0, 1]); a vertex gets
  /// the area-weighted mean s_v of its faces, and the importance weight
  ///   w_v = 1 + strength * s_v,
  /// which multiplies every quadric the vertex gathers (so collapses there cost w_v times more,
  /// continuously; no threshold). With quadric error ~ h^4 for edge length h on a curved
  /// surface, a weight w makes edges there about w^(1/4) times shorter: 25 gives ~2.2x. The
  /// default 24 is the smallest round value that met the goal on the shared meshes
  /// (saliency-weighted RMS <= 0.7x plain at equal face count, Hausdorff <= 1.3x; bench/
  /// simplify_bench.cpp: 12 gave 0.72x / 1.16x, 24 gave 0.68x / 1.20x).
  std::vector<float> saliency;
  double strength = kDefaultSaliencyStrength;
  /// Weight of UV against position in the quadric, with positions measured in bounding-box
  /// diagonals and UVs in texture units: 1 means a UV error of 1 texture width costs as much as a
  /// distance of one diagonal.
  double uv_weight = 1.0;
  /// Open boundaries stay exactly as they are (their vertices are locked). If false, boundary
  /// vertices may slide along the boundary.
  bool lock_boundary = true;
  /// A collapse is rejected if a face normal turns by more than acos(min_normal_cos).
  double min_normal_cos = 0.2;
};

enum class StopReason {
  kTargetReached,    ///< face count <= target
  kNoValidCollapse,  ///< every remaining collapse would break a seam, boundary or the topology
  kNothingToDo,      ///< target >= input face count: the mesh is returned unchanged
};

const char* to_string(StopReason reason);

struct SimplifyResult {
  /// The simplified mesh: materials and images as the input (same indices), positions of the
  /// surviving vertices, per-corner UVs (seams kept), face_materials from each face's origin.
  TexturedMesh mesh;
  /// #F_out: the input face each output face came from (faces keep their identity through
  /// collapses; only their corners move).
  std::vector<int32_t> provenance;
  /// #F_out saliency carried to the output (empty without input saliency): the area-weighted mean
  /// over the input faces merged into each output face (a face removed by a collapse hands its
  /// area and saliency mass to the faces that replace it across the collapsed edge).
  std::vector<float> saliency;
  StopReason stop_reason = StopReason::kTargetReached;
  int64_t target_faces = 0;
  int64_t input_faces = 0;
  int64_t collapses = 0;
  int32_t passes = 0;  ///< queue rebuilds: a collapse rejected once is retried in the next pass
  int64_t dropped_collapsed_faces = 0;  ///< input faces with a repeated welded vertex (removed)
  int64_t locked_vertices = 0;          ///< welded vertices of kind locked
  int64_t nonmanifold_edges = 0;        ///< input edges with 3+ faces (their vertices locked)
  double max_cost = 0.0;                ///< largest quadric cost taken (diagonal^2 units)
  /// One line for the user: what was reached and, if the target was not, why.
  std::string message;
};

/// Throws InvalidInputError naming mesh.source_path for an empty mesh, a target above the
/// input's face count or not positive, a ratio outside (0, 1], a saliency vector of the wrong
/// length or with non-finite values. Non-manifold input is simplified where it can be (vertices
/// on non-manifold edges stay fixed) and reported in the result.
SimplifyResult simplify(const TexturedMesh& mesh, const SimplifyOptions& options);

}  // namespace texsal
