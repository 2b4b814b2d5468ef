// Saliency-guided edge-collapse simplification of textured meshes (the paper's application).
//
// Quadrics over position and UV (quadric.h, Garland & Heckbert 1998) live on wedges: a wedge is a
// (welded position, UV, material) triple, so a vertex on a UV seam or material boundary has one
// wedge per side and each side keeps its own UV. Topology is taken on welded positions (weld.h).
//
// Back-to-back duplicate faces (a face and its reverse on the same welded vertices: a
// double-sided sheet) would make the whole sheet non-manifold; the later face of each pair gets
// copies of its vertices instead, so each side is a manifold layer of its own, joined to the other
// at the (locked) rim.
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
// duplicate face: a valence-3 r inside the triangle of its neighbours may go unless that
// triangle is already a face), turns no face normal by more than acos(min_normal_cos) nor
// leaves one more than 90 degrees from its input face, creates no face of near-zero area, and
// flips no UV triangle. Priority queue with lazy deletion (a collapse re-evaluates the edges at
// its surviving vertex at once: their costs need not grow, since a placement that falls back to
// the segment candidates depends on where the vertices are), rebuilt when it runs dry (up to 16
// passes). Cost O(#F log #F) on meshes of bounded valence.
//
// Two phases (SimplifyOptions::parts): first the mesh is cut into `parts` parts of equal vertex
// count (recursive median cuts), and each part runs its own greedy order on the edges between
// its free vertices (those with no neighbour in another part), the parts on threads, in rounds
// of a rising cost bound so they keep step in cost; then one global greedy order takes the rest
// (an eighth of the collapses, at least) and the cuts. Threads (SimplifyOptions::threads) also
// classify beside the face quadrics and evaluate every edge for the queue. The parts, rounds and
// orders do not depend on the thread count, nor does the result. With saliency and a Hausdorff
// guard, one more plain run. How it works in full, and the measurements behind the defaults:
// docs/simplify.md.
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
/// Default SimplifyOptions::hausdorff_guard.
inline constexpr double kDefaultHausdorffGuard = 0.0;
/// Default SimplifyOptions::parts.
inline constexpr int kDefaultSimplifyParts = 4;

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
  /// continuously; no threshold); the 1 keeps non-salient parts from being emptied. Salient
  /// regions come out denser (docs/simplify.md: how the density follows w, and the bench
  /// figures behind the default).
  std::vector<float> saliency;
  /// The importance weight's slope (above); >= 0, 0 weighs every vertex 1. Default 24.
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
  /// Hausdorff guard (with saliency only; 0, the default, turns it off): a plain run to the same
  /// target first (the probe) gives its largest collapse cost c0; the weighted run then takes a
  /// collapse whose unweighted cost (its cost over the merged wedges' area-weighted importance)
  /// exceeds hausdorff_guard x c0 only once no collapse under that bound is left. Costs are mean
  /// squared distances, so 1.69 = 1.3^2 aims at a Hausdorff distance of at most ~1.3x the plain
  /// one. It trades the weighting's gain for a bounded worst case and costs one extra plain run
  /// to the same target. >= 0.
  double hausdorff_guard = kDefaultHausdorffGuard;
  /// Parts of the first phase, whose collapses run on threads (1 to 64; 1: no first phase, one
  /// global greedy order from the start). The first phase runs only when at least 4,096 faces
  /// are to go. Default 4. More parts change which collapses are made (not their checks), so
  /// the output depends on `parts` (never on `threads`).
  int parts = kDefaultSimplifyParts;
  /// Threads for the parallel parts (classification beside the face quadrics; evaluating every
  /// edge when the queue is filled; the first phase's parts); 0: the hardware's. The result is
  /// the same for any thread count.
  int threads = 0;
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
  int64_t part_collapses = 0;  ///< of them, made in the first phase (SimplifyOptions::parts)
  int32_t passes = 0;  ///< queue rebuilds: a collapse rejected once is retried in the next pass
  int64_t dropped_collapsed_faces = 0;  ///< input faces with a repeated welded vertex (removed)
  int64_t locked_vertices = 0;          ///< welded vertices of kind locked
  int64_t nonmanifold_edges = 0;        ///< input edges with 3+ faces (their vertices locked)
  /// Faces that repeat another face reversed (a double-sided sheet): simplified as a second
  /// layer of their own (the file comment above), so they do not count as non-manifold.
  int64_t back_to_back_faces = 0;
  double max_cost = 0.0;   ///< largest cost taken: a mean squared distance, diagonal^2 units
  double guard_cap = 0.0;  ///< the Hausdorff guard's bound on unweighted cost (0: no guard)
  /// When the target is not reached: what is left and why no collapse is (zeros otherwise).
  struct StopDetail {
    int64_t vertices = 0;            ///< welded vertices left
    int64_t locked_boundary = 0;     ///< of them locked on an open boundary (lock_boundary)
    int64_t locked_seam = 0;         ///< locked seam or material-boundary corners and ends
    int64_t locked_both = 0;         ///< locked where a seam meets an open boundary
    int64_t locked_nonmanifold = 0;  ///< locked on non-manifold edges or fans
    int64_t edges = 0;               ///< edges left
    int64_t edges_locked = 0;        ///< joining two locked vertices
    int64_t edges_constrained = 0;   ///< would move a seam, material or boundary curve off itself
    int64_t edges_invalid = 0;       ///< would fold, flip, pinch or duplicate faces
  } stop_detail;
  /// One line for the user: what was reached and, if the target was not, why.
  std::string message;
};

/// Throws InvalidInputError naming mesh.source_path for an empty mesh, a target above the
/// input's face count or not positive, a ratio outside (0, 1], a saliency vector of the wrong
/// length or with non-finite values. Non-manifold input is simplified where it can be (vertices
/// on non-manifold edges stay fixed) and reported in the result.
SimplifyResult simplify(const TexturedMesh& mesh, const SimplifyOptions& options);

}  // namespace texsal
