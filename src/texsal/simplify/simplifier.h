// Internal to the simplify module (not part of the API; simplify.h is): the Simplifier behind
// simplify() and the data it works on. One Simplifier is one run to one target (simplify() makes
// a second, plain one for the Hausdorff guard's probe). Its methods live in four files by
// responsibility:
//   classify.cpp  welding, wedges, the back-to-back split, vertex kinds and special edges;
//   collapse.cpp  quadrics, the cost and placement of a collapse, its checks, applying it;
//   schedule.cpp  the queues, the two phases (parts, lanes, rounds) and the passes;
//   output.cpp    the result mesh, provenance, carried saliency and why a run stopped.
// How it works, and the measurements behind its choices: docs/simplify.md.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cassert>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/simplify/face_lists.h"
#include "texsal/simplify/quadric.h"
#include "texsal/simplify/simplify.h"
#include "texsal/util/parallel.h"

namespace texsal {
namespace simplify_internal {

enum class Kind : uint8_t { kManifold, kCurve, kLocked };

struct Wedge {
  int32_t vertex = kNone;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  bool has_uv = false;
  int32_t material = kNone;
};

/// A vector of at most N elements in place (a collapse has at most two merged wedge pairs, two
/// new UVs, three placements): no allocation and no indirection per evaluated collapse.
template <typename T, int N>
class SmallVec {
 public:
  T* begin() { return v_; }
  T* end() { return v_ + n_; }
  const T* begin() const { return v_; }
  const T* end() const { return v_ + n_; }
  size_t size() const { return static_cast<size_t>(n_); }
  bool empty() const { return n_ == 0; }
  void clear() { n_ = 0; }
  void push_back(const T& x) {
    assert(n_ < N);
    v_[n_++] = x;
  }
  T& operator[](size_t i) { return v_[i]; }
  const T& operator[](size_t i) const { return v_[i]; }
  const T& front() const { return v_[0]; }
  void pop_front() {
    for (int i = 1; i < n_; ++i) v_[i - 1] = v_[i];
    --n_;
  }

 private:
  T v_[N];
  int n_ = 0;
};

/// A collapse: vertex r is removed, s survives at `position`; each wedge of r merges into a wedge
/// of s, and the listed wedges of s take new UVs.
struct Collapse {
  int32_t r = kNone, s = kNone;
  double cost = 0.0;
  bool moves_s = true;   ///< false: s keeps its position and UVs (a half-edge collapse)
  bool optimal = false;  ///< placed at the quadric's optimum (alternatives not computed yet)
  double w_eff = 1.0;    ///< mean importance weight of the merged wedges' area (guard; else 1)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  int32_t edge_faces[2] = {kNone, kNone};  ///< the faces on edge r-s (removed by the collapse)
  int n_edge_faces = 0;
  /// (wedge of r, wedge of s it merges into)
  SmallVec<std::pair<int32_t, int32_t>, 2> merge;
  /// (wedge of s, its new uv)
  SmallVec<std::pair<int32_t, Eigen::Vector2d>, 2> new_uv;
  /// Other placements on the segment r-s (t, cost), tried in order if this one is invalid.
  SmallVec<std::pair<double, double>, 3> alternatives;
};

struct HeapEntry {
  double cost;  ///< queue key: the collapse cost, or a second tier above the guard (key())
  int32_t a, b;
  /// The vertices' versions when queued: an entry whose versions changed is stale.
  uint32_t va, vb;
  bool operator<(const HeapEntry& o) const { return cost > o.cost; }  // min-heap
};

/// An edge at a vertex (Simplifier::fan()).
struct FanEdge {
  int32_t u;      ///< the other end
  int n;          ///< faces on the edge
  int32_t f[2];   ///< the first two of them
  int32_t wv[2];  ///< the wedge of the fan's vertex in f[i]
  int32_t wu[2];  ///< the wedge of u in f[i]
};

/// Scratch buffers of one thread's evaluations.
struct Scratch {
  std::vector<int32_t> a, b, d;
  std::vector<FanEdge> fan;
  std::vector<int32_t> slot;  ///< per welded vertex: its index in `fan`
  SmallVec<std::pair<int32_t, int32_t>, 2> merge;
  std::vector<uint32_t> mark;  ///< per welded vertex: stamps for neighbour sets
  uint32_t stamp = 0;
  /// The first of n fresh stamps (n small).
  uint32_t next_stamps(uint32_t n) {
    if (stamp > UINT32_MAX - n) {
      std::fill(mark.begin(), mark.end(), 0u);
      stamp = 0;
    }
    const uint32_t first = stamp + 1;
    stamp += n;
    return first;
  }
  uint32_t next_stamp() { return next_stamps(1); }
};

/// One collapse loop's state: its queue, scratch and tallies. The first phase runs one lane per
/// part of the mesh, on threads (Simplifier::collapse_parts()); then one lane takes the whole
/// mesh. Queue with lazy deletion (an entry whose vertex versions changed is skipped): the
/// initial entries sorted once (radix sort, stable: ties in vertex order), read from sorted_next
/// on, and a min-heap of the entries pushed since; the cheaper front comes first (the sorted one
/// on a tie). Nearly every entry is popped before the target is reached, and a linear sort costs
/// less than as many heap pops.
struct Lane {
  int part = -1;           ///< the part whose free vertices it collapses (-1: every vertex)
  bool stuck = false;      ///< the arena ran out: the lane stops (the last phase goes on)
  FaceLists::Arena arena;  ///< a part's lane: where its moved face lists take room
  std::vector<HeapEntry> sorted;
  size_t sorted_next = 0;
  std::vector<HeapEntry> heap;
  std::vector<int32_t> tmp_a, tmp_b, tmp_c, nb;  // apply()'s and run's scratch
  std::vector<HeapEntry> rejected;  ///< a part's popped collapses that were not valid then
  int64_t removed = 0;    ///< faces removed since the last fold into the Simplifier's count
  int64_t collapses = 0;  ///< since the last fold
  double max_cost = 0.0;

  bool is_part() const { return part >= 0; }
  /// Its Scratch (Simplifier::scratch_): part p's is p, the last phase's 0.
  int scratch() const { return is_part() ? part : 0; }
  bool empty() const { return sorted_next == sorted.size() && heap.empty(); }
  /// The cost of the next entry; queue not empty.
  double top_cost() const {
    if (sorted_next == sorted.size()) return heap.front().cost;
    if (heap.empty()) return sorted[sorted_next].cost;
    return std::min(sorted[sorted_next].cost, heap.front().cost);
  }
  HeapEntry pop() {
    if (sorted_next < sorted.size() &&
        (heap.empty() || !(heap.front().cost < sorted[sorted_next].cost)))
      return sorted[sorted_next++];
    std::pop_heap(heap.begin(), heap.end());
    const HeapEntry e = heap.back();
    heap.pop_back();
    return e;
  }
  void push(const HeapEntry& e) {
    heap.push_back(e);
    std::push_heap(heap.begin(), heap.end());
  }
};

/// One simplification run (simplify() validates the input and makes one or two of these).
class Simplifier {
 public:
  /// `guard_cap`: unweighted cost above which a collapse waits until every collapse below it is
  /// done (infinity: no guard). While `*side_busy` holds, another task has one of the threads.
  Simplifier(const TexturedMesh& mesh, const SimplifyOptions& options, SimplifyResult* result,
             double guard_cap = std::numeric_limits<double>::infinity(),
             const std::atomic<bool>* side_busy = nullptr)
      : mesh_(mesh), opt_(options), result_(result), guard_cap_(guard_cap), side_busy_(side_busy) {
    threads_ = resolve_threads(options.threads);
  }

  /// Simplifies to `target` faces (or as close as the checks allow) into *result: the mesh,
  /// provenance, carried saliency, tallies and message. Call once.
  void run(int64_t target);

 private:
  // Setup and classification (classify.cpp).
  /// Welds positions, builds the face lists and wedges, sizes the scratch; before all else.
  void setup();
  void split_back_to_back();
  void classify();

  // Mesh queries (every step uses them).
  int corner_of(int32_t f, int32_t v) const {
    return fv_[3 * f] == v ? 0 : fv_[3 * f + 1] == v ? 1 : 2;
  }
  void faces_with(int32_t a, int32_t b, std::vector<int32_t>* out) const {
    out->clear();
    if (vertex_faces_[b].size() < vertex_faces_[a].size()) std::swap(a, b);
    for (int32_t f : vertex_faces_[a]) {
      if (fv_[3 * f] == b || fv_[3 * f + 1] == b || fv_[3 * f + 2] == b) out->push_back(f);
    }
  }
  // The edges at v: its distinct neighbours u, in the order of neighbors(), each with the
  // faces of edge v-u (n counts them all; f holds the first two). O(deg v), no search per edge.
  void fan(int32_t v, std::vector<FanEdge>* out, Scratch& sc) const {
    out->clear();
    const uint32_t st = sc.next_stamp();
    for (int32_t f : vertex_faces_[v]) {
      const int kv = corner_of(f, v);
      for (int c = 0; c < 3; ++c) {
        if (c == kv) continue;
        const int32_t u = fv_[3 * f + c];
        if (sc.mark[u] != st) {
          sc.mark[u] = st;
          sc.slot[u] = static_cast<int32_t>(out->size());
          out->push_back({u, 0, {kNone, kNone}, {kNone, kNone}, {kNone, kNone}});
        }
        FanEdge& e = (*out)[sc.slot[u]];
        if (e.n < 2) {
          e.f[e.n] = f;
          e.wv[e.n] = fw_[3 * f + kv];
          e.wu[e.n] = fw_[3 * f + c];
        }
        ++e.n;
      }
    }
  }
  // The distinct neighbours of v, in the order of its face list. O(deg v).
  void neighbors(int32_t v, std::vector<int32_t>* out, Scratch& sc) const {
    out->clear();
    const uint32_t st = sc.next_stamp();
    sc.mark[v] = st;
    for (int32_t f : vertex_faces_[v]) {
      for (int c = 0; c < 3; ++c) {
        const int32_t u = fv_[3 * f + c];
        if (sc.mark[u] != st) {
          sc.mark[u] = st;
          out->push_back(u);
        }
      }
    }
  }
  /// Whether a face of v has corners a and b.
  bool has_face(int32_t v, int32_t a, int32_t b) const {
    for (int32_t f : vertex_faces_[v]) {
      const int32_t* c = &fv_[3 * f];
      if ((c[0] == a || c[1] == a || c[2] == a) && (c[0] == b || c[1] == b || c[2] == b))
        return true;
    }
    return false;
  }
  void wedges_of(int32_t v, std::vector<int32_t>* out) const {
    out->clear();
    for (int32_t f : vertex_faces_[v]) out->push_back(fw_[3 * f + corner_of(f, v)]);
    std::sort(out->begin(), out->end());
    out->erase(std::unique(out->begin(), out->end()), out->end());
  }

  // Collapse evaluation (collapse.cpp).
  void build_quadrics();       // face quadrics, weights, normals: independent of classify()
  void build_edge_quadrics();  // constraint quadrics on the special edges found by classify()
  Vector5d x5(const Eigen::Vector3d& p, const Eigen::Vector2d& uv) const {
    Vector5d x;
    x << p, opt_.uv_weight * uv;
    return x;
  }
  bool evaluate(int32_t a, int32_t b, Collapse* c, Scratch& sc) const;
  /// evaluate() with the faces of edge a-b given (all n_faces of them, or the first two), and
  /// the wedges of a (wa) and b (wb) in the first two.
  bool evaluate_edge(int32_t a, int32_t b, const int32_t* faces, const int32_t* wa,
                     const int32_t* wb, int n_faces, Collapse* c, Scratch& sc) const;
  bool segment_collapse(int32_t r, int32_t s, const std::vector<double>& ts, Collapse* c,
                        Scratch& sc) const;
  double segment_cost(int32_t r, int32_t s, double t, bool endpoint, const Scratch& sc) const;
  void place_on_segment(double t, double cost, Collapse* c) const;
  void segment_alternatives(Collapse* c, Scratch& sc) const;
  /// The UV wedge w of r or s has after collapse c.
  const Eigen::Vector2d& new_uv_of(const Collapse& c, int32_t w) const {
    for (const auto& m : c.merge)
      if (m.first == w) w = m.second;
    for (const auto& n : c.new_uv)
      if (n.first == w) return n.second;
    return wedges_[w].uv;
  }
  bool valid(const Collapse& c, Scratch& sc) const;
  void apply(const Collapse& c, Lane& lane);

  // Scheduling: queues, the two phases, the passes (schedule.cpp; run() too).

  // Queue key of a collapse of (weighted) cost `cost`: the cost itself, or, if its unweighted
  // cost (cost / w_eff, w_eff the merged wedges' area-weighted importance) is above the guard's
  // cap, the cost times 1e30: a second tier, in the same order, taken only when no collapse under
  // the cap is left. Without a guard the cap is infinite.
  double key(double cost, const Collapse& c) const {
    return cost > guard_cap_ * c.w_eff ? cost * 1e30 : cost;
  }
  HeapEntry entry(double cost, int32_t a, int32_t b) const {
    return {cost, a, b, version_[a], version_[b]};
  }
  /// Whether a queued entry still stands: neither vertex changed since, nor went away.
  bool live(const HeapEntry& e) const {
    return version_[e.a] == e.va && version_[e.b] == e.vb && !vertex_faces_[e.a].empty() &&
           !vertex_faces_[e.b].empty();
  }
  /// Whether lane may collapse edges at v: in the last phase any vertex; in the first, the free
  /// vertices of its part (not on a cut between parts).
  bool in_lane(const Lane& lane, int32_t v) const {
    return !lane.is_part() || part_[v] == lane.part;
  }
  /// Evaluates every edge (on free_threads() threads) and sorts the collapses into the queue: of
  /// lanes_[0], or, with `by_part`, of each part's lane the edges between its free vertices.
  void fill_queue(bool by_part);
  void assign_parts();
  void collapse_parts(int64_t target);
  /// Pops and applies lane's collapses until it has removed max_removed faces, its next cost is
  /// above max_cost or its queue is empty. Returns the number of collapses.
  int64_t collapse_loop(Lane& lane, int64_t max_removed, double max_cost);
  void fold(Lane& lane);
  /// The last phase's first queue from the first phase's: the parts' live entries, their
  /// rejected collapses and the edges at cut vertices evaluated anew; every edge left once at
  /// least, as fill_queue() would give, without evaluating every edge again.
  void queue_from_parts();

  // Output (output.cpp).
  void explain_stop(std::vector<int32_t>* nb);
  void output(int64_t target);

  const TexturedMesh& mesh_;
  const SimplifyOptions& opt_;
  SimplifyResult* result_;
  double guard_cap_;

  Eigen::Vector3d center_ = Eigen::Vector3d::Zero();
  double diag_ = 1.0;
  std::vector<Eigen::Vector3d> p_;  // welded vertex positions, normalised (diagonal 1)
  std::vector<int32_t> rep_;        // welded vertex -> first original vertex
  std::vector<int32_t> fv_, fw_;    // #F x 3 welded vertex / wedge per corner
  std::vector<uint8_t> face_alive_;
  FaceLists vertex_faces_;  // live faces only (apply() keeps them so)
  std::vector<Wedge> wedges_;
  std::vector<AttributeQuadric> wq_;
  std::vector<double> wedge_area_, wedge_weighted_area_;  // per wedge: sum of area, of area x w
  std::vector<Kind> kind_;
  enum LockReason : uint8_t { kLockNone, kLockBoundary, kLockSeam, kLockBoth, kLockNonmanifold };
  std::vector<uint8_t> lock_reason_;  // why a locked vertex is locked
  std::vector<uint32_t> version_;
  std::vector<Eigen::Vector3d> normal0_;  // unit normal of each input face (zero if degenerate)
  std::vector<std::pair<int32_t, int>> special_half_edges_;  // (face, corner k): edge k, k+1
  std::vector<double> weight_;                               // importance per welded vertex
  std::vector<double> sal_num_, sal_den_;  // carried saliency mass per face (area x s, area)
  int64_t face_count_ = 0;
  // Parts of the first phase: part_[v] in [0, parts) for a free vertex, kCut for one with a
  // neighbour in another part (it stays until the last phase). Empty: no first phase.
  static constexpr uint8_t kCut = 255;
  std::vector<uint8_t> part_;
  std::vector<Lane> lanes_;  // [0]: the last phase's; [1 + p]: part p's
  int threads_ = 1;
  const std::atomic<bool>* side_busy_;
  /// The threads a parallel step may take now: one fewer while the side task runs (the result
  /// does not depend on the count, only the time does).
  int free_threads() const {
    return side_busy_ && side_busy_->load(std::memory_order_relaxed) ? std::max(1, threads_ - 1)
                                                                     : threads_;
  }
  // Scratch per thread of fill_queue(), and per part's lane in the first phase; [0] is also the
  // last phase's.
  std::vector<Scratch> scratch_;
};

}  // namespace simplify_internal
}  // namespace texsal
