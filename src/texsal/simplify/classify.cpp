// Simplifier setup and classification: welded vertices and their face lists, wedges, the
// back-to-back split, vertex kinds and the special (seam, material, boundary) half-edges.
#include "texsal/simplify/simplifier.h"

#include <cstring>
#include <numeric>

#include "texsal/mesh/weld.h"

namespace texsal {
namespace simplify_internal {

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

}  // namespace simplify_internal
}  // namespace texsal
