#include "texsal/simplify/simplify.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>

#include "texsal/mesh/error.h"
#include "texsal/mesh/weld.h"
#include "texsal/simplify/quadric.h"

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

/// A collapse: vertex r is removed, s survives at `position`; each wedge of r merges into a wedge
/// of s, and the listed wedges of s take new UVs.
struct Collapse {
  int32_t r = kNone, s = kNone;
  double cost = 0.0;
  bool moves_s = true;   ///< false: s keeps its position and UVs (a half-edge collapse)
  bool optimal = false;  ///< placed at the quadric's optimum (alternatives not computed yet)
  double w_eff = 1.0;    ///< mean importance weight of the merged wedges' area (guard)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  /// (wedge of r, wedge of s it merges into)
  std::vector<std::pair<int32_t, int32_t>> merge;
  /// (wedge of s, its new uv)
  std::vector<std::pair<int32_t, Eigen::Vector2d>> new_uv;
  /// Other placements on the segment r-s (t, cost), tried in order if this one is invalid.
  std::vector<std::pair<double, double>> alternatives;
};

struct HeapEntry {
  double cost;  ///< queue key: the collapse cost, or a second tier above the guard (key())
  int32_t a, b;
  uint32_t va, vb;
  bool operator<(const HeapEntry& o) const { return cost > o.cost; }  // min-heap
};

/// Stable insertion sort by cost (first): at most three placements, no temporary buffer.
void sort_by_cost(std::vector<std::pair<double, double>>* v) {
  for (size_t i = 1; i < v->size(); ++i)
    for (size_t j = i; j > 0 && (*v)[j].first < (*v)[j - 1].first; --j)
      std::swap((*v)[j], (*v)[j - 1]);
}

double cross_z(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - a;
  return u.x() * v.y() - u.y() * v.x();
}

class Simplifier {
 public:
  /// `guard_cap`: unweighted cost above which a collapse waits until every collapse below it is
  /// done (infinity: no guard).
  Simplifier(const TexturedMesh& mesh, const SimplifyOptions& options, SimplifyResult* result,
             double guard_cap = std::numeric_limits<double>::infinity())
      : mesh_(mesh), opt_(options), result_(result), guard_cap_(guard_cap) {}

  void run(int64_t target);

 private:
  void setup();
  void split_back_to_back();
  void classify();
  void build_quadrics();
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
      if (!face_alive_[f]) continue;
      if (fv_[3 * f] == b || fv_[3 * f + 1] == b || fv_[3 * f + 2] == b) out->push_back(f);
    }
  }
  uint32_t next_stamp() {
    if (++stamp_ == 0) {
      std::fill(mark_.begin(), mark_.end(), 0u);
      stamp_ = 1;
    }
    return stamp_;
  }
  // The distinct neighbours of v, in the order of its face list. O(deg v).
  void neighbors(int32_t v, std::vector<int32_t>* out) {
    out->clear();
    const uint32_t st = next_stamp();
    mark_[v] = st;
    for (int32_t f : vertex_faces_[v]) {
      if (!face_alive_[f]) continue;
      for (int c = 0; c < 3; ++c) {
        const int32_t u = fv_[3 * f + c];
        if (mark_[u] != st) {
          mark_[u] = st;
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
  void heap_push(double cost, int32_t a, int32_t b) {
    heap_.push_back({cost, a, b, version_[a], version_[b]});
    std::push_heap(heap_.begin(), heap_.end());
  }
  void wedges_of(int32_t v, std::vector<int32_t>* out) const {
    out->clear();
    for (int32_t f : vertex_faces_[v])
      if (face_alive_[f]) out->push_back(fw_[3 * f + corner_of(f, v)]);
    std::sort(out->begin(), out->end());
    out->erase(std::unique(out->begin(), out->end()), out->end());
  }
  bool evaluate(int32_t a, int32_t b, Collapse* c);
  bool segment_collapse(int32_t r, int32_t s, const std::vector<double>& ts, Collapse* c);
  double segment_cost(int32_t r, int32_t s, double t, bool endpoint) const;
  void place_on_segment(double t, double cost, Collapse* c) const;
  void segment_alternatives(Collapse* c);
  bool valid(const Collapse& c);
  void apply(const Collapse& c);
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
  std::vector<std::vector<int32_t>> vertex_faces_;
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
  std::vector<uint32_t> mark_;                               // stamps for the link condition
  uint32_t stamp_ = 0;
  std::vector<double> sal_num_, sal_den_;  // carried saliency mass per face (area x s, area)
  int64_t face_count_ = 0;
  // Priority queue (min-heap on cost) with lazy deletion: an entry whose vertex versions changed
  // is skipped.
  std::vector<HeapEntry> heap_;
  // scratch
  std::vector<int32_t> tmp_a_, tmp_b_, tmp_c_, tmp_d_;
  std::vector<std::pair<int32_t, int32_t>> cur_merge_;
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
  vertex_faces_.assign(nw, {});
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
  for (int32_t v = 0; v < nw; ++v) vertex_faces_[v].reserve(valence[v]);
  for (int32_t f = 0; f < nf; ++f)
    if (face_alive_[f])
      for (int c = 0; c < 3; ++c) vertex_faces_[fv_[3 * f + c]].push_back(f);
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
  mark_.assign(p_.size(), 0u);
}

// Back-to-back duplicates (a face and its reverse on the same three welded vertices, same
// material: a double-sided sheet) make every edge they share non-manifold, which would lock the
// whole sheet. The later face of each such pair moves to a second layer of vertices (copies of
// its vertices), so both sides are manifold sheets, simplified on their own; where the sheet
// meets the rest of the mesh, its rim becomes an open boundary of both layers (locked by default,
// so the layers stay joined there). Faces duplicated more than once are left as they are.
void Simplifier::split_back_to_back() {
  const int32_t nf = mesh_.num_faces();
  auto same_corners = [&](int32_t f, int32_t g) {  // the corners of a face are distinct
    const int32_t* a = &fv_[3 * f];
    const int32_t* b = &fv_[3 * g];
    for (int k = 0; k < 3; ++k)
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
        vertex_faces_.emplace_back();
      }
      auto& fs = vertex_faces_[v];
      fs.erase(std::find(fs.begin(), fs.end(), g));
      fv_[3 * g + k] = twin_vertex[v];
      vertex_faces_[twin_vertex[v]].push_back(g);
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
  // Per vertex v, the (other corner, face slot) pairs of its faces, sorted: a run of one other
  // corner u is the face set of edge (v, u). Each edge is classified at its lower vertex, so when
  // v's kind is decided every edge of v has been seen. A vertex whose faces form more than one fan
  // (two cones touching at a point) is non-manifold too: union the faces that share an edge.
  std::vector<std::pair<int32_t, int32_t>> others;
  std::vector<int32_t> parent;
  auto find = [&](int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  kind_.assign(nw, Kind::kManifold);
  lock_reason_.assign(nw, kLockNone);
  for (int32_t v = 0; v < nw; ++v) {
    const auto& faces = vertex_faces_[v];
    if (faces.empty()) {
      kind_[v] = Kind::kLocked;
      continue;
    }
    others.clear();
    for (int32_t i = 0; i < static_cast<int32_t>(faces.size()); ++i)
      for (int c = 0; c < 3; ++c)
        if (fv_[3 * faces[i] + c] != v) others.push_back({fv_[3 * faces[i] + c], i});
    std::sort(others.begin(), others.end());
    for (size_t i = 0; i < others.size();) {
      size_t j = i + 1;
      while (j < others.size() && others[j].first == others[i].first) ++j;
      const int32_t a = v, b = others[i].first;
      if (b > a) {
        const size_t n = j - i;
        const int32_t f = faces[others[i].second];
        if (n == 1) {
          ++n_boundary[a];
          ++n_boundary[b];
          mark_special(f, a, b);
        } else if (n >= 3) {
          nonmanifold[a] = nonmanifold[b] = 1;
          ++result_->nonmanifold_edges;
        } else {
          const int32_t g = faces[others[i + 1].second];
          if (fw_[3 * f + corner_of(f, a)] != fw_[3 * g + corner_of(g, a)] ||
              fw_[3 * f + corner_of(f, b)] != fw_[3 * g + corner_of(g, b)]) {
            ++n_seam[a];
            ++n_seam[b];
            mark_special(f, a, b);
            mark_special(g, a, b);
          }
        }
      }
      i = j;
    }
    parent.resize(faces.size());
    std::iota(parent.begin(), parent.end(), 0);
    for (size_t i = 1; i < others.size(); ++i)
      if (others[i].first == others[i - 1].first)
        parent[find(others[i].second)] = find(others[i - 1].second);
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
double Simplifier::segment_cost(int32_t r, int32_t s, double t, bool endpoint) const {
  const Eigen::Vector3d p = (1 - t) * p_[r] + t * p_[s];
  double cost = 0.0;
  for (const auto& [wr, ws] : cur_merge_) {
    const Vector5d x = x5(p, (1 - t) * wedges_[wr].uv + t * wedges_[ws].uv);
    cost += wq_[wr].evaluate(x);
    if (!endpoint) cost += wq_[ws].evaluate(x);
  }
  if (!endpoint) {
    for (int32_t ws : tmp_d_) {
      bool merged = false;
      for (const auto& m : cur_merge_) merged |= m.second == ws;
      if (!merged) cost += wq_[ws].evaluate(x5(p, wedges_[ws].uv));
    }
  }
  return cost;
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
bool Simplifier::segment_collapse(int32_t r, int32_t s, const std::vector<double>& ts,
                                  Collapse* c) {
  // t = 1 alone (s stays): the cost is what r adds at s's place. Otherwise s moves too and the
  // cost is the total error of the merged vertex, its unmerged wedges included.
  const bool endpoint = ts.size() == 1 && ts[0] == 1.0;
  if (!endpoint) wedges_of(s, &tmp_d_);
  cur_merge_ = c->merge;
  c->alternatives.clear();
  for (double t : ts) c->alternatives.push_back({segment_cost(r, s, t, endpoint), t});
  sort_by_cost(&c->alternatives);
  const auto best = c->alternatives.front();
  c->alternatives.erase(c->alternatives.begin());
  place_on_segment(best.second, best.first, c);
  return std::isfinite(best.first);
}

void Simplifier::segment_alternatives(Collapse* c) {
  cur_merge_ = c->merge;
  wedges_of(c->s, &tmp_d_);
  c->alternatives.clear();
  for (double t : {0.0, 0.5, 1.0})
    c->alternatives.push_back({segment_cost(c->r, c->s, t, false), t});
  sort_by_cost(&c->alternatives);
  c->optimal = false;
}

bool Simplifier::evaluate(int32_t a, int32_t b, Collapse* c) {
  c->optimal = false;
  faces_with(a, b, &tmp_a_);
  if (tmp_a_.empty() || tmp_a_.size() > 2) return false;
  bool special = tmp_a_.size() == 1;
  if (!special) {
    const int32_t f = tmp_a_[0], g = tmp_a_[1];
    special = fw_[3 * f + corner_of(f, a)] != fw_[3 * g + corner_of(g, a)] ||
              fw_[3 * f + corner_of(f, b)] != fw_[3 * g + corner_of(g, b)];
  }
  const Kind ka = kind_[a], kb = kind_[b];
  enum Mode { kOptimal, kSegment, kEndpoint } mode;
  int32_t r = a, s = b;
  if (special) {
    if (ka == Kind::kCurve && kb == Kind::kCurve) {
      mode = kSegment;
    } else if (ka == Kind::kCurve && kb == Kind::kLocked) {
      mode = kEndpoint;
    } else if (ka == Kind::kLocked && kb == Kind::kCurve) {
      mode = kEndpoint;
      std::swap(r, s);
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
    } else {
      return false;
    }
  }
  c->r = r;
  c->s = s;
  // Wedge map r -> s from the faces on the edge; it must be a function covering r's wedges.
  c->merge.clear();
  for (int32_t f : tmp_a_) {
    const int32_t wr = fw_[3 * f + corner_of(f, r)], ws = fw_[3 * f + corner_of(f, s)];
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
    wedges_of(r, &tmp_b_);
    for (int32_t w : tmp_b_) {
      bool found = false;
      for (const auto& m : c->merge) found |= m.first == w;
      if (!found) return false;
    }
  }
  {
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
    AttributeQuadric q = wq_[wr];
    q += wq_[ws];
    Vector5d x;
    const Eigen::Vector3d mid = 0.5 * (p_[r] + p_[s]);
    const double len = (p_[r] - p_[s]).norm();
    const Eigen::Vector2d uv_mid = 0.5 * (wedges_[wr].uv + wedges_[ws].uv);
    const double uv_len = (wedges_[wr].uv - wedges_[ws].uv).norm();
    if (q.minimize(&x) && (x.head<3>() - mid).norm() <= len &&
        (x.tail<2>() / opt_.uv_weight - uv_mid).norm() <= uv_len + 1e-9) {
      c->position = x.head<3>();
      c->moves_s = true;
      c->cost = q.evaluate(x);
      c->new_uv.assign(1, {ws, x.tail<2>() / opt_.uv_weight});
      // The segment placements are the fallback if the optimum is invalid: computed only then
      // (segment_alternatives(), from run()).
      c->alternatives.clear();
      c->optimal = true;
      return true;
    }
    static const std::vector<double> kCandidates = {0.0, 0.5, 1.0};
    return segment_collapse(r, s, kCandidates, c);
  }
  static const std::vector<double> kSegmentTs = {0.0, 0.5, 1.0};
  static const std::vector<double> kEndpointT = {1.0};
  return segment_collapse(r, s, mode == kSegment ? kSegmentTs : kEndpointT, c);
}

bool Simplifier::valid(const Collapse& c) {
  const int32_t r = c.r, s = c.s;
  faces_with(r, s, &tmp_a_);
  // Link condition: the common neighbours of r and s are exactly the apexes of the edge's faces.
  // O(deg r + deg s) with stamps.
  tmp_c_.clear();
  for (int32_t f : tmp_a_)
    for (int k = 0; k < 3; ++k)
      if (fv_[3 * f + k] != r && fv_[3 * f + k] != s) tmp_c_.push_back(fv_[3 * f + k]);
  std::sort(tmp_c_.begin(), tmp_c_.end());
  const uint32_t st = next_stamp();
  for (int32_t f : vertex_faces_[r]) {
    if (!face_alive_[f]) continue;
    for (int k = 0; k < 3; ++k) mark_[fv_[3 * f + k]] = st;
  }
  tmp_b_.clear();
  for (int32_t f : vertex_faces_[s]) {
    if (!face_alive_[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t x = fv_[3 * f + k];
      if (x != r && x != s && mark_[x] == st) tmp_b_.push_back(x);
    }
  }
  std::sort(tmp_b_.begin(), tmp_b_.end());
  tmp_b_.erase(std::unique(tmp_b_.begin(), tmp_b_.end()), tmp_b_.end());
  if (tmp_b_ != tmp_c_) return false;
  // A face of r whose other two corners are both apexes would become a duplicate face.
  for (int32_t f : vertex_faces_[r]) {
    if (!face_alive_[f]) continue;
    int apexes = 0;
    bool on_edge = false;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = fv_[3 * f + k];
      on_edge |= v == s;
      apexes += v != r && std::binary_search(tmp_c_.begin(), tmp_c_.end(), v);
    }
    if (!on_edge && apexes == 2) return false;
  }
  auto new_uv_of = [&](int32_t w, Eigen::Vector2d* uv) {
    for (const auto& m : c.merge)
      if (m.first == w) w = m.second;
    for (const auto& n : c.new_uv)
      if (n.first == w) {
        *uv = n.second;
        return;
      }
    *uv = wedges_[w].uv;
  };
  for (int32_t v : {r, s}) {
    if (v == s && !c.moves_s) break;  // the faces of s alone do not change
    for (int32_t f : vertex_faces_[v]) {
      if (!face_alive_[f]) continue;
      bool has_r = false, has_s = false;
      for (int k = 0; k < 3; ++k) {
        has_r |= fv_[3 * f + k] == r;
        has_s |= fv_[3 * f + k] == s;
      }
      if (has_r && has_s) continue;  // removed by the collapse
      Eigen::Vector3d p0[3], p1[3];
      Eigen::Vector2d t0[3], t1[3];
      bool uv_ok = true;
      for (int k = 0; k < 3; ++k) {
        const int32_t u = fv_[3 * f + k], w = fw_[3 * f + k];
        p0[k] = p_[u];
        p1[k] = (u == r || u == s) ? c.position : p_[u];
        t0[k] = wedges_[w].uv;
        uv_ok &= wedges_[w].has_uv;
        if (u == r || u == s) {
          new_uv_of(w, &t1[k]);
        } else {
          t1[k] = t0[k];
        }
      }
      const Eigen::Vector3d n0 = (p0[1] - p0[0]).cross(p0[2] - p0[0]);
      const Eigen::Vector3d n1 = (p1[1] - p1[0]).cross(p1[2] - p1[0]);
      const double l0 = n0.norm(), l1 = n1.norm();
      if (!(l1 > 1e-12)) return false;
      if (l0 > 0 && n0.dot(n1) < opt_.min_normal_cos * l0 * l1) return false;
      // Small turns must not add up to a flip either: stay within 90 degrees of the input face.
      if (!(n1.dot(normal0_[f]) > 0.0)) return false;
      if (uv_ok) {
        const double a0 = cross_z(t0[0], t0[1], t0[2]), a1 = cross_z(t1[0], t1[1], t1[2]);
        if (std::abs(a0) > 1e-14 && !(a0 * a1 > 0)) return false;
      }
    }
  }
  return true;
}

void Simplifier::apply(const Collapse& c) {
  const int32_t r = c.r, s = c.s;
  faces_with(r, s, &tmp_a_);
  for (int32_t f : tmp_a_) {
    face_alive_[f] = 0;
    --face_count_;
  }
  if (!sal_num_.empty()) {
    // A removed face hands its saliency mass to the faces that take its place: those of r or s
    // on its apex (the two edges that merge into one).
    for (int32_t f : tmp_a_) {
      int32_t apex = kNone;
      for (int k = 0; k < 3; ++k)
        if (fv_[3 * f + k] != r && fv_[3 * f + k] != s) apex = fv_[3 * f + k];
      tmp_b_.clear();
      for (int32_t v : {r, s})
        for (int32_t g : vertex_faces_[v])
          if (face_alive_[g] &&
              (fv_[3 * g] == apex || fv_[3 * g + 1] == apex || fv_[3 * g + 2] == apex))
            tmp_b_.push_back(g);
      if (tmp_b_.empty())
        for (int32_t g : vertex_faces_[s])
          if (face_alive_[g]) tmp_b_.push_back(g);
      for (int32_t g : tmp_b_) {
        sal_num_[g] += sal_num_[f] / static_cast<double>(tmp_b_.size());
        sal_den_[g] += sal_den_[f] / static_cast<double>(tmp_b_.size());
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
  for (int32_t f : vertex_faces_[r]) {
    if (!face_alive_[f]) continue;
    const int k = corner_of(f, r);
    fv_[3 * f + k] = s;
    int32_t w = fw_[3 * f + k];
    for (const auto& m : c.merge)
      if (m.first == w) {
        w = m.second;
        break;
      }
    fw_[3 * f + k] = w;
    vertex_faces_[s].push_back(f);
  }
  auto& fs = vertex_faces_[s];
  fs.erase(std::remove_if(fs.begin(), fs.end(), [&](int32_t f) { return !face_alive_[f]; }),
           fs.end());
  // The apexes of the removed faces drop them too, so every face list holds live faces only.
  for (int32_t f : tmp_a_)
    for (int k = 0; k < 3; ++k) {
      const int32_t x = fv_[3 * f + k];
      if (x == r || x == s) continue;
      auto& fx = vertex_faces_[x];
      fx.erase(std::remove(fx.begin(), fx.end(), f), fx.end());
    }
  std::vector<int32_t>().swap(vertex_faces_[r]);
  ++version_[r];
  // A locked s neither moves nor changes the cost of its other edges: its queued edges stay valid.
  if (kind_[s] != Kind::kLocked) ++version_[s];
  result_->max_cost = std::max(result_->max_cost, c.cost);
  ++result_->collapses;
}

constexpr int kMaxPasses = 16;  // queue rebuilds; later passes rarely find more than a few
void Simplifier::run(int64_t target) {
  setup();
  classify();
  build_quadrics();
  const int32_t nw = static_cast<int32_t>(p_.size());
  Collapse c;
  std::vector<int32_t> nb;
  for (int pass = 0; face_count_ > target && pass < kMaxPasses; ++pass) {
    heap_.clear();
    for (int32_t v = 0; v < nw; ++v) {
      if (vertex_faces_[v].empty()) continue;
      neighbors(v, &nb);
      for (int32_t u : nb) {
        if (u < v) continue;
        if (evaluate(v, u, &c)) heap_push(key(c.cost, c), v, u);
      }
    }
    int64_t done = 0;
    while (!heap_.empty() && face_count_ > target) {
      std::pop_heap(heap_.begin(), heap_.end());
      const HeapEntry e = heap_.back();
      heap_.pop_back();
      if (version_[e.a] != e.va || version_[e.b] != e.vb) continue;  // superseded
      if (vertex_faces_[e.a].empty() || vertex_faces_[e.b].empty()) continue;
      if (!evaluate(e.a, e.b, &c)) continue;
      bool ok = valid(c);
      if (!ok && c.optimal) segment_alternatives(&c);
      // The best placement is invalid: try the others in cost order; one that costs more than the
      // next queued collapse goes back into the queue at its cost.
      for (size_t i = 0; !ok && i < c.alternatives.size(); ++i) {
        const auto [cost, t] = c.alternatives[i];
        if (!heap_.empty() && key(cost, c) > heap_.front().cost) {
          heap_push(key(cost, c), e.a, e.b);
          break;
        }
        place_on_segment(t, cost, &c);
        ok = valid(c);
      }
      if (!ok) continue;
      const bool locked = kind_[c.s] == Kind::kLocked;
      if (locked) neighbors(c.r, &nb);
      apply(c);
      ++done;
      // Every edge at s changes cost (eagerly re-evaluated: costs are not monotone when the
      // placement falls back to the segment candidates). A locked s neither moves nor changes the
      // cost of its other edges (a collapse into s costs what the removed vertex adds), so only
      // the edges it took over from r are new.
      if (!locked) neighbors(c.s, &nb);
      const int32_t sv = c.s;
      for (int32_t u : nb)
        if (u != sv && evaluate(sv, u, &c)) heap_push(key(c.cost, c), sv, u);
    }
    ++result_->passes;
    if (done == 0) break;
  }
  if (face_count_ > target) explain_stop(&nb);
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
    neighbors(v, nb);
    for (int32_t u : *nb) {
      if (u < v) continue;
      ++d.edges;
      if (kind_[u] == Kind::kLocked && kind_[v] == Kind::kLocked) {
        ++d.edges_locked;
      } else if (!evaluate(v, u, &c)) {
        ++d.edges_constrained;
      } else {
        bool ok = valid(c);
        if (!ok && c.optimal) segment_alternatives(&c);
        for (size_t i = 0; !ok && i < c.alternatives.size(); ++i) {
          place_on_segment(c.alternatives[i].second, c.alternatives[i].first, &c);
          ok = valid(c);
        }
        d.edges_invalid += !ok;  // a valid one is left only when the passes ran out
      }
    }
  }
}

void Simplifier::output(int64_t target) {
  TexturedMesh& out = result_->mesh;
  out.materials = mesh_.materials;
  out.images = mesh_.images;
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
            ? " (unlocking the boundary lets its vertices slide)"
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
  Simplifier s(mesh, options, &result, cap);
  s.run(target);
  if (target >= nf) {
    result.stop_reason = StopReason::kNothingToDo;
    result.message = "the target of " + std::to_string(target) +
                     " faces is the input's face count: nothing to simplify";
  }
  return result;
}

}  // namespace texsal
