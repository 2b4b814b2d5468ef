// Simplifier collapse evaluation: the quadrics, the cost and placement of a collapse (the
// optimum or the segment candidates), its checks (valid()) and applying it.
#include "texsal/simplify/simplifier.h"

#include <Eigen/Geometry>
#include <cmath>

namespace texsal {
namespace simplify_internal {

namespace {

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

}  // namespace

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

}  // namespace simplify_internal
}  // namespace texsal
