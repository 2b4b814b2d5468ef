#include "texsal/simplify/simplify.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <utility>

#include "texsal/mesh/error.h"
#include "texsal/mesh/weld.h"
#include "texsal/simplify/quadric.h"
#include "texsal/util/parallel.h"

namespace texsal {

const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::kTargetReached:
      return "target reached";
    case StopReason::kNoValidCollapse:
      return "no valid collapse left";
    case StopReason::kNothingToDo:
      return "target not below the input face count";
  }
  return "?";
}

namespace {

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

/// Sorts entries by cost, stably (LSD radix sort on the bits of the cost: costs are >= +0 and
/// finite or +inf, and such doubles order as their bit patterns). O(n): one pass for the six
/// 11-bit digit histograms, then one scatter per digit that is not the same for all; `tmp` is
/// scratch.
void radix_sort_by_cost(std::vector<HeapEntry>* v, std::vector<HeapEntry>* tmp) {
  constexpr int kBits = 11, kDigits = (64 + kBits - 1) / kBits, kBuckets = 1 << kBits;
  tmp->resize(v->size());
  std::vector<uint32_t> count(static_cast<size_t>(kDigits) * kBuckets, 0u);
  auto bits = [](double x) {
    uint64_t u;
    std::memcpy(&u, &x, sizeof u);
    return u;
  };
  for (const HeapEntry& e : *v) {
    const uint64_t u = bits(e.cost);
    for (int d = 0; d < kDigits; ++d) ++count[d * kBuckets + ((u >> (d * kBits)) & (kBuckets - 1))];
  }
  for (int d = 0; d < kDigits; ++d) {
    uint32_t* c = &count[static_cast<size_t>(d) * kBuckets];
    if (std::find(c, c + kBuckets, static_cast<uint32_t>(v->size())) != c + kBuckets) continue;
    uint32_t sum = 0;
    for (int i = 0; i < kBuckets; ++i) sum += std::exchange(c[i], sum);
    const int shift = d * kBits;
    for (const HeapEntry& e : *v) (*tmp)[c[(bits(e.cost) >> shift) & (kBuckets - 1)]++] = e;
    v->swap(*tmp);
  }
}

/// An edge at a vertex (Simplifier::fan()).
struct FanEdge {
  int32_t u;      ///< the other end
  int n;          ///< faces on the edge
  int32_t f[2];   ///< the first two of them
  int32_t wv[2];  ///< the wedge of the fan's vertex in f[i]
  int32_t wu[2];  ///< the wedge of u in f[i]
};

/// The faces of each vertex, every list in one pool (no allocation per vertex): list v is
/// pool_[begin_[v], begin_[v] + size_[v]) with room for cap_[v]. A list that outgrows its room
/// moves to the pool's end with twice the room (amortised O(1) a face), or, if the append names
/// an arena, to the arena's next free room: threads that append to lists of their own vertices,
/// each with its own arena, never reallocate the pool. A list read through operator[] stays
/// valid until the next push_back() or append().
class FaceLists {
 public:
  /// A range of the pool reserved for one thread's moved lists: [next, end) is free.
  struct Arena {
    uint32_t next = 0, end = 0;
  };
  struct List {
    const int32_t *b, *e;
    const int32_t* begin() const { return b; }
    const int32_t* end() const { return e; }
    size_t size() const { return static_cast<size_t>(e - b); }
    bool empty() const { return b == e; }
    int32_t operator[](size_t i) const { return b[i]; }
  };
  /// n empty lists with room for room[v] faces each.
  void init(const std::vector<int32_t>& room) {
    const size_t n = room.size();
    begin_.resize(n);
    size_.assign(n, 0);
    cap_.assign(room.begin(), room.end());
    uint32_t at = 0;
    for (size_t v = 0; v < n; ++v) {
      begin_[v] = at;
      at += static_cast<uint32_t>(room[v]);
    }
    pool_.assign(at, 0);
  }
  int32_t num_lists() const { return static_cast<int32_t>(begin_.size()); }
  /// A new empty list (no room yet); returns its index.
  int32_t add_list() {
    begin_.push_back(static_cast<uint32_t>(pool_.size()));
    size_.push_back(0);
    cap_.push_back(0);
    return num_lists() - 1;
  }
  List operator[](int32_t v) const {
    const int32_t* b = pool_.data() + begin_[v];
    return {b, b + size_[v]};
  }
  void push_back(int32_t v, int32_t f) {
    reserve(v, size_[v] + 1);
    pool_[begin_[v] + size_[v]++] = f;
  }
  /// Removes the first f of list v (which holds it), keeping the order of the rest.
  void erase_first(int32_t v, int32_t f) {
    int32_t* b = data(v);
    int32_t* e = b + size_[v];
    int32_t* at = std::find(b, e, f);
    std::copy(at + 1, e, at);
    --size_[v];
  }
  /// Removes the faces of list v for which pred(f) holds, keeping the order of the rest.
  template <typename Pred>
  void remove_if(int32_t v, Pred pred) {
    int32_t* b = data(v);
    size_[v] = static_cast<uint32_t>(std::remove_if(b, b + size_[v], pred) - b);
  }
  /// Appends list r to list s (keeping both orders) and empties r. If s has no room but r has,
  /// the two swap their room. With an arena, the room comes from it (fits() must hold).
  void append(int32_t s, int32_t r, Arena* arena = nullptr) {
    const uint32_t total = size_[s] + size_[r];
    if (cap_[s] < total && cap_[r] >= total) {
      int32_t* rb = data(r);
      std::copy_backward(rb, rb + size_[r], rb + total);
      std::copy(data(s), data(s) + size_[s], rb);
      std::swap(begin_[s], begin_[r]);
      std::swap(cap_[s], cap_[r]);
    } else {
      reserve(s, total, arena);
      std::copy(data(r), data(r) + size_[r], data(s) + size_[s]);
    }
    size_[s] = total;
    size_[r] = 0;
  }
  /// A new arena of n free entries at the pool's end.
  Arena add_arena(uint32_t n) {
    const uint32_t at = static_cast<uint32_t>(pool_.size());
    pool_.resize(pool_.size() + n);
    return {at, at + n};
  }
  /// Whether append(s, r, &arena) finds the room it needs.
  bool fits(int32_t s, int32_t r, const Arena& arena) const {
    const uint32_t total = size_[s] + size_[r];
    return total <= cap_[s] || total <= cap_[r] || room_for(total) <= arena.end - arena.next;
  }

 private:
  static uint32_t room_for(uint32_t n) { return std::max<uint32_t>(4, 2 * n); }
  int32_t* data(int32_t v) { return pool_.data() + begin_[v]; }
  void reserve(int32_t v, uint32_t n, Arena* arena = nullptr) {
    if (n <= cap_[v]) return;
    const uint32_t cap = room_for(n);
    uint32_t at;
    if (arena) {
      assert(cap <= arena->end - arena->next);
      at = arena->next;
      arena->next += cap;
    } else {
      at = static_cast<uint32_t>(pool_.size());
      pool_.resize(pool_.size() + cap);
    }
    std::copy(pool_.begin() + begin_[v], pool_.begin() + begin_[v] + size_[v], pool_.begin() + at);
    begin_[v] = at;
    cap_[v] = cap;
  }
  std::vector<int32_t> pool_;
  std::vector<uint32_t> begin_, size_, cap_;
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

/// Stable insertion sort by cost (first): at most three placements, no temporary buffer.
template <typename V>
void sort_by_cost(V* v) {
  for (size_t i = 1; i < v->size(); ++i)
    for (size_t j = i; j > 0 && (*v)[j].first < (*v)[j - 1].first; --j)
      std::swap((*v)[j], (*v)[j - 1]);
}

double cross_z(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - a;
  return u.x() * v.y() - u.y() * v.x();
}

// A collapse's cost is its quadric error divided by the face area the quadrics gathered: an
// area-weighted mean squared distance (as meshoptimizer normalises), not its integral. The
// greedy order then evens out distance itself, so a small feature (little area, large offset)
// is no cheaper to flatten than a large one; with the integral it was, which made the plain
// Hausdorff distance 1.24x larger and the texture colour error 7 % larger on the bench.
double mean_over(double area) {
  return area > 0.0 ? area : 1.0;
}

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

  void run(int64_t target);

 private:
  void setup();
  void split_back_to_back();
  void classify();
  void build_quadrics();       // face quadrics, weights, normals: independent of classify()
  void build_edge_quadrics();  // constraint quadrics on the special edges found by classify()
  Vector5d x5(const Eigen::Vector3d& p, const Eigen::Vector2d& uv) const {
    Vector5d x;
    x << p, opt_.uv_weight * uv;
    return x;
  }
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

void Simplifier::setup() {
  const WeldResult weld = weld_positions(mesh_);
  const int32_t nw = weld.num_welded;
  const auto box = bounding_box(mesh_);
  center_ = 0.5 * (box.first + box.second);
  diag_ = (box.second - box.first).norm();
  if (!(diag_ > 0.0)) diag_ = 1.0;
  p_.assign(nw, Eigen::Vector3d::Zero());
  rep_.assign(nw, kNone);
  for (int32_t v = 0; v < mesh_.num_vertices(); ++v) {
    const int32_t w = weld.vertex_map[v];
    if (rep_[w] != kNone) continue;
    rep_[w] = v;
    p_[w] = (mesh_.position(v).cast<double>() - center_) / diag_;
  }
  const int32_t nf = mesh_.num_faces();
  fv_ = weld.faces;
  fw_.assign(3 * static_cast<size_t>(nf), kNone);
  face_alive_.assign(nf, 1);
  std::vector<int32_t> valence(nw, 0);
  for (int32_t f = 0; f < nf; ++f) {
    const int32_t* v = &fv_[3 * f];
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) {
      face_alive_[f] = 0;
      ++result_->dropped_collapsed_faces;
      continue;
    }
    for (int c = 0; c < 3; ++c) ++valence[v[c]];
    ++face_count_;
  }
  vertex_faces_.init(valence);
  for (int32_t f = 0; f < nf; ++f)
    if (face_alive_[f])
      for (int c = 0; c < 3; ++c) vertex_faces_.push_back(fv_[3 * f + c], f);
  split_back_to_back();
  // Wedges: the distinct (uv, material) of each welded vertex's corners, numbered vertex by
  // vertex (so the wedges of nearby vertices sit together). A vertex has few: linear search.
  const bool has_face_uvs = !mesh_.face_uvs.empty();
  struct Key {
    uint32_t u, v, m;
    int32_t id;
  };
  std::vector<Key> local;
  for (int32_t vx = 0; vx < static_cast<int32_t>(p_.size()); ++vx) {
    local.clear();
    for (int32_t f : vertex_faces_[vx]) {
      const int c = corner_of(f, vx);
      const int32_t material = mesh_.face_materials.empty() ? kNone : mesh_.face_materials[f];
      const int32_t t = has_face_uvs ? mesh_.face_uvs[3 * f + c] : kNone;
      float uv[2] = {0.f, 0.f};
      if (t != kNone) {
        uv[0] = mesh_.uvs[2 * t];
        uv[1] = mesh_.uvs[2 * t + 1];
      }
      Key key;
      std::memcpy(&key.u, &uv[0], 4);
      std::memcpy(&key.v, &uv[1], 4);
      key.m = static_cast<uint32_t>(material) ^ (t == kNone ? 0x80000000u : 0u);
      key.id = kNone;
      for (const Key& k : local)
        if (k.u == key.u && k.v == key.v && k.m == key.m) key.id = k.id;
      if (key.id == kNone) {
        key.id = static_cast<int32_t>(wedges_.size());
        local.push_back(key);
        Wedge w;
        w.vertex = vx;
        w.uv = Eigen::Vector2d(uv[0], uv[1]);
        w.has_uv = t != kNone;
        w.material = material;
        wedges_.push_back(w);
      }
      fw_[3 * f + c] = key.id;
    }
  }
  version_.assign(p_.size(), 0);
  scratch_.resize(std::max(threads_, opt_.parts));
  for (Scratch& sc : scratch_) {
    sc.mark.assign(p_.size(), 0u);
    sc.slot.assign(p_.size(), 0);
  }
}

// Back-to-back duplicates (a face and its reverse on the same three welded vertices, same
// material: a double-sided sheet) make every edge they share non-manifold, which would lock the
// whole sheet. The later face of each such pair moves to a second layer of vertices (copies of
// its vertices), so both sides are manifold sheets, simplified on their own; where the sheet
// meets the rest of the mesh, its rim becomes an open boundary of both layers (locked by default,
// so the layers stay joined there). Faces duplicated more than once are left as they are.
void Simplifier::split_back_to_back() {
  const int32_t nf = mesh_.num_faces();
  // g is a face of f's first corner: do they share the other two? (Corners are distinct.)
  auto same_corners = [&](int32_t f, int32_t g) {
    const int32_t* a = &fv_[3 * f];
    const int32_t* b = &fv_[3 * g];
    for (int k = 1; k < 3; ++k)
      if (a[k] != b[0] && a[k] != b[1] && a[k] != b[2]) return false;
    return true;
  };
  auto reversed = [&](int32_t f, int32_t g) {  // g runs f's corners in the opposite order
    const int32_t* a = &fv_[3 * f];
    const int32_t* b = &fv_[3 * g];
    for (int k = 0; k < 3; ++k)
      if (b[k] == a[0]) return b[(k + 1) % 3] == a[2] && b[(k + 2) % 3] == a[1];
    return false;
  };
  std::vector<int32_t> twin_face(nf, kNone);
  std::vector<uint8_t> multiple(nf, 0);
  for (int32_t f = 0; f < nf; ++f) {
    if (!face_alive_[f]) continue;
    for (int32_t g : vertex_faces_[fv_[3 * f]]) {
      if (g == f || !same_corners(f, g)) continue;
      if (twin_face[f] != kNone && twin_face[f] != g) multiple[f] = 1;
      twin_face[f] = g;
    }
  }
  std::vector<int32_t> twin_vertex(p_.size(), kNone);
  for (int32_t g = 0; g < nf; ++g) {
    const int32_t f = twin_face[g];
    if (f == kNone || f > g || multiple[f] || multiple[g] || !reversed(f, g)) continue;
    if (!mesh_.face_materials.empty() && mesh_.face_materials[f] != mesh_.face_materials[g])
      continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = fv_[3 * g + k];
      if (twin_vertex[v] == kNone) {
        twin_vertex[v] = static_cast<int32_t>(p_.size());
        p_.push_back(p_[v]);
        rep_.push_back(rep_[v]);
        vertex_faces_.add_list();
      }
      vertex_faces_.erase_first(v, g);
      fv_[3 * g + k] = twin_vertex[v];
      vertex_faces_.push_back(twin_vertex[v], g);
    }
    ++result_->back_to_back_faces;
  }
}

void Simplifier::classify() {
  const int32_t nw = static_cast<int32_t>(p_.size());
  std::vector<int32_t> n_boundary(nw, 0), n_seam(nw, 0);
  auto mark_special = [&](int32_t f, int32_t a, int32_t b) {
    const int ka = corner_of(f, a), kb = corner_of(f, b);
    special_half_edges_.push_back({f, (ka + 1) % 3 == kb ? ka : kb});
  };
  std::vector<uint8_t> nonmanifold(nw, 0);
  // Per vertex v, its edges (v, u) from one pass over its faces (stamps, no sort), each with the
  // local indices of its first two faces. Each edge is classified at its lower vertex, so when
  // v's kind is decided every edge of v has been seen. A vertex whose faces form more than one fan
  // (two cones touching at a point) is non-manifold too: union the faces that share an edge.
  struct Group {
    int32_t u;
    int n;
    int32_t i0, i1;
  };
  std::vector<Group> groups;
  std::vector<int32_t> slot(nw, 0);
  std::vector<uint32_t> seen(nw, 0u);
  // The special half-edges found at v, pushed in the order of their other end (so the
  // constraint quadrics are summed in a fixed order: vertex, then other end).
  std::vector<std::pair<int32_t, int32_t>> specials;  // (other end, face)
  std::vector<int32_t> parent;
  auto find = [&](int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  kind_.assign(nw, Kind::kManifold);
  lock_reason_.assign(nw, kLockNone);
  for (int32_t v = 0; v < nw; ++v) {
    const FaceLists::List faces = vertex_faces_[v];
    if (faces.empty()) {
      kind_[v] = Kind::kLocked;
      continue;
    }
    groups.clear();
    const uint32_t st = static_cast<uint32_t>(v) + 1;
    for (int32_t i = 0; i < static_cast<int32_t>(faces.size()); ++i)
      for (int c = 0; c < 3; ++c) {
        const int32_t u = fv_[3 * faces[i] + c];
        if (u == v) continue;
        if (seen[u] != st) {
          seen[u] = st;
          slot[u] = static_cast<int32_t>(groups.size());
          groups.push_back({u, 0, i, kNone});
        }
        Group& g = groups[slot[u]];
        if (g.n == 1) g.i1 = i;
        ++g.n;
      }
    parent.resize(faces.size());
    std::iota(parent.begin(), parent.end(), 0);
    specials.clear();
    for (const Group& e : groups) {
      if (e.n == 2) parent[find(e.i1)] = find(e.i0);  // (3+ faces: locked as non-manifold)
      const int32_t a = v, b = e.u;
      if (b < a) continue;
      const int32_t f = faces[e.i0];
      if (e.n == 1) {
        ++n_boundary[a];
        ++n_boundary[b];
        specials.push_back({b, f});
      } else if (e.n >= 3) {
        nonmanifold[a] = nonmanifold[b] = 1;
        ++result_->nonmanifold_edges;
      } else {
        const int32_t g = faces[e.i1];
        if (fw_[3 * f + corner_of(f, a)] != fw_[3 * g + corner_of(g, a)] ||
            fw_[3 * f + corner_of(f, b)] != fw_[3 * g + corner_of(g, b)]) {
          ++n_seam[a];
          ++n_seam[b];
          specials.push_back({b, f});
          specials.push_back({b, g});
        }
      }
    }
    // Stable insertion sort by the other end (few: most vertices have none).
    for (size_t x = 1; x < specials.size(); ++x)
      for (size_t y = x; y > 0 && specials[y].first < specials[y - 1].first; --y)
        std::swap(specials[y], specials[y - 1]);
    for (const auto& [b, f] : specials) mark_special(f, v, b);
    int fans = 0;
    for (int32_t i = 0; i < static_cast<int32_t>(faces.size()); ++i) fans += find(i) == i;
    const int special = n_boundary[v] + n_seam[v];
    Kind k = Kind::kLocked;
    if (nonmanifold[v] || fans > 1) {
      k = Kind::kLocked;
    } else if (special == 0) {
      k = Kind::kManifold;
    } else if (special == 2 && (n_seam[v] == 2 || (n_boundary[v] == 2 && !opt_.lock_boundary))) {
      k = Kind::kCurve;
    }
    kind_[v] = k;
    if (k == Kind::kLocked) {
      ++result_->locked_vertices;
      lock_reason_[v] = nonmanifold[v] || fans > 1 ? kLockNonmanifold
                        : n_seam[v] == 0           ? kLockBoundary
                        : n_boundary[v] == 0       ? kLockSeam
                                                   : kLockBoth;
    }
  }
}

void Simplifier::build_quadrics() {
  const int32_t nw = static_cast<int32_t>(p_.size());
  const int32_t nf = mesh_.num_faces();
  std::vector<double> area(nf, 0.0);
  normal0_.assign(nf, Eigen::Vector3d::Zero());
  for (int32_t f = 0; f < nf; ++f) {
    if (!face_alive_[f]) continue;
    const int32_t* v = &fv_[3 * f];
    const Eigen::Vector3d n = (p_[v[1]] - p_[v[0]]).cross(p_[v[2]] - p_[v[0]]);
    area[f] = 0.5 * n.norm();
    if (area[f] > 0) normal0_[f] = n / (2 * area[f]);
  }
  weight_.assign(nw, 1.0);
  if (!opt_.saliency.empty()) {
    sal_num_.assign(nf, 0.0);
    sal_den_.assign(nf, 0.0);
    for (int32_t f = 0; f < nf; ++f) {
      sal_den_[f] = std::max(area[f], 1e-30);
      sal_num_[f] = sal_den_[f] * opt_.saliency[f];
    }
    float smax = 0.f;
    for (int32_t f = 0; f < nf; ++f) smax = std::max(smax, opt_.saliency[f]);
    if (smax > 0.f) {
      std::vector<double> num(nw, 0.0), den(nw, 0.0);
      for (int32_t f = 0; f < nf; ++f) {
        if (!face_alive_[f]) continue;
        const double s = std::max(0.f, opt_.saliency[f]) / smax;
        const double w = area[f] > 0 ? area[f] : 1e-30;
        for (int c = 0; c < 3; ++c) {
          num[fv_[3 * f + c]] += w * s;
          den[fv_[3 * f + c]] += w;
        }
      }
      for (int32_t v = 0; v < nw; ++v)
        if (den[v] > 0) weight_[v] = 1.0 + opt_.strength * num[v] / den[v];
    }
  }
  wq_.assign(wedges_.size(), AttributeQuadric());
  wedge_area_.assign(wedges_.size(), 0.0);
  wedge_weighted_area_.assign(wedges_.size(), 0.0);
  for (int32_t f = 0; f < nf; ++f) {
    if (!face_alive_[f] || !(area[f] > 0)) continue;
    Vector5d q[3];
    for (int c = 0; c < 3; ++c) q[c] = x5(p_[fv_[3 * f + c]], wedges_[fw_[3 * f + c]].uv);
    const AttributeQuadric qf = AttributeQuadric::from_triangle(q[0], q[1], q[2], area[f]);
    for (int c = 0; c < 3; ++c) {
      const int32_t w = fw_[3 * f + c];
      wq_[w].add_scaled(qf, weight_[fv_[3 * f + c]]);
      wedge_area_[w] += area[f];
      wedge_weighted_area_[w] += area[f] * weight_[fv_[3 * f + c]];
    }
  }
}

void Simplifier::build_edge_quadrics() {
  // Seams, material boundaries and open boundaries: a plane through the edge, perpendicular to
  // its face (Garland & Heckbert 1997 boundary constraint), weighted by kSpecialEdgeWeight x the
  // squared edge length, so sliding along such a curve keeps its shape (corners stay).
  constexpr double kSpecialEdgeWeight = 10.0;
  for (const auto& [f, k] : special_half_edges_) {
    const int32_t a = fv_[3 * f + k], b = fv_[3 * f + (k + 1) % 3], c = fv_[3 * f + (k + 2) % 3];
    const Eigen::Vector3d e = p_[b] - p_[a];
    const Eigen::Vector3d n = e.cross(p_[c] - p_[a]);
    Eigen::Vector3d m = e.cross(n);
    const double len = m.norm();
    if (!(len > 0)) continue;
    m /= len;
    const double d = -m.dot(p_[a]);
    const AttributeQuadric q =
        AttributeQuadric::from_plane(m, d, kSpecialEdgeWeight * e.squaredNorm());
    for (int j : {k, (k + 1) % 3}) wq_[fw_[3 * f + j]].add_scaled(q, weight_[fv_[3 * f + j]]);
  }
}

// Collapse r into s with s moving to lerp(p_r, p_s, t) for the best t of `ts`, each merged
// wedge pair taking the lerp of its UVs.
double Simplifier::segment_cost(int32_t r, int32_t s, double t, bool endpoint,
                                const Scratch& sc) const {
  const Eigen::Vector3d p = (1 - t) * p_[r] + t * p_[s];
  double cost = 0.0, area = 0.0;
  for (const auto& [wr, ws] : sc.merge) {
    const Vector5d x = x5(p, (1 - t) * wedges_[wr].uv + t * wedges_[ws].uv);
    cost += wq_[wr].evaluate(x);
    if (!endpoint) cost += wq_[ws].evaluate(x);
    area += endpoint ? wedge_area_[wr] : wedge_area_[wr] + wedge_area_[ws];
  }
  if (!endpoint) {
    for (int32_t ws : sc.d) {
      bool merged = false;
      for (const auto& m : sc.merge) merged |= m.second == ws;
      if (!merged) {
        cost += wq_[ws].evaluate(x5(p, wedges_[ws].uv));
        area += wedge_area_[ws];
      }
    }
  }
  return cost / mean_over(area);
}

void Simplifier::place_on_segment(double t, double cost, Collapse* c) const {
  c->cost = cost;
  c->moves_s = t != 1.0;
  c->position = (1 - t) * p_[c->r] + t * p_[c->s];
  c->new_uv.clear();
  if (!c->moves_s) return;
  for (const auto& [wr, ws] : c->merge) {
    bool seen = false;
    for (const auto& n : c->new_uv) seen |= n.first == ws;
    if (!seen) c->new_uv.push_back({ws, (1 - t) * wedges_[wr].uv + t * wedges_[ws].uv});
  }
}

// Collapse r into s with s moving to lerp(p_r, p_s, t) for the best t of `ts`, each merged
// wedge pair taking the lerp of its UVs; the other ts are kept as alternatives.
bool Simplifier::segment_collapse(int32_t r, int32_t s, const std::vector<double>& ts, Collapse* c,
                                  Scratch& sc) const {
  // t = 1 alone (s stays): the cost is what r adds at s's place. Otherwise s moves too and the
  // cost is the total error of the merged vertex, its unmerged wedges included.
  const bool endpoint = ts.size() == 1 && ts[0] == 1.0;
  sc.merge = c->merge;
  c->alternatives.clear();
  if (endpoint) {  // one placement, no alternatives to sort
    const double cost = segment_cost(r, s, 1.0, true, sc);
    place_on_segment(1.0, cost, c);
    return std::isfinite(cost);
  }
  wedges_of(s, &sc.d);
  for (double t : ts) c->alternatives.push_back({segment_cost(r, s, t, endpoint, sc), t});
  sort_by_cost(&c->alternatives);
  const auto best = c->alternatives.front();
  c->alternatives.pop_front();
  place_on_segment(best.second, best.first, c);
  return std::isfinite(best.first);
}

void Simplifier::segment_alternatives(Collapse* c, Scratch& sc) const {
  sc.merge = c->merge;
  wedges_of(c->s, &sc.d);
  c->alternatives.clear();
  for (double t : {0.0, 0.5, 1.0})
    c->alternatives.push_back({segment_cost(c->r, c->s, t, false, sc), t});
  sort_by_cost(&c->alternatives);
  c->optimal = false;
}

bool Simplifier::evaluate(int32_t a, int32_t b, Collapse* c, Scratch& sc) const {
  c->optimal = false;
  if (kind_[a] == Kind::kLocked && kind_[b] == Kind::kLocked) return false;  // neither may move
  faces_with(a, b, &sc.a);
  const int n = static_cast<int>(sc.a.size());
  int32_t wa[2] = {kNone, kNone}, wb[2] = {kNone, kNone};
  for (int i = 0; i < std::min(n, 2); ++i) {
    wa[i] = fw_[3 * sc.a[i] + corner_of(sc.a[i], a)];
    wb[i] = fw_[3 * sc.a[i] + corner_of(sc.a[i], b)];
  }
  return evaluate_edge(a, b, sc.a.data(), wa, wb, n, c, sc);
}

bool Simplifier::evaluate_edge(int32_t a, int32_t b, const int32_t* faces, const int32_t* wa,
                               const int32_t* wb, int n_faces, Collapse* c, Scratch& sc) const {
  c->optimal = false;
  if (kind_[a] == Kind::kLocked && kind_[b] == Kind::kLocked) return false;  // neither may move
  if (n_faces < 1 || n_faces > 2) return false;
  c->n_edge_faces = n_faces;
  for (int i = 0; i < n_faces; ++i) c->edge_faces[i] = faces[i];
  bool special = n_faces == 1;
  if (!special) special = wa[0] != wa[1] || wb[0] != wb[1];
  const Kind ka = kind_[a], kb = kind_[b];
  enum Mode { kOptimal, kSegment, kEndpoint } mode;
  int32_t r = a, s = b;
  const int32_t *wrs = wa, *wss = wb;  // the wedges of r and s on the edge's faces
  if (special) {
    if (ka == Kind::kCurve && kb == Kind::kCurve) {
      mode = kSegment;
    } else if (ka == Kind::kCurve && kb == Kind::kLocked) {
      mode = kEndpoint;
    } else if (ka == Kind::kLocked && kb == Kind::kCurve) {
      mode = kEndpoint;
      std::swap(r, s);
      std::swap(wrs, wss);
    } else {
      return false;
    }
  } else {
    if (ka == Kind::kManifold && kb == Kind::kManifold) {
      mode = kOptimal;
    } else if (ka == Kind::kManifold) {
      mode = kEndpoint;
    } else if (kb == Kind::kManifold) {
      mode = kEndpoint;
      std::swap(r, s);
      std::swap(wrs, wss);
    } else {
      return false;
    }
  }
  c->r = r;
  c->s = s;
  // Wedge map r -> s from the faces on the edge; it must be a function covering r's wedges.
  // (Not special: both faces have the same wedge at either end, one pair.)
  c->merge.clear();
  if (!special) c->merge.push_back({wrs[0], wss[0]});
  for (int i = 0; special && i < n_faces; ++i) {
    const int32_t wr = wrs[i], ws = wss[i];
    bool found = false;
    for (const auto& m : c->merge) {
      if (m.first == wr) {
        if (m.second != ws) return false;
        found = true;
      }
    }
    if (!found) c->merge.push_back({wr, ws});
  }
  if (kind_[r] != Kind::kManifold) {  // a manifold vertex has one wedge, on every face
    wedges_of(r, &sc.b);
    for (int32_t w : sc.b) {
      bool found = false;
      for (const auto& m : c->merge) found |= m.first == w;
      if (!found) return false;
    }
  }
  c->w_eff = 1.0;
  if (guard_cap_ < std::numeric_limits<double>::infinity()) {  // read by key() only
    double area = 0.0, weighted = 0.0;
    for (const auto& [wr, ws] : c->merge) {
      area += wedge_area_[wr] + wedge_area_[ws];
      weighted += wedge_weighted_area_[wr] + wedge_weighted_area_[ws];
    }
    c->w_eff = area > 0.0 ? weighted / area : 1.0;
  }
  if (mode == kOptimal) {
    if (c->merge.size() != 1) return false;
    const int32_t wr = c->merge[0].first, ws = c->merge[0].second;
    const AttributeQuadric &qr = wq_[wr], &qs = wq_[ws];
    Vector5d x;
    const Eigen::Vector3d mid = 0.5 * (p_[r] + p_[s]);
    const double len = (p_[r] - p_[s]).norm();
    const Eigen::Vector2d uv_mid = 0.5 * (wedges_[wr].uv + wedges_[ws].uv);
    const double uv_len = (wedges_[wr].uv - wedges_[ws].uv).norm();
    if (AttributeQuadric::minimize_sum(qr, qs, &x) && (x.head<3>() - mid).norm() <= len &&
        (x.tail<2>() / opt_.uv_weight - uv_mid).norm() <= uv_len + 1e-9) {
      c->position = x.head<3>();
      c->moves_s = true;
      // At the minimiser A x = -b, so Q(x) = b.x + c (clamped at 0, as evaluate()).
      double cost = qr.c + qs.c;
      for (int i = 0; i < 5; ++i) cost += (qr.b[i] + qs.b[i]) * x(i);
      c->cost = cost > 0.0 ? cost / mean_over(wedge_area_[wr] + wedge_area_[ws]) : 0.0;
      c->new_uv.clear();
      c->new_uv.push_back({ws, x.tail<2>() / opt_.uv_weight});
      // The segment placements are the fallback if the optimum is invalid: computed only then
      // (segment_alternatives(), from run()).
      c->alternatives.clear();
      c->optimal = true;
      return true;
    }
    static const std::vector<double> kCandidates = {0.0, 0.5, 1.0};
    return segment_collapse(r, s, kCandidates, c, sc);
  }
  static const std::vector<double> kSegmentTs = {0.0, 0.5, 1.0};
  static const std::vector<double> kEndpointT = {1.0};
  return segment_collapse(r, s, mode == kSegment ? kSegmentTs : kEndpointT, c, sc);
}

bool Simplifier::valid(const Collapse& c, Scratch& sc) const {
  const int32_t r = c.r, s = c.s;
  // The apexes of the edge's faces (evaluate() allows one or two faces).
  int32_t apex[2] = {kNone, kNone};
  int n_apex = 0;
  for (int i = 0; i < c.n_edge_faces; ++i)
    for (int k = 0; k < 3; ++k) {
      const int32_t x = fv_[3 * c.edge_faces[i] + k];
      if (x != r && x != s) apex[n_apex++] = x;
    }
  if (n_apex == 2 && apex[0] == apex[1]) return false;  // two faces on the same three vertices
  // Link condition: the common neighbours of r and s are exactly the apexes. O(deg r + deg s)
  // with stamps: `near_r` marks r's neighbours, `common` the common ones counted once.
  const uint32_t near_r = sc.next_stamps(2), common = near_r + 1;
  for (int32_t f : vertex_faces_[r])
    for (int k = 0; k < 3; ++k) sc.mark[fv_[3 * f + k]] = near_r;
  int n_common = 0;
  for (int32_t f : vertex_faces_[s])
    for (int k = 0; k < 3; ++k) {
      const int32_t x = fv_[3 * f + k];
      if (x == r || x == s || sc.mark[x] != near_r) continue;
      if (x != apex[0] && x != apex[1]) return false;
      sc.mark[x] = common;
      ++n_common;
    }
  if (n_common != n_apex) return false;
  // The faces that stay (those of r, and of s if it moves; the edge's faces go): no face of r
  // may become a duplicate (its other corners both apexes, and s already has a face on them, as
  // in a tetrahedron; r of valence 3 inside the triangle s u1 u2 may go), and no normal may turn
  // too far, leave its input face's half-space or vanish, and no UV triangle may flip.
  for (int side = 0; side < 2; ++side) {
    if (side == 1 && !c.moves_s) break;  // the faces of s alone do not change
    const int32_t v = side == 0 ? r : s, other = side == 0 ? s : r;
    const Eigen::Vector3d& pv = p_[v];
    for (int32_t f : vertex_faces_[v]) {
      const int32_t* fv = &fv_[3 * f];
      const int k = fv[0] == v ? 0 : fv[1] == v ? 1 : 2;
      const int k1 = k == 2 ? 0 : k + 1, k2 = k == 0 ? 2 : k - 1;
      const int32_t u1 = fv[k1], u2 = fv[k2];
      if (u1 == other || u2 == other) continue;  // removed by the collapse
      if (side == 0 && n_apex == 2 &&
          ((u1 == apex[0] && u2 == apex[1]) || (u1 == apex[1] && u2 == apex[0])) &&
          has_face(s, u1, u2))
        return false;
      const Eigen::Vector3d& a = p_[u1];
      const Eigen::Vector3d& b = p_[u2];
      const Eigen::Vector3d n0 = (a - pv).cross(b - pv);
      const Eigen::Vector3d n1 = (a - c.position).cross(b - c.position);
      const double l1sq = n1.squaredNorm();
      if (!(l1sq > 1e-24)) return false;  // |n1| > 1e-12
      const double l0sq = n0.squaredNorm();
      if (l0sq > 0 && n0.dot(n1) < opt_.min_normal_cos * std::sqrt(l0sq * l1sq)) return false;
      // Small turns must not add up to a flip either: stay within 90 degrees of the input face.
      if (!(n1.dot(normal0_[f]) > 0.0)) return false;
      const int32_t w = fw_[3 * f + k];
      const Wedge &w1 = wedges_[fw_[3 * f + k1]], &w2 = wedges_[fw_[3 * f + k2]];
      if (wedges_[w].has_uv && w1.has_uv && w2.has_uv) {
        const Eigen::Vector2d& t = new_uv_of(c, w);
        const double a0 = cross_z(wedges_[w].uv, w1.uv, w2.uv), a1 = cross_z(t, w1.uv, w2.uv);
        if (std::abs(a0) > 1e-14 && !(a0 * a1 > 0)) return false;
      }
    }
  }
  return true;
}

void Simplifier::apply(const Collapse& c, Lane& lane) {
  const int32_t r = c.r, s = c.s;
  lane.tmp_a.assign(c.edge_faces, c.edge_faces + c.n_edge_faces);
  for (int32_t f : lane.tmp_a) {
    face_alive_[f] = 0;
    ++lane.removed;
  }
  if (!sal_num_.empty()) {
    // A removed face hands its saliency mass to the faces that take its place: those of r or s
    // on its apex (the two edges that merge into one).
    // One pass over the faces of r, then s, for both removed faces' receivers.
    const int n = static_cast<int>(lane.tmp_a.size());
    int32_t apex[2] = {kNone, kNone};
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        const int32_t x = fv_[3 * lane.tmp_a[i] + k];
        if (x != r && x != s) apex[i] = x;
      }
    lane.tmp_b.clear();
    lane.tmp_c.clear();
    for (int32_t v : {r, s})
      for (int32_t g : vertex_faces_[v]) {
        if (!face_alive_[g]) continue;
        const int32_t* q = &fv_[3 * g];
        for (int i = 0; i < n; ++i)
          if (q[0] == apex[i] || q[1] == apex[i] || q[2] == apex[i])
            (i == 0 ? lane.tmp_b : lane.tmp_c).push_back(g);
      }
    for (int i = 0; i < n; ++i) {
      const int32_t f = lane.tmp_a[i];
      std::vector<int32_t>& to = i == 0 ? lane.tmp_b : lane.tmp_c;
      if (to.empty())
        for (int32_t g : vertex_faces_[s])
          if (face_alive_[g]) to.push_back(g);
      for (int32_t g : to) {
        sal_num_[g] += sal_num_[f] / static_cast<double>(to.size());
        sal_den_[g] += sal_den_[f] / static_cast<double>(to.size());
      }
    }
  }
  p_[s] = c.position;
  for (const auto& [wr, ws] : c.merge) {
    wq_[ws] += wq_[wr];
    wedge_area_[ws] += wedge_area_[wr];
    wedge_weighted_area_[ws] += wedge_weighted_area_[wr];
  }
  for (const auto& [ws, uv] : c.new_uv) wedges_[ws].uv = uv;
  // s's live faces, then r's (relabelled), in order.
  vertex_faces_.remove_if(r, [&](int32_t f) { return !face_alive_[f]; });
  for (int32_t f : vertex_faces_[r]) {
    const int k = corner_of(f, r);
    fv_[3 * f + k] = s;
    int32_t w = fw_[3 * f + k];
    for (const auto& m : c.merge)
      if (m.first == w) {
        w = m.second;
        break;
      }
    fw_[3 * f + k] = w;
  }
  vertex_faces_.remove_if(s, [&](int32_t f) { return !face_alive_[f]; });
  vertex_faces_.append(s, r, lane.is_part() ? &lane.arena : nullptr);
  // The apexes of the removed faces drop them too, so every face list holds live faces only.
  for (int32_t f : lane.tmp_a)
    for (int k = 0; k < 3; ++k) {
      const int32_t x = fv_[3 * f + k];
      if (x == r || x == s) continue;
      vertex_faces_.remove_if(x, [f](int32_t g) { return g == f; });
    }
  ++version_[r];
  // A locked s neither moves nor changes the cost of its other edges: its queued edges stay valid.
  if (kind_[s] != Kind::kLocked) ++version_[s];
  lane.max_cost = std::max(lane.max_cost, c.cost);
  ++lane.collapses;
}

void Simplifier::fill_queue(bool by_part) {
  const int32_t nw = static_cast<int32_t>(p_.size());
  constexpr int32_t kGrain = 512;
  std::vector<std::vector<HeapEntry>> chunks((nw + kGrain - 1) / kGrain);
  parallel_chunks(nw, free_threads(), kGrain, [&](int64_t begin, int64_t end, int t) {
    Scratch& sc = scratch_[t];
    Collapse c;
    std::vector<FanEdge> edges;
    auto& out = chunks[begin / kGrain];
    for (int32_t v = static_cast<int32_t>(begin); v < end; ++v) {
      if (vertex_faces_[v].empty() || (by_part && part_[v] == kCut)) continue;
      fan(v, &edges, sc);
      for (const FanEdge& e : edges)
        if (e.u > v && (!by_part || part_[e.u] == part_[v]) &&
            evaluate_edge(v, e.u, e.f, e.wv, e.wu, e.n, &c, sc))
          out.push_back(entry(key(c.cost, c), v, e.u));
    }
  });
  // Chunks in vertex order, and a stable sort: the same queue (ties included) for any number of
  // threads.
  Lane& all = lanes_[0];
  all.sorted.clear();
  all.sorted_next = 0;
  size_t n = 0;
  for (const auto& chunk : chunks) n += chunk.size();
  all.sorted.reserve(n);
  for (const auto& chunk : chunks) all.sorted.insert(all.sorted.end(), chunk.begin(), chunk.end());
  radix_sort_by_cost(&all.sorted, &all.heap);
  all.heap.clear();
  if (!by_part) return;
  for (int p = 0; p < opt_.parts; ++p) {
    Lane& lane = lanes_[1 + p];
    lane.sorted.clear();
    lane.sorted_next = 0;
    lane.heap.clear();
  }
  for (const HeapEntry& e : all.sorted) lanes_[1 + part_[e.a]].sorted.push_back(e);
  all.sorted.clear();
}

int64_t Simplifier::collapse_loop(Lane& lane, int64_t max_removed, double max_cost) {
  Collapse c;
  Scratch& sc = scratch_[lane.scratch()];
  int64_t done = 0;
  while (!lane.empty() && lane.removed < max_removed && !lane.stuck &&
         lane.top_cost() <= max_cost) {
    const HeapEntry e = lane.pop();
    if (!live(e) || !evaluate(e.a, e.b, &c, sc)) continue;
    bool ok = valid(c, sc);
    if (!ok && c.optimal) segment_alternatives(&c, sc);
    // The best placement is invalid: try the others in cost order; one that costs more than the
    // next queued collapse goes back into the queue at its cost.
    for (size_t i = 0; !ok && i < c.alternatives.size(); ++i) {
      const auto [cost, t] = c.alternatives[i];
      if (!lane.empty() && key(cost, c) > lane.top_cost()) {
        lane.push(entry(key(cost, c), e.a, e.b));
        break;
      }
      place_on_segment(t, cost, &c);
      ok = valid(c, sc);
    }
    if (!ok) {
      if (lane.is_part()) lane.rejected.push_back(e);  // (the last phase tries it again)
      continue;
    }
    if (lane.is_part() && !vertex_faces_.fits(c.s, c.r, lane.arena)) {
      lane.stuck = true;  // (a part's lane: the last phase takes over)
      lane.rejected.push_back(e);
      break;
    }
    const bool locked = kind_[c.s] == Kind::kLocked;
    if (locked) neighbors(c.r, &lane.nb, sc);
    apply(c, lane);
    ++done;
    // Every edge at s changes cost (eagerly re-evaluated: costs are not monotone when the
    // placement falls back to the segment candidates). A locked s neither moves nor changes the
    // cost of its other edges (a collapse into s costs what the removed vertex adds), so only
    // the edges it took over from r are new.
    const int32_t sv = c.s;
    if (locked) {
      for (int32_t u : lane.nb)
        if (u != sv && in_lane(lane, u) && evaluate(sv, u, &c, sc))
          lane.push(entry(key(c.cost, c), sv, u));
    } else {
      fan(sv, &sc.fan, sc);
      for (const FanEdge& edge : sc.fan)
        if (in_lane(lane, edge.u) &&
            evaluate_edge(sv, edge.u, edge.f, edge.wv, edge.wu, edge.n, &c, sc))
          lane.push(entry(key(c.cost, c), sv, edge.u));
    }
  }
  return done;
}

void Simplifier::fold(Lane& lane) {
  face_count_ -= lane.removed;
  result_->collapses += lane.collapses;
  result_->max_cost = std::max(result_->max_cost, lane.max_cost);
  lane.removed = lane.collapses = 0;
}

// Parts by recursive median cuts along the longest axis of each part's box (ties by vertex
// index: the same parts on every run); a vertex on a face with corners in two parts is a cut
// vertex (part_ kCut).
void Simplifier::assign_parts() {
  const int32_t nw = static_cast<int32_t>(p_.size());
  std::vector<int32_t> ids;
  for (int32_t v = 0; v < nw; ++v)
    if (!vertex_faces_[v].empty()) ids.push_back(v);
  part_.assign(nw, kCut);
  std::function<void(size_t, size_t, int, int)> split = [&](size_t b, size_t e, int first,
                                                            int count) {
    if (count == 1) {
      for (size_t i = b; i < e; ++i) part_[ids[i]] = static_cast<uint8_t>(first);
      return;
    }
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (size_t i = b; i < e; ++i) {
      lo = lo.cwiseMin(p_[ids[i]]);
      hi = hi.cwiseMax(p_[ids[i]]);
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const size_t mid = b + (e - b) * static_cast<size_t>(count / 2) / static_cast<size_t>(count);
    std::nth_element(ids.begin() + b, ids.begin() + mid, ids.begin() + e,
                     [&](int32_t x, int32_t y) {
                       const double px = p_[x][axis], py = p_[y][axis];
                       return px < py || (px == py && x < y);
                     });
    split(b, mid, first, count / 2);
    split(mid, e, first + count / 2, count - count / 2);
  };
  split(0, ids.size(), 0, opt_.parts);
  std::vector<uint8_t> cut(nw, 0);
  const int32_t nf = mesh_.num_faces();
  for (int32_t f = 0; f < nf; ++f) {
    if (!face_alive_[f]) continue;
    const int32_t* v = &fv_[3 * f];
    if (part_[v[0]] != part_[v[1]] || part_[v[1]] != part_[v[2]])
      cut[v[0]] = cut[v[1]] = cut[v[2]] = 1;
  }
  for (int32_t v = 0; v < nw; ++v)
    if (cut[v]) part_[v] = kCut;
}

// The first phase: the parts' collapses, their lanes handed out to the threads. A lane
// collapses only edges between free vertices of its part, so no two lanes touch the same
// vertex, face or face list: a collapse writes its two vertices, their faces and the face lists
// of its apexes; it reads their neighbours; and a free vertex is never next to a free vertex of
// another part (the cut vertices between them never move, and a collapse only gives s the
// neighbours of r). Moved face lists take room from the lane's arena, so the pool never
// reallocates on a thread. The lanes run in rounds of rising cost (each round raises the cost
// bound 2x, or 4x or 16x after a round that removed little; each lane may remove a share of what
// is left above a reserve of an eighth of the faces to go), so the parts keep step
// in cost as the one global order would; the reserve, and every collapse at a cut, are left to
// the last phase's global order. Every bound is fixed before a round: the same collapses for any
// thread count.
void Simplifier::collapse_parts(int64_t target) {
  const int64_t excess = face_count_ - target;
  constexpr int64_t kMinExcess = 4096;  // below it, threads cost more than they save
  if (opt_.parts < 2 || excess < kMinExcess) return;
  assign_parts();
  lanes_.resize(1 + opt_.parts);
  const uint32_t pool = static_cast<uint32_t>(3 * face_count_);
  for (int p = 0; p < opt_.parts; ++p) {
    Lane& lane = lanes_[1 + p];
    lane.part = p;
    lane.arena = vertex_faces_.add_arena(2 * pool / opt_.parts + 1024);
  }
  fill_queue(true);
  const int64_t reserve = excess / 8;
  double bound = 0.0, growth = 2.0;
  for (;;) {
    const int64_t room = face_count_ - target - reserve, share = room / opt_.parts;
    if (share < 64) break;
    double lowest = std::numeric_limits<double>::infinity();
    for (int p = 0; p < opt_.parts; ++p) {
      const Lane& lane = lanes_[1 + p];
      if (!lane.empty() && !lane.stuck) lowest = std::min(lowest, lane.top_cost());
    }
    if (!std::isfinite(lowest)) break;
    bound = std::max(growth * bound, lowest);
    parallel_chunks(opt_.parts, free_threads(), 1, [&](int64_t begin, int64_t end, int) {
      for (int64_t p = begin; p < end; ++p) collapse_loop(lanes_[1 + p], share, bound);
    });
    const int64_t before = face_count_;
    for (int p = 0; p < opt_.parts; ++p) fold(lanes_[1 + p]);
    // Cheap rounds (most of the early ones) step faster.
    const int64_t removed = before - face_count_;
    growth = removed < room / 64 ? 16.0 : removed < room / 16 ? 4.0 : 2.0;
  }
  result_->part_collapses = result_->collapses;
}

void Simplifier::queue_from_parts() {
  Lane& all = lanes_[0];
  all.sorted.clear();
  all.sorted_next = 0;
  all.heap.clear();
  Collapse c;
  Scratch& sc = scratch_[0];
  for (int p = 0; p < opt_.parts; ++p) {
    Lane& lane = lanes_[1 + p];
    for (size_t i = lane.sorted_next; i < lane.sorted.size(); ++i)
      if (live(lane.sorted[i])) all.sorted.push_back(lane.sorted[i]);
    for (const HeapEntry& e : lane.heap)
      if (live(e)) all.sorted.push_back(e);
    for (const HeapEntry& e : lane.rejected)
      if (live(e) && evaluate(e.a, e.b, &c, sc))
        all.sorted.push_back(entry(key(c.cost, c), e.a, e.b));
    lane.sorted = {};
    lane.heap = {};
    lane.rejected = {};
  }
  const int32_t nw = static_cast<int32_t>(p_.size());
  for (int32_t v = 0; v < nw; ++v) {
    if (part_[v] != kCut || vertex_faces_[v].empty()) continue;
    fan(v, &sc.fan, sc);
    for (const FanEdge& e : sc.fan)
      if ((part_[e.u] != kCut || e.u > v) && evaluate_edge(v, e.u, e.f, e.wv, e.wu, e.n, &c, sc))
        all.sorted.push_back(entry(key(c.cost, c), v, e.u));
  }
  radix_sort_by_cost(&all.sorted, &all.heap);
  all.heap.clear();
}

constexpr int kMaxPasses = 16;  // queue rebuilds; later passes rarely find more than a few
void Simplifier::run(int64_t target) {
  setup();
  parallel_invoke(
      free_threads(), [this] { classify(); }, [this] { build_quadrics(); });
  build_edge_quadrics();
  lanes_.resize(1);
  collapse_parts(target);
  Lane& lane = lanes_[0];
  const bool parts_ran = lanes_.size() > 1;
  for (int pass = 0; face_count_ > target && pass < kMaxPasses; ++pass) {
    if (pass == 0 && parts_ran) {
      queue_from_parts();
    } else {
      fill_queue(false);
    }
    const int64_t done =
        collapse_loop(lane, face_count_ - target, std::numeric_limits<double>::infinity());
    fold(lane);
    ++result_->passes;
    if (done == 0) break;
  }
  if (face_count_ > target) explain_stop(&lane.nb);
  output(target);
}

// Why the target was not reached: the locked vertices left, and for every edge left, the first
// check that stops its collapse. O(#E) evaluations, once.
void Simplifier::explain_stop(std::vector<int32_t>* nb) {
  auto& d = result_->stop_detail;
  Collapse c;
  for (int32_t v = 0; v < static_cast<int32_t>(p_.size()); ++v) {
    if (vertex_faces_[v].empty()) continue;
    ++d.vertices;
    d.locked_boundary += lock_reason_[v] == kLockBoundary;
    d.locked_seam += lock_reason_[v] == kLockSeam;
    d.locked_both += lock_reason_[v] == kLockBoth;
    d.locked_nonmanifold += lock_reason_[v] == kLockNonmanifold;
    neighbors(v, nb, scratch_[0]);
    for (int32_t u : *nb) {
      if (u < v) continue;
      ++d.edges;
      if (kind_[u] == Kind::kLocked && kind_[v] == Kind::kLocked) {
        ++d.edges_locked;
      } else if (!evaluate(v, u, &c, scratch_[0])) {
        ++d.edges_constrained;
      } else {
        bool ok = valid(c, scratch_[0]);
        if (!ok && c.optimal) segment_alternatives(&c, scratch_[0]);
        for (size_t i = 0; !ok && i < c.alternatives.size(); ++i) {
          place_on_segment(c.alternatives[i].second, c.alternatives[i].first, &c);
          ok = valid(c, scratch_[0]);
        }
        d.edges_invalid += !ok;  // a valid one is left only when the passes ran out
      }
    }
  }
}

void Simplifier::output(int64_t target) {
  TexturedMesh& out = result_->mesh;
  out.materials = mesh_.materials;  // the images are simplify()'s to copy
  out.source_path = mesh_.source_path;
  const int32_t nf = mesh_.num_faces();
  std::vector<int32_t> vmap(p_.size(), kNone), tmap(wedges_.size(), kNone);
  const bool uvs = !mesh_.face_uvs.empty();
  const bool colors = !mesh_.colors.empty();
  for (int32_t f = 0; f < nf; ++f) {
    if (!face_alive_[f]) continue;
    result_->provenance.push_back(f);
    for (int k = 0; k < 3; ++k) {
      const int32_t v = fv_[3 * f + k];
      if (vmap[v] == kNone) {
        vmap[v] = out.num_vertices();
        const Eigen::Vector3d p = p_[v] * diag_ + center_;
        out.positions.insert(
            out.positions.end(),
            {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
        if (colors)
          for (int j = 0; j < 3; ++j) out.colors.push_back(mesh_.colors[3 * rep_[v] + j]);
      }
      out.faces.push_back(vmap[v]);
      if (uvs) {
        const int32_t w = fw_[3 * f + k];
        if (wedges_[w].has_uv && tmap[w] == kNone) {
          tmap[w] = out.num_uvs();
          out.uvs.push_back(static_cast<float>(wedges_[w].uv.x()));
          out.uvs.push_back(static_cast<float>(wedges_[w].uv.y()));
        }
        out.face_uvs.push_back(wedges_[w].has_uv ? tmap[w] : kNone);
      }
    }
    if (!mesh_.face_materials.empty()) out.face_materials.push_back(mesh_.face_materials[f]);
  }
  const int64_t got = out.num_faces();
  result_->stop_reason = got <= target ? StopReason::kTargetReached : StopReason::kNoValidCollapse;
  char buf[1024];
  if (result_->stop_reason == StopReason::kTargetReached) {
    std::snprintf(buf, sizeof buf, "simplified %lld -> %lld faces (target %lld)",
                  static_cast<long long>(result_->input_faces), static_cast<long long>(got),
                  static_cast<long long>(target));
  } else {
    const auto& d = result_->stop_detail;
    const int64_t locked = d.locked_boundary + d.locked_seam + d.locked_both + d.locked_nonmanifold;
    std::snprintf(
        buf, sizeof buf,
        "stopped at %lld faces (target %lld, %.1f %% over): of the %lld vertices left, "
        "%lld are locked (%lld on open boundaries, %lld UV-seam or material corners and "
        "ends, %lld where a seam meets a boundary, %lld non-manifold); of the %lld edges "
        "left, %lld join two locked vertices, %lld would move a seam, material or "
        "boundary curve off itself, %lld would fold, flip or pinch the surface%s",
        static_cast<long long>(got), static_cast<long long>(target),
        100.0 * static_cast<double>(got - target) / static_cast<double>(target),
        static_cast<long long>(d.vertices), static_cast<long long>(locked),
        static_cast<long long>(d.locked_boundary), static_cast<long long>(d.locked_seam),
        static_cast<long long>(d.locked_both), static_cast<long long>(d.locked_nonmanifold),
        static_cast<long long>(d.edges), static_cast<long long>(d.edges_locked),
        static_cast<long long>(d.edges_constrained), static_cast<long long>(d.edges_invalid),
        opt_.lock_boundary && d.locked_boundary + d.locked_both > 0
            ? " (lock_boundary = false, the CLI's --unlock-boundary, lets its vertices slide)"
            : "");
  }
  result_->message = buf;

  if (!opt_.saliency.empty()) {
    result_->saliency.reserve(got);
    for (int32_t f : result_->provenance)
      result_->saliency.push_back(static_cast<float>(sal_num_[f] / sal_den_[f]));
  }
}

}  // namespace

SimplifyResult simplify(const TexturedMesh& mesh, const SimplifyOptions& options) {
  const std::string where = mesh.source_path.empty() ? "mesh" : mesh.source_path;
  const int64_t nf = mesh.num_faces();
  if (nf == 0) {
    throw InvalidInputError(where + ": the mesh has no faces; nothing to simplify");
  }
  int64_t target = options.target_faces;
  if (target < 0) {
    if (!(options.target_ratio > 0.0 && options.target_ratio <= 1.0)) {
      throw InvalidInputError(where + ": ratio " + std::to_string(options.target_ratio) +
                              " is outside (0, 1]; pass the fraction of faces to keep, e.g. 0.1");
    }
    target = std::max<int64_t>(1, std::llround(options.target_ratio * static_cast<double>(nf)));
  }
  if (target <= 0) {
    throw InvalidInputError(where + ": a target of " + std::to_string(target) +
                            " faces is not positive; ask for at least 1 face");
  }
  if (target > nf) {
    throw InvalidInputError(where + ": a target of " + std::to_string(target) +
                            " faces is more than the mesh's " + std::to_string(nf) +
                            " faces; ask for fewer faces (or a ratio below 1)");
  }
  if (!options.saliency.empty()) {
    if (static_cast<int64_t>(options.saliency.size()) != nf) {
      throw InvalidInputError(where + ": the saliency has " +
                              std::to_string(options.saliency.size()) +
                              " values but the mesh has " + std::to_string(nf) +
                              " faces; give one value per face in the mesh's face order");
    }
    for (size_t f = 0; f < options.saliency.size(); ++f) {
      if (!std::isfinite(options.saliency[f])) {
        throw InvalidInputError(where + ": saliency of face " + std::to_string(f) +
                                " is not finite; give finite values");
      }
    }
  }
  if (!(options.strength >= 0.0) || !(options.uv_weight > 0.0) ||
      !(options.hausdorff_guard >= 0.0)) {
    throw InvalidInputError(where +
                            ": strength and hausdorff_guard must be >= 0 and uv_weight > 0");
  }
  if (options.parts < 1 || options.parts > 64) {
    throw InvalidInputError(where + ": " + std::to_string(options.parts) +
                            " parts is outside 1 to 64; pass 1 for one global order");
  }
  validate(mesh);
  SimplifyResult result;
  result.input_faces = nf;
  result.target_faces = target;
  double cap = std::numeric_limits<double>::infinity();
  if (!options.saliency.empty() && options.hausdorff_guard > 0.0) {
    // The guard's probe: the plain run to the same target; its largest collapse cost bounds the
    // unweighted cost of the weighted run's collapses (until nothing under the bound is left).
    SimplifyOptions plain = options;
    plain.saliency.clear();
    SimplifyResult probe;
    Simplifier p(mesh, plain, &probe);
    p.run(target);
    cap = options.hausdorff_guard * probe.max_cost;
    result.guard_cap = cap;
  }
  // The output's copy of the images (tens of MB for some assets, most of it fresh memory) needs
  // nothing from the run: with a second thread it is made beside it, and the run's parallel
  // steps take one thread fewer until it is done.
  std::vector<Image> images;
  const int threads = mesh.images.empty() ? 1 : resolve_threads(options.threads);
  std::atomic<bool> copying{threads > 1};
  parallel_invoke(
      threads,
      [&] {
        Simplifier s(mesh, options, &result, cap, &copying);
        s.run(target);
      },
      [&] {
        images = mesh.images;
        copying = false;
      });
  result.mesh.images = std::move(images);
  if (target >= nf) {
    result.stop_reason = StopReason::kNothingToDo;
    result.message = "the target of " + std::to_string(target) +
                     " faces is the input's face count: nothing to simplify";
  }
  return result;
}

}  // namespace texsal
