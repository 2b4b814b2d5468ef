#include "texsal/mesh/topology.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <utility>

#include "mesh/procedural.h"
#include "support/test_helpers.h"
#include "texsal/mesh/npy.h"

namespace texsal {
namespace {

using Rows = std::vector<std::vector<int32_t>>;

Rows rows_of(const std::vector<int32_t>& flat, int width) {
  Rows rows(flat.size() / width);
  for (size_t i = 0; i < rows.size(); ++i) {
    rows[i].assign(flat.begin() + i * width, flat.begin() + (i + 1) * width);
  }
  return rows;
}

Rows sorted_rows(Rows rows) {
  for (auto& r : rows) std::sort(r.begin(), r.end());
  return rows;
}

std::vector<EdgeKind> kinds_from(const std::string& s) {
  std::vector<EdgeKind> k;
  for (char c : s) {
    if (c == 'm') k.push_back(EdgeKind::kManifold);
    if (c == 'b') k.push_back(EdgeKind::kBoundary);
    if (c == 'n') k.push_back(EdgeKind::kNonManifold);
  }
  return k;
}

std::vector<int32_t> iota_ids(int32_t n) {
  std::vector<int32_t> v(n);
  for (int32_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

TexturedMesh concatenate(const TexturedMesh& a, const TexturedMesh& b) {
  TexturedMesh m = a;
  const int32_t off = a.num_vertices();
  m.positions.insert(m.positions.end(), b.positions.begin(), b.positions.end());
  for (int32_t v : b.faces) m.faces.push_back(v + off);
  m.face_materials.assign(m.num_faces(), kNone);
  m.face_uvs.clear();
  m.uvs.clear();
  return m;
}

// ---------------------------------------------------------------------------------------------
// Topology

TEST(Topology, TetrahedronNeighboursInSlotOrder) {
  const Topology t = build_topology(test::tetrahedron());
  // Faces (0,1,2) (0,3,1) (0,2,3) (1,3,2); slots v0v1, v1v2, v2v0.
  EXPECT_EQ(t.edge_neighbors, (std::vector<int32_t>{1, 3, 2, 2, 3, 0, 0, 3, 1, 1, 2, 0}));
  EXPECT_EQ(t.edge_kinds, kinds_from("mmm mmm mmm mmm"));
  EXPECT_EQ(t.num_edges, 6);
  EXPECT_EQ(t.num_boundary_edges, 0);
  EXPECT_EQ(t.num_nonmanifold_edges, 0);
  EXPECT_EQ(t.num_components, 1);
  EXPECT_TRUE(t.is_closed_manifold());
}

TEST(Topology, ClosedMeshesHaveEulerCharacteristicTwo) {
  for (const TexturedMesh& m : {test::cube(), test::icosphere(0), test::icosphere(4)}) {
    const Topology t = build_topology(m);
    EXPECT_TRUE(t.is_closed_manifold()) << m.source_path;
    EXPECT_EQ(t.weld.num_welded - t.num_edges + m.num_faces(), 2) << m.source_path;
    EXPECT_EQ(2 * t.num_edges, 3 * static_cast<int64_t>(m.num_faces()));
  }
  const Topology torus = build_topology(test::torus(12, 8));
  EXPECT_TRUE(torus.is_closed_manifold());
  EXPECT_EQ(torus.weld.num_welded - torus.num_edges + 2 * 12 * 8, 0);
}

TEST(Topology, NeighboursShareTheSlotEdgeAndAreSymmetric) {
  const TexturedMesh m = test::icosphere(3);
  const Topology t = build_topology(m);
  const auto& wf = t.weld.faces;
  for (int32_t f = 0; f < t.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t g = t.edge_neighbors[3 * f + k];
      ASSERT_NE(g, f);
      const int32_t a = wf[3 * f + k], b = wf[3 * f + (k + 1) % 3];
      int back = -1;
      for (int j = 0; j < 3; ++j) {
        if (std::minmax(wf[3 * g + j], wf[3 * g + (j + 1) % 3]) == std::minmax(a, b)) back = j;
      }
      ASSERT_GE(back, 0) << "face " << f << " slot " << k;
      EXPECT_EQ(t.edge_neighbors[3 * g + back], f);
    }
  }
}

TEST(Topology, OpenStripBoundarySlotsHoldTheFaceItself) {
  // Quad i = faces 2i (a,c,d) and 2i+1 (a,d,b); the strip's dual graph is the path 1-0-3-2-5-4.
  const Topology t = build_topology(test::open_strip(3));
  EXPECT_EQ(t.edge_neighbors,
            (std::vector<int32_t>{0, 3, 1, 0, 1, 1, 2, 5, 3, 2, 3, 0, 4, 4, 5, 4, 5, 2}));
  EXPECT_EQ(t.edge_kinds, kinds_from("bmm mbb bmm mbm bbm mbm"));
  EXPECT_EQ(t.num_edges, 8 + 6 - 1);  // V + F - chi, chi = 1 for a disc
  EXPECT_EQ(t.num_boundary_edges, 8);
  EXPECT_EQ(t.num_nonmanifold_edges, 0);
  EXPECT_FALSE(t.is_closed_manifold());
  EXPECT_EQ(t.num_components, 1);
}

TEST(Topology, SeamStripIsConnectedThroughWeldedPositions) {
  const Topology t = build_topology(test::seam_strip());
  EXPECT_EQ(t.weld.num_welded, 4);
  EXPECT_EQ(t.edge_neighbors, (std::vector<int32_t>{0, 0, 1, 0, 1, 1}));
  EXPECT_EQ(t.num_edges, 5);
  EXPECT_EQ(t.num_boundary_edges, 4);
  EXPECT_EQ(t.num_components, 1);
}

TEST(Topology, NonManifoldFanPicksTheLowestOtherFace) {
  const Topology t = build_topology(test::nonmanifold_fan());
  EXPECT_EQ(t.edge_neighbors, (std::vector<int32_t>{1, 0, 0, 0, 1, 1, 0, 2, 2}));
  EXPECT_EQ(t.edge_kinds, kinds_from("nbb nbb nbb"));
  EXPECT_EQ(t.num_edges, 7);
  EXPECT_EQ(t.num_boundary_edges, 6);
  EXPECT_EQ(t.num_nonmanifold_edges, 1);
  EXPECT_EQ(t.num_components, 1);  // non-manifold edges connect
}

TEST(Topology, FourFacesOnOneEdge) {
  // Face 0 is elsewhere; faces 1..4 share edge (0,1). Each gets the lowest face other than itself.
  TexturedMesh m;
  for (float p : {0.f, 0.f, 0.f, 0.f, 0.f, 1.f,  1.f, 0.f, 0.f, -1.f, 0.f,
                  0.f, 0.f, 1.f, 0.f, 0.f, -1.f, 0.f, 5.f, 5.f, 5.f})
    m.positions.push_back(p);
  m.faces = {2, 3, 6, 0, 1, 2, 1, 0, 3, 0, 1, 4, 1, 0, 5};
  const Topology t = build_topology(m);
  const std::vector<int32_t> slot0 = {t.edge_neighbors[3], t.edge_neighbors[6], t.edge_neighbors[9],
                                      t.edge_neighbors[12]};
  EXPECT_EQ(slot0, (std::vector<int32_t>{2, 1, 1, 1}));
  EXPECT_EQ(t.edge_kinds[3], EdgeKind::kNonManifold);
  EXPECT_EQ(t.num_nonmanifold_edges, 1);
  // Face 0 = (2,3,6) touches the fan only at vertices 2 and 3 (edge (2,3) is its own): a separate
  // component.
  EXPECT_EQ(t.component, (std::vector<int32_t>{0, 1, 1, 1, 1}));
  EXPECT_EQ(t.num_components, 2);
}

TEST(Topology, ComponentsAreNumberedByTheirLowestFace) {
  // Two disjoint tetrahedra with interleaved faces, plus a triangle touching one of them at a
  // single vertex (vertex contact does not connect).
  TexturedMesh a = test::tetrahedron(), b = test::tetrahedron();
  for (size_t i = 0; i < b.positions.size(); i += 3) b.positions[i] += 10.f;
  TexturedMesh two = concatenate(a, b);
  TexturedMesh m = two;
  m.faces.clear();
  for (int f = 0; f < 4; ++f) {
    for (int c = 0; c < 3; ++c) m.faces.push_back(two.faces[3 * f + c]);
    for (int c = 0; c < 3; ++c) m.faces.push_back(two.faces[3 * (f + 4) + c]);
  }
  for (float p : {1.f, 1.f, 3.f, 2.f, 1.f, 3.f}) m.positions.push_back(p);
  m.faces.insert(m.faces.end(), {0, 8, 9});  // shares vertex 0 with the first tetrahedron only
  const Topology t = build_topology(m);
  EXPECT_EQ(t.component, (std::vector<int32_t>{0, 1, 0, 1, 0, 1, 0, 1, 2}));
  EXPECT_EQ(t.num_components, 3);
  EXPECT_EQ(t.num_edges, 6 + 6 + 3);
}

TEST(Topology, CollapsedFacesTakeNoPartInAdjacency) {
  // The cube plus: a zero-width sliver (0,0,1) on the cube edge (0,1), a point face (5,5,5), and a
  // face whose two corners are distinct vertices at the same position (collapsed by welding).
  TexturedMesh m = test::cube();
  const TexturedMesh ref = m;
  m.faces.insert(m.faces.end(), {0, 0, 1, 5, 5, 5});
  m.positions.insert(m.positions.end(), {0.f, 0.f, 0.f});  // vertex 8 == vertex 0 in position
  m.faces.insert(m.faces.end(), {8, 0, 2});
  m.face_uvs.clear();
  m.face_materials.clear();
  const Topology t = build_topology(m);
  const Topology c = build_topology(ref);
  EXPECT_EQ(t.num_collapsed_faces, 3);
  EXPECT_EQ(t.num_edges, 18);
  EXPECT_EQ(t.num_boundary_edges, 0);
  EXPECT_EQ(t.num_nonmanifold_edges, 0);
  EXPECT_FALSE(t.is_closed_manifold());
  EXPECT_EQ(std::vector<int32_t>(t.edge_neighbors.begin(), t.edge_neighbors.begin() + 36),
            c.edge_neighbors);
  for (int32_t f = 12; f < 15; ++f) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(t.edge_neighbors[3 * f + k], f);
      EXPECT_EQ(t.edge_kinds[3 * f + k], EdgeKind::kBoundary);
    }
  }
  // The sliver and the welded-away face lie on cube edges (0,1) and (0,2): same component.
  EXPECT_EQ(t.component[12], 0);
  EXPECT_EQ(t.component[13], 1);
  EXPECT_EQ(t.component[14], 0);
  EXPECT_EQ(t.num_components, 2);
  const Rings r = compute_rings(t);
  for (int32_t f = 0; f < 12; ++f) {
    for (int j = 0; j < 12; ++j) EXPECT_LT(r.ring3[12 * f + j], 12);  // never a collapsed face
  }
  for (int j = 0; j < 12; ++j) EXPECT_EQ(r.ring3[12 * 13 + j], 13);
}

TEST(Topology, DuplicatedFaceMakesItsEdgesNonManifold) {
  TexturedMesh m = test::tetrahedron();
  m.faces.insert(m.faces.end(), {0, 1, 2});
  const Topology t = build_topology(m);
  EXPECT_EQ(t.num_nonmanifold_edges, 3);
  EXPECT_EQ(t.num_edges, 6);
  EXPECT_EQ(t.edge_neighbors[0], 1);   // face 0, edge (0,1): faces 0, 1, 4 -> 1
  EXPECT_EQ(t.edge_neighbors[12], 0);  // face 4, edge (0,1) -> 0
}

// ---------------------------------------------------------------------------------------------
// Rings

// The published algorithm (docs/reference-network.md 3.5), reimplemented row by row. Returns false
// in `ok` where the Python script would fail (ragged ring_1, or misaligned ring_2 / ring_3 rows).
struct PublishedRings {
  Rows ring1, ring2, ring3;
  bool ok = true;
};

PublishedRings published_rings(const std::vector<int32_t>& faces) {
  const int32_t nf = static_cast<int32_t>(faces.size() / 3);
  // trimesh face_adjacency: pairs (a < b) of faces on an edge used exactly twice, no self pairs.
  std::map<std::pair<int32_t, int32_t>, std::vector<int32_t>> edge_faces;
  for (int32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      edge_faces[std::minmax(faces[3 * f + k], faces[3 * f + (k + 1) % 3])].push_back(f);
    }
  }
  std::vector<std::pair<int32_t, int32_t>> adjacency;
  for (const auto& [edge, fs] : edge_faces) {
    if (fs.size() == 2 && fs[0] != fs[1]) adjacency.push_back(std::minmax(fs[0], fs[1]));
  }
  PublishedRings p;
  p.ring1.resize(nf);
  // ring_1(f) = [a for rows (a, f)] ++ [b for rows (f, b)], each in adjacency order.
  for (const auto& [a, b] : adjacency) p.ring1[b].push_back(a);
  for (const auto& [a, b] : adjacency) p.ring1[a].push_back(b);
  for (const auto& r : p.ring1) p.ok = p.ok && r.size() == 3;
  if (!p.ok) return p;
  // ring_2 = R[R != f] with R = ring_1[ring_1].
  p.ring2.resize(nf);
  for (int32_t f = 0; f < nf; ++f) {
    for (int32_t g : p.ring1[f])
      for (int32_t h : p.ring1[g])
        if (h != f) p.ring2[f].push_back(h);
    p.ok = p.ok && p.ring2[f].size() == 6;
  }
  if (!p.ok) return p;
  // ring_3: Q = ring_2[ring_1] (18 entries); delete the first two occurrences of each ring_1 value.
  p.ring3.resize(nf);
  for (int32_t f = 0; f < nf; ++f) {
    std::vector<int32_t> q;
    for (int32_t g : p.ring1[f]) q.insert(q.end(), p.ring2[g].begin(), p.ring2[g].end());
    for (int32_t g : p.ring1[f]) {
      for (int n = 0; n < 2; ++n) {
        auto it = std::find(q.begin(), q.end(), g);
        if (it != q.end()) q.erase(it);
      }
    }
    p.ring3[f] = q;
    p.ok = p.ok && q.size() == 12;
  }
  return p;
}

void expect_valid_rows(const Rings& r, int32_t nf) {
  ASSERT_EQ(r.ring1.size(), 3u * nf);
  ASSERT_EQ(r.ring2.size(), 6u * nf);
  ASSERT_EQ(r.ring3.size(), 12u * nf);
  for (const auto* ring : {&r.ring1, &r.ring2, &r.ring3}) {
    for (int32_t id : *ring) {
      ASSERT_GE(id, 0);
      ASSERT_LT(id, nf);
    }
  }
}

void expect_published_rings(const TexturedMesh& m, const std::string& name) {
  SCOPED_TRACE(name);
  const Topology t = build_topology(m);
  ASSERT_TRUE(t.is_closed_manifold());
  const Rings r = compute_rings(t);
  expect_valid_rows(r, m.num_faces());
  const PublishedRings p = published_rings(m.faces);
  ASSERT_TRUE(p.ok);
  EXPECT_EQ(sorted_rows(rows_of(r.ring1, 3)), sorted_rows(p.ring1));
  EXPECT_EQ(sorted_rows(rows_of(r.ring2, 6)), sorted_rows(p.ring2));
  EXPECT_EQ(sorted_rows(rows_of(r.ring3, 12)), sorted_rows(p.ring3));
  // ring1 is exactly the edge neighbours on a closed manifold (a permutation, here slot order).
  EXPECT_EQ(r.ring1, t.edge_neighbors);
}

TEST(Rings, MatchThePublishedRuleOnIcospheres) {
  for (int level = 0; level <= 3; ++level) {
    expect_published_rings(test::icosphere(level), "icosphere " + std::to_string(level));
  }
}

TEST(Rings, MatchThePublishedRuleOnTetrahedronAndCube) {
  expect_published_rings(test::tetrahedron(), "tetrahedron");
  expect_published_rings(test::cube(), "cube");
}

TEST(Rings, MatchThePublishedRuleOnARegularTorusWithRepeats) {
  const TexturedMesh m = test::torus(12, 8);
  expect_published_rings(m, "torus");
  // Valence 6 everywhere: every ring_3 row has 12 entries but only 9 distinct faces.
  const Rings r = compute_rings(build_topology(m));
  for (const auto& row : rows_of(r.ring3, 12)) {
    EXPECT_EQ(std::set<int32_t>(row.begin(), row.end()).size(), 9u);
  }
}

TEST(Rings, MatchThePublishedRuleAroundValenceThreeVertices) {
  // Face 0 of a level-1 icosphere split 1-to-3: its new vertex has valence 3, so ring_2 of the
  // three faces around it holds ring_1 faces and ring_3 holds the face itself.
  const TexturedMesh m = test::split_face(test::icosphere(1), 0, 0.05);
  expect_published_rings(m, "valence 3");
  const Rings r = compute_rings(build_topology(m));
  const auto ring3 = rows_of(r.ring3, 12);
  EXPECT_NE(std::find(ring3[0].begin(), ring3[0].end(), 0), ring3[0].end());
  const auto ring2 = rows_of(r.ring2, 6);
  const auto ring1 = rows_of(r.ring1, 3);
  EXPECT_TRUE(std::any_of(ring2[0].begin(), ring2[0].end(), [&](int32_t g) {
    return std::find(ring1[0].begin(), ring1[0].end(), g) != ring1[0].end();
  }));
}

TEST(Rings, OpenStripPadsWithTheFaceWhereAWalkStops) {
  const Topology t = build_topology(test::open_strip(3));
  const Rings r = compute_rings(t);
  expect_valid_rows(r, 6);
  EXPECT_EQ(r.ring1, (std::vector<int32_t>{0, 3, 1, 0, 1, 1, 2, 5, 3, 2, 3, 0, 4, 4, 5, 4, 5, 2}));
  // Face 0: slot 0 is boundary (0 twice); slot 1 reaches 3, which continues to 2 and stops on
  // its top boundary (3); slot 2 reaches 1, whose two other edges are both boundary.
  EXPECT_EQ(rows_of(r.ring2, 6)[0], (std::vector<int32_t>{0, 0, 2, 3, 1, 1}));
  EXPECT_EQ(rows_of(r.ring3, 12)[0], (std::vector<int32_t>{0, 0, 0, 0, 2, 5, 3, 3, 1, 1, 1, 1}));
  EXPECT_EQ(rows_of(r.ring2, 6)[1], (std::vector<int32_t>{0, 3, 1, 1, 1, 1}));
  EXPECT_EQ(rows_of(r.ring3, 12)[1], (std::vector<int32_t>{0, 0, 2, 3, 1, 1, 1, 1, 1, 1, 1, 1}));
}

TEST(Rings, NonManifoldEdgesStopWalks) {
  const Rings r = compute_rings(build_topology(test::nonmanifold_fan()));
  expect_valid_rows(r, 3);
  // Every edge of the fan is boundary or non-manifold: every walk stops where it starts.
  for (int32_t f = 0; f < 3; ++f) {
    EXPECT_EQ(rows_of(r.ring1, 3)[f], std::vector<int32_t>(3, f));
    EXPECT_EQ(rows_of(r.ring2, 6)[f], std::vector<int32_t>(6, f));
    EXPECT_EQ(rows_of(r.ring3, 12)[f], std::vector<int32_t>(12, f));
  }
}

TEST(Rings, NonBacktrackingIsByEdgeNotByFace) {
  // A two-face pillow: the faces share all three edges. Walks alternate between them.
  TexturedMesh pillow;
  pillow.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  pillow.faces = {0, 1, 2, 0, 2, 1};
  const Rings p = compute_rings(build_topology(pillow));
  EXPECT_EQ(p.ring1, (std::vector<int32_t>{1, 1, 1, 0, 0, 0}));
  EXPECT_EQ(rows_of(p.ring2, 6)[0], std::vector<int32_t>(6, 0));
  EXPECT_EQ(rows_of(p.ring3, 12)[0], std::vector<int32_t>(12, 1));

  // Faces A = 0 and B = 1 share the manifold edges (1,2) and (2,0); edge (0,1) also carries C = 2
  // and is non-manifold. A -> B -> A through the other shared edge is a non-backtracking walk.
  TexturedMesh fins;
  fins.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  fins.faces = {0, 1, 2, 0, 2, 1, 0, 1, 3};
  const Rings f = compute_rings(build_topology(fins));
  expect_valid_rows(f, 3);
  EXPECT_EQ(rows_of(f.ring1, 3)[0], (std::vector<int32_t>{0, 1, 1}));
  EXPECT_EQ(rows_of(f.ring2, 6)[0], (std::vector<int32_t>{0, 0, 0, 1, 0, 1}));
  EXPECT_EQ(rows_of(f.ring3, 12)[0], (std::vector<int32_t>{0, 0, 0, 0, 0, 1, 1, 1, 0, 1, 1, 1}));
}

TEST(Rings, OpenMeshRowsAreValidAndClosedPartsUnchanged) {
  // A level-2 icosphere with one face removed: rows stay full and valid; faces whose 3-ring does
  // not reach the hole keep the closed sphere's rings.
  const TexturedMesh sphere = test::icosphere(2);
  TexturedMesh holed = sphere;
  holed.faces.erase(holed.faces.begin(), holed.faces.begin() + 3);  // drop face 0
  holed.face_materials.pop_back();
  const Topology t = build_topology(holed);
  EXPECT_EQ(t.num_boundary_edges, 3);
  const Rings r = compute_rings(t);
  expect_valid_rows(r, holed.num_faces());
  const Rings full = compute_rings(build_topology(sphere));
  int unchanged = 0;
  for (int32_t f = 0; f < holed.num_faces(); ++f) {
    bool touches_hole = false;
    std::vector<int32_t> shifted(12);
    for (int j = 0; j < 12; ++j) {
      const int32_t g = full.ring3[12 * (f + 1) + j];
      touches_hole = touches_hole || g == 0;
      shifted[j] = g - 1;
    }
    for (int j = 0; j < 3; ++j) touches_hole = touches_hole || full.ring1[3 * (f + 1) + j] == 0;
    for (int j = 0; j < 6; ++j) touches_hole = touches_hole || full.ring2[6 * (f + 1) + j] == 0;
    if (touches_hole) continue;
    ++unchanged;
    EXPECT_EQ(rows_of(r.ring3, 12)[f], shifted) << "face " << f;
  }
  EXPECT_GT(unchanged, 250);
}

TEST(Rings, MatchTheSpotConformanceReference) {
  // The published preprocessing's arrays for the conformance mesh (OBJ vertex order, no welding
  // needed: spot is a closed genus-0 mesh with V = F/2 + 2).
  const std::string obj = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  // The conformance vectors are part of the repository: missing ones fail, never skip.
  const std::string ref = test::reference_inputs() + "/";
  ASSERT_TRUE(test::file_exists(obj)) << obj;
  ASSERT_NE(ref, "/");
  const TexturedMesh m = test::read_obj_geometry(obj);
  ASSERT_EQ(m.num_faces(), 5856);
  const Topology t = build_topology(m);
  EXPECT_TRUE(t.is_closed_manifold());
  EXPECT_EQ(t.weld.vertex_map, iota_ids(m.num_vertices()));
  // neighbors: exactly, slot order included (MeshConvolution depends on it).
  const NpyArray neighbors = read_npy(ref + "neighbors.npy");
  ASSERT_EQ(neighbors.shape, (std::vector<int64_t>{5856, 3}));
  EXPECT_TRUE(neighbors.as_int64() ==
              std::vector<int64_t>(t.edge_neighbors.begin(), t.edge_neighbors.end()));
  // Rings: equal as multisets, row by row.
  const Rings r = compute_rings(t);
  const std::pair<const char*, const std::vector<int32_t>*> rings[] = {
      {"ring_1", &r.ring1}, {"ring_2", &r.ring2}, {"ring_3", &r.ring3}};
  for (const auto& [name, mine] : rings) {
    const NpyArray a = read_npy(ref + name + ".npy");
    ASSERT_EQ(a.shape.size(), 2u) << name;
    const int width = static_cast<int>(a.shape[1]);
    ASSERT_EQ(static_cast<size_t>(a.shape[0] * width), mine->size()) << name;
    const std::vector<int64_t> v = a.as_int64();
    EXPECT_EQ(sorted_rows(rows_of(*mine, width)),
              sorted_rows(rows_of(std::vector<int32_t>(v.begin(), v.end()), width)))
        << name;
  }
}

}  // namespace
}  // namespace texsal
