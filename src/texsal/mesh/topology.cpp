#include "texsal/mesh/topology.h"

#include <algorithm>
#include <cassert>
#include <numeric>

namespace texsal {
namespace {

uint64_t edge_key(int32_t a, int32_t b) {
  const auto [lo, hi] = std::minmax(a, b);
  return (static_cast<uint64_t>(static_cast<uint32_t>(lo)) << 32) | static_cast<uint32_t>(hi);
}

bool is_collapsed(const int32_t* c) {
  return c[0] == c[1] || c[1] == c[2] || c[2] == c[0];
}

// Faces are visited in ascending order and a non-collapsed face uses an edge once, so face0 < face1
// are the two lowest-index faces on the edge.
struct EdgeRecord {
  int32_t count = 0;
  int32_t face0 = kNone;
  int32_t face1 = kNone;
};

// Union-find whose root is always the lowest face of its set (components are numbered by it).
int32_t find_root(std::vector<int32_t>& parent, int32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];  // path halving
    x = parent[x];
  }
  return x;
}

void unite(std::vector<int32_t>& parent, int32_t a, int32_t b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

}  // namespace

Topology build_topology(const TexturedMesh& mesh, const WeldOptions& weld) {
  Topology t;
  t.weld = weld_positions(mesh, weld);
  const std::vector<int32_t>& wf = t.weld.faces;
  const int32_t nf = static_cast<int32_t>(wf.size() / 3);
  const int32_t nv = t.weld.num_welded;
  const size_t ns = 3 * static_cast<size_t>(nf);

  // Edge table without hashing: bucket the face edges (half-edges) by their lower vertex with a
  // counting sort, then sort each small bucket by (upper vertex, half-edge) and group equal runs.
  // Sequential memory access, O(#F + #V) plus O(d log d) per vertex of bucket size d. Buckets
  // stay in ascending half-edge (face) order, so a run starts with the edge's lowest faces.
  std::vector<int32_t> offset(static_cast<size_t>(nv) + 1, 0);
  std::vector<char> collapsed(nf, 0);
  for (int32_t f = 0; f < nf; ++f) {
    const int32_t* c = &wf[3 * static_cast<size_t>(f)];
    if (is_collapsed(c)) {
      collapsed[f] = 1;
      ++t.num_collapsed_faces;
      continue;
    }
    for (int k = 0; k < 3; ++k) ++offset[std::min(c[k], c[(k + 1) % 3]) + 1];
  }
  std::partial_sum(offset.begin(), offset.end(), offset.begin());
  struct HalfEdge {
    int32_t hi;  // upper vertex of the edge
    int32_t he;  // 3 * face + slot
  };
  std::vector<HalfEdge> bucket(offset[nv]);
  {
    std::vector<int32_t> fill(offset.begin(), offset.end() - 1);
    for (int32_t f = 0; f < nf; ++f) {
      if (collapsed[f]) continue;
      const int32_t* c = &wf[3 * static_cast<size_t>(f)];
      for (int k = 0; k < 3; ++k) {
        const auto [lo, hi] = std::minmax(c[k], c[(k + 1) % 3]);
        bucket[fill[lo]++] = {hi, 3 * f + k};
      }
    }
  }
  std::vector<EdgeRecord> edges;
  edges.reserve(ns / 2 + 16);  // a closed mesh has 1.5 #F edges
  std::vector<int32_t> face_edge(ns, kNone);
  for (int32_t v = 0; v < nv; ++v) {
    HalfEdge* first = bucket.data() + offset[v];
    HalfEdge* last = bucket.data() + offset[v + 1];
    std::sort(first, last, [](const HalfEdge& a, const HalfEdge& b) {
      return a.hi != b.hi ? a.hi < b.hi : a.he < b.he;
    });
    for (const HalfEdge* h = first; h != last; ++h) {
      if (h == first || h->hi != (h - 1)->hi) edges.emplace_back();
      EdgeRecord& r = edges.back();
      const int32_t f = h->he / 3;
      if (r.count == 0) {
        r.face0 = f;
      } else if (r.count == 1) {
        r.face1 = f;
      }
      ++r.count;
      face_edge[h->he] = static_cast<int32_t>(edges.size()) - 1;
    }
  }
  t.num_edges = static_cast<int64_t>(edges.size());
  for (const EdgeRecord& r : edges) {
    if (r.count == 1) ++t.num_boundary_edges;
    if (r.count >= 3) ++t.num_nonmanifold_edges;
  }

  t.edge_neighbors.resize(ns);
  t.edge_kinds.resize(ns);
  std::vector<int32_t> parent(nf);
  std::iota(parent.begin(), parent.end(), 0);
  for (int32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const size_t s = 3 * static_cast<size_t>(f) + k;
      const int32_t e = face_edge[s];
      if (e == kNone || edges[e].count == 1) {
        t.edge_neighbors[s] = f;
        t.edge_kinds[s] = EdgeKind::kBoundary;
        continue;
      }
      const EdgeRecord& r = edges[e];
      t.edge_neighbors[s] = (f == r.face0) ? r.face1 : r.face0;
      t.edge_kinds[s] = r.count == 2 ? EdgeKind::kManifold : EdgeKind::kNonManifold;
      unite(parent, f, r.face0);
    }
  }
  // A collapsed face (a, a, b) joins the faces on edge (a, b); (a, a, a) stays alone.
  for (int32_t f = 0; f < nf && t.num_collapsed_faces > 0; ++f) {
    if (!collapsed[f]) continue;
    const int32_t* c = &wf[3 * static_cast<size_t>(f)];
    const int32_t a = c[0], b = (c[1] != a) ? c[1] : c[2];
    if (a == b) continue;
    const auto [lo, hi] = std::minmax(a, b);
    const HalfEdge* first = bucket.data() + offset[lo];
    const HalfEdge* last = bucket.data() + offset[lo + 1];
    const HalfEdge* h = std::lower_bound(
        first, last, hi, [](const HalfEdge& x, int32_t value) { return x.hi < value; });
    if (h != last && h->hi == hi) unite(parent, f, h->he / 3);
  }

  t.component.resize(nf);
  for (int32_t f = 0; f < nf; ++f) {
    const int32_t root = find_root(parent, f);
    t.component[f] = (root == f) ? t.num_components++ : t.component[root];
  }
  return t;
}

Rings compute_rings(const Topology& t) {
  const int32_t nf = t.num_faces();
  const size_t ns = 3 * static_cast<size_t>(nf);
  const std::vector<int32_t>& wf = t.weld.faces;
  const std::vector<int32_t>& nb = t.edge_neighbors;
  const std::vector<EdgeKind>& kinds = t.edge_kinds;

  // across[s] for a manifold slot s of face f: the half-edge 3 g + j on the other side, where g is
  // the neighbour and j its slot for the same edge (the edge a walk arrives through and must not
  // leave by); -1 across boundary and non-manifold edges. j is the slot of g pointing back to f,
  // disambiguated by the vertex pair when g shares several edges with f.
  std::vector<int32_t> across(ns, -1);
  for (int32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const size_t s = 3 * static_cast<size_t>(f) + k;
      if (kinds[s] != EdgeKind::kManifold) continue;
      const int32_t g = nb[s];
      const size_t g3 = 3 * static_cast<size_t>(g);
      int found = -1, matches = 0;
      for (int j = 0; j < 3; ++j) {
        if (nb[g3 + j] == f && kinds[g3 + j] == EdgeKind::kManifold) {
          found = j;
          ++matches;
        }
      }
      if (matches > 1) {
        const uint64_t key = edge_key(wf[s], wf[3 * static_cast<size_t>(f) + (k + 1) % 3]);
        for (int j = 0; j < 3; ++j) {
          if (nb[g3 + j] == f && edge_key(wf[g3 + j], wf[g3 + (j + 1) % 3]) == key) found = j;
        }
      }
      assert(found >= 0 && "a manifold neighbour must share the edge");
      across[s] = static_cast<int32_t>(g3) + found;
    }
  }

  // A walk is active on half-edge w = 3 g + j (on face g, arrived through slot j), or stopped on
  // face g, coded -1 - g.
  auto face_of = [](int32_t w) { return w >= 0 ? w / 3 : -1 - w; };
  // The two continuations of a walk, through the face's other slots in ascending slot order.
  auto extend = [&](int32_t w, int32_t* out) {
    if (w < 0) {
      out[0] = out[1] = w;
      return;
    }
    const int32_t g = w / 3, j = w - 3 * g;
    const int32_t s0 = 3 * g + (j == 0 ? 1 : 0), s1 = 3 * g + (j == 2 ? 1 : 2);
    out[0] = across[s0] >= 0 ? across[s0] : -1 - g;
    out[1] = across[s1] >= 0 ? across[s1] : -1 - g;
  };

  Rings r;
  r.ring1.resize(ns);
  r.ring2.resize(2 * ns);
  r.ring3.resize(4 * ns);
  for (int32_t f = 0; f < nf; ++f) {
    int32_t w1[3], w2[6], w3[12];
    for (int k = 0; k < 3; ++k) {
      const int32_t s = 3 * f + k;
      w1[k] = across[s] >= 0 ? across[s] : -1 - f;
    }
    for (int j = 0; j < 3; ++j) extend(w1[j], &w2[2 * j]);
    for (int j = 0; j < 6; ++j) extend(w2[j], &w3[2 * j]);
    int32_t* r1 = &r.ring1[3 * static_cast<size_t>(f)];
    int32_t* r2 = &r.ring2[6 * static_cast<size_t>(f)];
    int32_t* r3 = &r.ring3[12 * static_cast<size_t>(f)];
    for (int j = 0; j < 3; ++j) r1[j] = face_of(w1[j]);
    for (int j = 0; j < 6; ++j) r2[j] = face_of(w2[j]);
    for (int j = 0; j < 12; ++j) r3[j] = face_of(w3[j]);
  }
  return r;
}

}  // namespace texsal
