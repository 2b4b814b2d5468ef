// Simplifier scheduling: the queues, the first phase (parts, lanes on threads, rounds of a
// rising cost bound), the last phase and its passes.
#include "texsal/simplify/simplifier.h"

#include <cmath>
#include <cstring>
#include <functional>

namespace texsal {
namespace simplify_internal {

namespace {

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

}  // namespace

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

}  // namespace simplify_internal
}  // namespace texsal
