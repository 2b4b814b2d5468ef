// simplify() (simplify.h): seams and texture mapping kept, minimal meshes, target counts, no
// flipped faces on the shared meshes, saliency weighting, and bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <set>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/simplify/quality.h"
#include "texsal/simplify/simplify.h"

namespace texsal {
namespace {

// n x n quads on [0,1]^2 (z = 0) with a UV seam down x = 0.5: the left half maps to
// uv = (0.5 x, y) (u in [0, 0.25]), the right half to uv = (0.5 + 0.5 x, y) (u in [0.75, 1]).
// Positions are shared across the seam (welded), UVs are not.
TexturedMesh seam_grid(int n) {
  TexturedMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.insert(m.positions.end(),
                         {static_cast<float>(i) / n, static_cast<float>(j) / n, 0.f});
  auto vid = [&](int i, int j) { return j * (n + 1) + i; };
  std::map<std::pair<int, int>, int> uv_ids;  // (vertex, chart) -> uv index
  auto uv = [&](int i, int j, int chart) {
    auto [it, inserted] = uv_ids.emplace(std::make_pair(vid(i, j), chart), m.num_uvs());
    if (inserted) {
      const float x = static_cast<float>(i) / n, y = static_cast<float>(j) / n;
      m.uvs.insert(m.uvs.end(), {chart == 0 ? 0.5f * x : 0.5f + 0.5f * x, y});
    }
    return it->second;
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int chart = 2 * i < n ? 0 : 1;
      const int q[4][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j + 1}};
      static const int kTris[2][3] = {{0, 1, 2}, {0, 2, 3}};
      for (const auto& t : kTris) {
        for (int c = 0; c < 3; ++c) {
          m.faces.push_back(vid(q[t[c]][0], q[t[c]][1]));
          m.face_uvs.push_back(uv(q[t[c]][0], q[t[c]][1], chart));
        }
      }
    }
  Material mat;
  mat.name = "grid";
  m.materials.push_back(mat);
  m.face_materials.assign(m.num_faces(), 0);
  m.source_path = "seam_grid";
  return m;
}

// A unit cube with each side an n x n grid, each side its own UV island (seams on all 12 edges),
// outward normals.
TexturedMesh grid_cube(int n, bool with_uvs) {
  TexturedMesh m;
  for (int side = 0; side < 6; ++side) {
    const int axis = side / 2;
    const bool hi = side % 2 == 1;
    const int base = m.num_vertices();
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        float p[3];
        p[axis] = hi ? 1.f : 0.f;
        p[(axis + 1) % 3] = static_cast<float>(i) / n;
        p[(axis + 2) % 3] = static_cast<float>(j) / n;
        m.positions.insert(m.positions.end(), {p[0], p[1], p[2]});
        m.uvs.insert(m.uvs.end(),
                     {(side + static_cast<float>(i) / n) / 6.f, static_cast<float>(j) / n});
      }
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int a = base + j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
        const int tris[2][3] = {{a, b, c}, {a, c, d}};
        for (const auto& t : tris) {
          // (axis+1, axis+2) is right-handed with axis: counter-clockwise seen from +axis.
          if (hi) {
            m.faces.insert(m.faces.end(), {t[0], t[1], t[2]});
          } else {
            m.faces.insert(m.faces.end(), {t[0], t[2], t[1]});
          }
          if (with_uvs) {
            if (hi) {
              m.face_uvs.insert(m.face_uvs.end(), {t[0], t[1], t[2]});
            } else {
              m.face_uvs.insert(m.face_uvs.end(), {t[0], t[2], t[1]});
            }
          }
        }
      }
  }
  if (!with_uvs) m.uvs.clear();
  m.source_path = "grid_cube";
  return m;
}

double signed_volume(const TexturedMesh& m) {
  double v = 0;
  for (int32_t f = 0; f < m.num_faces(); ++f)
    v += m.position(m.faces[3 * f])
             .cast<double>()
             .dot(m.position(m.faces[3 * f + 1])
                      .cast<double>()
                      .cross(m.position(m.faces[3 * f + 2]).cast<double>())) /
         6.0;
  return v;
}

Eigen::Vector3d face_normal(const TexturedMesh& m, int32_t f) {
  const Eigen::Vector3d a = m.position(m.faces[3 * f]).cast<double>();
  return (m.position(m.faces[3 * f + 1]).cast<double>() - a)
      .cross(m.position(m.faces[3 * f + 2]).cast<double>() - a);
}

TEST(SimplifyTest, SeamGridKeepsItsSeamAndTextureMapping) {
  const TexturedMesh in = seam_grid(16);
  SimplifyOptions opt;
  opt.target_faces = 150;
  const SimplifyResult r = simplify(in, opt);
  const TexturedMesh& out = r.mesh;
  EXPECT_EQ(r.stop_reason, StopReason::kTargetReached) << r.message;
  EXPECT_LE(out.num_faces(), 150);
  EXPECT_GE(out.num_faces(), 148);
  ASSERT_EQ(out.face_uvs.size(), out.faces.size());
  double seam_length = 0;
  for (int32_t f = 0; f < out.num_faces(); ++f) {
    // Every face lies on one side of the seam, and every corner's uv is its chart's map of its
    // position: the texture mapping is exactly the input's.
    const Eigen::Vector2f uv0 = out.corner_uv(f, 0);
    const int chart = uv0.x() < 0.5f ? 0 : 1;
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3f p = out.position(out.faces[3 * f + c]);
      const Eigen::Vector2f uv = out.corner_uv(f, c);
      EXPECT_TRUE(chart == 0 ? p.x() <= 0.5f + 1e-6f : p.x() >= 0.5f - 1e-6f) << f;
      const Eigen::Vector2f want(chart == 0 ? 0.5f * p.x() : 0.5f + 0.5f * p.x(), p.y());
      EXPECT_LT((uv - want).norm(), 1e-5f) << "face " << f << " corner " << c;
      EXPECT_NEAR(p.z(), 0.f, 1e-6f);
    }
    // Left-chart edges on the seam line.
    if (chart == 0) {
      for (int c = 0; c < 3; ++c) {
        const Eigen::Vector3f a = out.position(out.faces[3 * f + c]);
        const Eigen::Vector3f b = out.position(out.faces[3 * f + (c + 1) % 3]);
        if (std::abs(a.x() - 0.5f) < 1e-6f && std::abs(b.x() - 0.5f) < 1e-6f)
          seam_length += std::abs(a.y() - b.y());
      }
    }
  }
  EXPECT_NEAR(seam_length, 1.0, 1e-5);  // the seam still runs the full height
  // Open boundary locked by default: all 64 boundary vertices of the grid are still there.
  std::set<std::pair<int, int>> border;
  for (int32_t v = 0; v < out.num_vertices(); ++v) {
    const Eigen::Vector3f p = out.position(v);
    const int i = static_cast<int>(std::lround(p.x() * 16)),
              j = static_cast<int>(std::lround(p.y() * 16));
    if ((i == 0 || i == 16 || j == 0 || j == 16) && std::abs(p.x() * 16 - i) < 1e-4 &&
        std::abs(p.y() * 16 - j) < 1e-4)
      border.insert({i, j});
  }
  EXPECT_EQ(border.size(), 64u);
  // The area is kept (nothing folded over, nothing cut).
  double area = 0;
  for (int32_t f = 0; f < out.num_faces(); ++f) area += 0.5 * face_normal(out, f).z();
  EXPECT_NEAR(area, 1.0, 1e-5);
}

TEST(SimplifyTest, CubeWithSeamsStaysACubeAtItsMinimum) {
  const TexturedMesh in = grid_cube(4, true);
  SimplifyOptions opt;
  opt.target_faces = 12;
  const SimplifyResult r = simplify(in, opt);
  EXPECT_EQ(r.mesh.num_faces(), 12) << r.message;
  EXPECT_EQ(r.mesh.num_vertices(), 8);
  EXPECT_NEAR(signed_volume(r.mesh), 1.0, 1e-6);
  for (int32_t v = 0; v < r.mesh.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) {
      const float x = r.mesh.positions[3 * v + k];
      EXPECT_TRUE(x == 0.f || x == 1.f) << x;
    }
  // Each side is still its own UV island: 6 sides x 4 corners.
  EXPECT_EQ(r.mesh.num_uvs(), 24);
}

TEST(SimplifyTest, StopReasonSaysWhatIsLockedAndWhy) {
  // Below the cube's minimum: only the 8 seam corners are left, all locked, and every edge left
  // (12 cube edges, 6 face diagonals) joins two of them.
  const TexturedMesh in = grid_cube(4, true);
  SimplifyOptions opt;
  opt.target_faces = 8;
  const SimplifyResult r = simplify(in, opt);
  EXPECT_EQ(r.mesh.num_faces(), 12);
  EXPECT_EQ(r.stop_reason, StopReason::kNoValidCollapse);
  const auto& d = r.stop_detail;
  EXPECT_EQ(d.vertices, 8);
  EXPECT_EQ(d.locked_seam, 8);
  EXPECT_EQ(d.locked_boundary + d.locked_both + d.locked_nonmanifold, 0);
  EXPECT_EQ(d.edges, 18);
  EXPECT_EQ(d.edges_locked, 18);
  EXPECT_EQ(d.edges_constrained + d.edges_invalid, 0);
  EXPECT_NE(r.message.find("stopped at 12 faces (target 8, 50.0 % over)"), std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("8 are locked"), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find("--unlock-boundary"), std::string::npos) << r.message;
  // A reached target leaves the detail empty.
  opt.target_faces = 12;
  EXPECT_EQ(simplify(in, opt).stop_detail.vertices, 0);
}

TEST(SimplifyTest, BackToBackSheetIsSimplifiedAsTwoLayers) {
  // A double-sided sheet: the seam grid plus each face again, reversed (same corners and UVs).
  // Every interior edge has four faces; without the split, all of it would be locked.
  TexturedMesh m = seam_grid(16);
  const int32_t nf = m.num_faces();
  for (int32_t f = 0; f < nf; ++f) {
    for (int k : {0, 2, 1}) {
      m.faces.push_back(m.faces[3 * f + k]);
      m.face_uvs.push_back(m.face_uvs[3 * f + k]);
    }
    m.face_materials.push_back(m.face_materials[f]);
  }
  SimplifyOptions opt;
  opt.target_faces = 2 * nf / 4;
  const SimplifyResult r = simplify(m, opt);
  EXPECT_EQ(r.back_to_back_faces, nf);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_EQ(r.stop_reason, StopReason::kTargetReached) << r.message;
  EXPECT_EQ(r.mesh.num_faces(), opt.target_faces);
  // Both layers are simplified: about half the faces come from each side.
  int32_t back = 0;
  for (int32_t f : r.provenance) back += f >= nf;
  EXPECT_GT(back, r.mesh.num_faces() / 4);
  EXPECT_LT(back, 3 * r.mesh.num_faces() / 4);
  // The sheet stays flat and in place (its rim is a locked boundary of both layers).
  for (int32_t v = 0; v < r.mesh.num_vertices(); ++v)
    EXPECT_NEAR(r.mesh.positions[3 * v + 2], 0.f, 1e-6f);
}

TEST(SimplifyTest, CubeWithoutUvsStaysACubeAtItsMinimum) {
  // No seams to hold the corners: the quadrics alone must keep them (three planes meet there).
  const TexturedMesh in = grid_cube(4, false);
  SimplifyOptions opt;
  opt.target_faces = 12;
  const SimplifyResult r = simplify(in, opt);
  EXPECT_EQ(r.mesh.num_faces(), 12) << r.message;
  EXPECT_EQ(r.mesh.num_vertices(), 8);
  EXPECT_NEAR(signed_volume(r.mesh), 1.0, 1e-5);
  EXPECT_LT(r.max_cost, 1e-12);  // every collapse on the way was free (flat sides, straight edges)
  const Topology t = build_topology(r.mesh);
  EXPECT_TRUE(t.is_closed_manifold());
}

TEST(SimplifyTest, PartsOnThreadsKeepNearlyTheQualityOfOneGlobalOrder) {
  // The first phase cuts the mesh into parts that collapse on their own (cut vertices wait for
  // the last, global phase). On blub at 3,000 faces, against one global greedy order: the same
  // face count, and distances within a few per cent (bench: 1-2 % on geometric means), for a
  // power of two and for 7 parts (uneven median cuts).
  const TexturedMesh in = load_mesh(test::corpus_mesh("keenan-crane/blub/blub_textured.obj"));
  SimplifyOptions opt;
  opt.target_faces = 3000;
  opt.parts = 1;
  const SimplifyResult one = simplify(in, opt);
  EXPECT_EQ(one.part_collapses, 0);
  QualityOptions qo;
  qo.samples = 20000;
  const QualityReport q1 = measure_quality(in, one.mesh, {}, qo);
  for (int parts : {2, 4, 7}) {
    opt.parts = parts;
    const SimplifyResult r = simplify(in, opt);
    ASSERT_EQ(r.mesh.num_faces(), 3000) << parts;
    EXPECT_GT(r.part_collapses, r.collapses * 3 / 4) << parts;  // the reserve is an eighth
    EXPECT_NE(r.mesh.positions, one.mesh.positions) << parts;   // (another order)
    const QualityReport q = measure_quality(in, r.mesh, {}, qo);
    // RMS 0.99-1.00x and colour 0.96-1.00x of one order's; the Hausdorff distance, one worst
    // point, moves with any change of order: 0.91x, 1.00x and 1.29x for 4, 2 and 7 parts.
    EXPECT_LT(q.rms, 1.03 * q1.rms) << parts;
    EXPECT_LT(q.color_rms, 1.03 * q1.color_rms) << parts;
    EXPECT_LT(q.hausdorff, 1.4 * q1.hausdorff) << parts;
    // Nothing tears or folds along the cuts: the output is as closed and manifold as the input.
    const Topology t = build_topology(r.mesh);
    EXPECT_EQ(t.num_boundary_edges, 0) << parts;
    EXPECT_EQ(t.num_nonmanifold_edges, 0) << parts;
  }
}

TEST(SimplifyTest, CostIsAMeanSquaredDistanceSoNoSmallFeatureGoesCheaply) {
  // A collapse's cost is the quadric error over the area it gathered. With the error integrated
  // over area (the cost before), collapses among small faces were nearly free whatever their
  // offset: GlassVaseFlowers at 8,000 faces ended 1.84e-3 diagonals off at worst, against
  // meshoptimizer's 1.05e-3 (bench/simplify_bench.cpp, 20K samples as here).
  const TexturedMesh in =
      load_mesh(test::corpus_mesh("gltf-sample-assets/GlassVaseFlowers/GlassVaseFlowers.glb"));
  SimplifyOptions opt;
  opt.target_faces = 8000;
  const SimplifyResult r = simplify(in, opt);
  ASSERT_EQ(r.mesh.num_faces(), 8000) << r.message;
  QualityOptions qo;
  qo.samples = 20000;
  const QualityReport q = measure_quality(in, r.mesh, {}, qo);
  EXPECT_LT(q.hausdorff, 1.2e-3);  // 0.86e-3 now
  // And the texture colour error below meshoptimizer's 0.0042 (it was 0.0047; 0.0038 now).
  EXPECT_LT(q.color_rms, 0.0042);
}

TEST(SimplifyTest, ValenceThreeVertexInsideATriangleGoes) {
  // A triangle split at an inner point: its corners are locked (open boundary) and the inner
  // vertex has valence 3, so its collapse turns its last face into the whole triangle (no face
  // on those corners exists yet, so it is not a duplicate).
  TexturedMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0.3f, 0.3f, 0};
  m.faces = {0, 1, 3, 1, 2, 3, 2, 0, 3};
  m.source_path = "split_triangle";
  SimplifyOptions opt;
  opt.target_faces = 1;
  const SimplifyResult r = simplify(m, opt);
  ASSERT_EQ(r.mesh.num_faces(), 1) << r.message;
  EXPECT_EQ(r.stop_reason, StopReason::kTargetReached);
  EXPECT_NEAR(face_normal(r.mesh, 0).z(), 1.0, 1e-6);  // the whole triangle, facing +z
}

TEST(SimplifyTest, AStopAtALockedBoundaryNamesTheOptionThatFreesIt) {
  // An open strip: every vertex is on its boundary, so with boundaries locked nothing moves.
  SimplifyOptions opt;
  opt.target_faces = 2;
  const TexturedMesh strip = test::open_strip(6);
  SimplifyResult r = simplify(strip, opt);
  EXPECT_EQ(r.stop_reason, StopReason::kNoValidCollapse);
  EXPECT_GT(r.stop_detail.locked_boundary, 0);
  EXPECT_NE(r.message.find("--unlock-boundary"), std::string::npos) << r.message;
  opt.lock_boundary = false;
  r = simplify(strip, opt);
  EXPECT_LT(r.mesh.num_faces(), strip.num_faces()) << r.message;
  EXPECT_EQ(r.message.find("--unlock-boundary"), std::string::npos) << r.message;
}

TEST(SimplifyTest, TetrahedronKeepsItsFourFaces) {
  // Any collapse of a tetrahedron leaves two faces on the same three vertices: all rejected.
  SimplifyOptions opt;
  opt.target_faces = 2;
  const SimplifyResult r = simplify(test::tetrahedron(), opt);
  EXPECT_EQ(r.mesh.num_faces(), 4);
  EXPECT_EQ(r.stop_reason, StopReason::kNoValidCollapse);
  EXPECT_EQ(r.collapses, 0);
}

TEST(SimplifyTest, SameResultForAnyThreadCount) {
  // Threads fill the queue, classify beside the quadrics and run the first phase's parts; the
  // parts, their rounds and the last phase's order are fixed whatever the thread count.
  const TexturedMesh in = load_mesh(test::corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  const auto box = bounding_box(in);
  Eigen::Vector3d head = 0.5 * (box.first + box.second);
  head.z() = box.second.z();
  std::vector<float> sal(in.num_faces());
  for (int32_t f = 0; f < in.num_faces(); ++f)
    sal[f] = static_cast<float>(
        std::exp(-(in.position(in.faces[3 * f]).cast<double>() - head).squaredNorm()));
  for (bool weighted : {false, true}) {
    SimplifyOptions opt;
    opt.target_faces = 1500;
    if (weighted) opt.saliency = sal;
    opt.threads = 1;
    const SimplifyResult one = simplify(in, opt);
    ASSERT_EQ(one.mesh.num_faces(), 1500);
    // 4,356 faces to go: the first phase runs, and makes most of the collapses.
    EXPECT_GT(one.part_collapses, one.collapses / 2);
    // The output carries the input's images (copied beside the collapses with 2+ threads).
    ASSERT_EQ(one.mesh.images.size(), in.images.size());
    ASSERT_FALSE(in.images.empty());
    EXPECT_EQ(one.mesh.images[0].pixels, in.images[0].pixels);
    for (int threads : {2, 3, 8}) {
      opt.threads = threads;
      const SimplifyResult r = simplify(in, opt);
      EXPECT_EQ(r.mesh.positions, one.mesh.positions) << threads;
      EXPECT_EQ(r.mesh.faces, one.mesh.faces) << threads;
      EXPECT_EQ(r.mesh.uvs, one.mesh.uvs) << threads;
      EXPECT_EQ(r.mesh.face_uvs, one.mesh.face_uvs) << threads;
      EXPECT_EQ(r.provenance, one.provenance) << threads;
      EXPECT_EQ(r.saliency, one.saliency) << threads;
      EXPECT_EQ(r.max_cost, one.max_cost) << threads;
      ASSERT_EQ(r.mesh.images.size(), in.images.size()) << threads;
      EXPECT_EQ(r.mesh.images[0].pixels, in.images[0].pixels) << threads;
      EXPECT_EQ(r.mesh.images[0].encoded, in.images[0].encoded) << threads;
    }
  }
}

// The corpus meshes (tests/data/meshes) of every kind: closed OBJ, GLB with skins and instances,
// OBJ with quads and many materials, tiling UVs, open sheets.
std::vector<std::string> corpus_meshes() {
  return {"keenan-crane/spot/spot_textured.obj",
          "keenan-crane/blub/blub_textured.obj",
          "gltf-sample-assets/Duck/Duck.glb",
          "gltf-sample-assets/CesiumMan/CesiumMan.glb",
          "gltf-sample-assets/Fox/Fox.glb",
          "sweethome3d/dafTruck/dafTruck.obj",
          "sweethome3d/bulldog/bulldog.obj",
          "sweethome3d/boyStanding/boyStanding.obj",
          "sweethome3d/teddyBear/teddyBear.obj",
          "gltf-sample-assets/GlassVaseFlowers/GlassVaseFlowers.glb",
          "derived/ToyCar_32868.glb"};
}

TEST(SimplifyTest, SharedMeshesReachTheTargetWithinOnePercentOrSayWhy) {
  for (const std::string& rel : corpus_meshes()) {
    const TexturedMesh in = load_mesh(test::corpus_mesh(rel));
    SimplifyOptions opt;
    opt.target_ratio = 0.25;
    const SimplifyResult r = simplify(in, opt);
    const double got = r.mesh.num_faces(), want = static_cast<double>(r.target_faces);
    EXPECT_EQ(r.provenance.size(), static_cast<size_t>(r.mesh.num_faces())) << rel;
    if (std::abs(got - want) > 0.01 * want) {
      EXPECT_EQ(r.stop_reason, StopReason::kNoValidCollapse) << rel;
      EXPECT_NE(r.message.find("stopped at"), std::string::npos) << rel << ": " << r.message;
      EXPECT_GT(got, want) << rel;  // it never overshoots
      // Vertices locked on an open boundary: the message names the option that frees them.
      const bool boundary = r.stop_detail.locked_boundary + r.stop_detail.locked_both > 0;
      EXPECT_EQ(r.message.find("--unlock-boundary") != std::string::npos, boundary) << rel;
    } else {
      EXPECT_EQ(r.stop_reason, StopReason::kTargetReached) << rel << ": " << r.message;
    }
  }
  // A closed manifold with one chart seam network reaches the target exactly.
  const SimplifyResult spot = simplify(load_mesh(test::corpus_mesh(corpus_meshes()[0])), [] {
    SimplifyOptions o;
    o.target_faces = 1000;
    return o;
  }());
  EXPECT_EQ(spot.mesh.num_faces(), 1000);
}

TEST(SimplifyTest, NoFlippedOrDegenerateFacesOnSharedMeshes) {
  for (const std::string& rel : corpus_meshes()) {
    const TexturedMesh in = load_mesh(test::corpus_mesh(rel));
    SimplifyOptions opt;
    opt.target_ratio = 0.2;
    const SimplifyResult r = simplify(in, opt);
    const TexturedMesh& out = r.mesh;
    int64_t flipped = 0;
    for (int32_t f = 0; f < out.num_faces(); ++f) {
      // Against the face it came from: a face whose normal turned past 90 degrees is flipped.
      if (face_normal(out, f).dot(face_normal(in, r.provenance[f])) < 0) ++flipped;
    }
    EXPECT_EQ(flipped, 0) << rel;
    EXPECT_LE(count_degenerate_faces(out), count_degenerate_faces(in)) << rel;
    const Topology ti = build_topology(in), to = build_topology(out);
    EXPECT_LE(to.num_nonmanifold_edges, ti.num_nonmanifold_edges) << rel;
    EXPECT_LE(to.num_boundary_edges, ti.num_boundary_edges) << rel;  // boundaries locked
    // Materials are carried by provenance.
    for (int32_t f = 0; f < out.num_faces(); ++f) {
      if (!in.face_materials.empty()) {
        ASSERT_EQ(out.face_materials[f], in.face_materials[r.provenance[f]]) << rel;
      }
    }
  }
}

// A smooth saliency blob: exp(-d^2 / (2 sigma^2)) of the distance of each face centre to a point.
std::vector<float> blob(const TexturedMesh& m, const Eigen::Vector3d& c, double sigma) {
  std::vector<float> s(m.num_faces());
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d x = (m.position(m.faces[3 * f]) + m.position(m.faces[3 * f + 1]) +
                               m.position(m.faces[3 * f + 2]))
                                  .cast<double>() /
                              3.0;
    s[f] = static_cast<float>(std::exp(-(x - c).squaredNorm() / (2 * sigma * sigma)));
  }
  return s;
}

TEST(SimplifySaliency, WeightingLowersTheErrorWhereSaliencyIsHigh) {
  const TexturedMesh in = load_mesh(test::corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  const auto box = bounding_box(in);
  const double diag = (box.second - box.first).norm();
  // Around the head (spot's +z extreme).
  Eigen::Vector3d head = 0.5 * (box.first + box.second);
  head.z() = box.second.z();
  const std::vector<float> sal = blob(in, head, 0.15 * diag);
  SimplifyOptions plain;
  plain.target_faces = 1000;
  SimplifyOptions weighted = plain;
  weighted.saliency = sal;
  const SimplifyResult a = simplify(in, plain), b = simplify(in, weighted);
  ASSERT_EQ(a.mesh.num_faces(), 1000);
  ASSERT_EQ(b.mesh.num_faces(), 1000);
  const QualityReport qa = measure_quality(in, a.mesh, sal), qb = measure_quality(in, b.mesh, sal);
  EXPECT_LT(qb.weighted_rms, 0.8 * qa.weighted_rms)
      << "weighted " << qb.weighted_rms << " plain " << qa.weighted_rms;
  EXPECT_LT(qb.hausdorff, 2.0 * qa.hausdorff);
  // Saliency is carried: one value per output face, high near the head.
  ASSERT_EQ(b.saliency.size(), 1000u);
  float smax = 0;
  for (float s : b.saliency) smax = std::max(smax, s);
  EXPECT_GT(smax, 0.8f);
  EXPECT_TRUE(a.saliency.empty());
}

TEST(SimplifySaliency, HausdorffGuardBoundsTheUnweightedCostByThePlainRun) {
  const TexturedMesh in = load_mesh(test::corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  const auto box = bounding_box(in);
  Eigen::Vector3d head = 0.5 * (box.first + box.second);
  head.z() = box.second.z();
  SimplifyOptions plain;
  plain.target_faces = 1000;
  SimplifyOptions guarded = plain;
  guarded.saliency = blob(in, head, 0.15 * (box.second - box.first).norm());
  guarded.strength = 96;
  guarded.hausdorff_guard = 1.69;
  SimplifyOptions unguarded = guarded;
  unguarded.hausdorff_guard = 0.0;
  const SimplifyResult a = simplify(in, plain), b = simplify(in, guarded),
                       c = simplify(in, unguarded);
  EXPECT_NEAR(b.guard_cap, 1.69 * a.max_cost, 1e-12 * a.max_cost);
  EXPECT_EQ(c.guard_cap, 0.0);
  ASSERT_EQ(b.mesh.num_faces(), 1000);
  const QualityReport qa = measure_quality(in, a.mesh, guarded.saliency),
                      qb = measure_quality(in, b.mesh, guarded.saliency),
                      qc = measure_quality(in, c.mesh, guarded.saliency);
  // The guard gives back some of the weighting's gain for a smaller worst-case error.
  EXPECT_LT(qb.weighted_rms, qa.weighted_rms);
  EXPECT_LE(qb.hausdorff, qc.hausdorff);
  guarded.hausdorff_guard = -1;
  EXPECT_THROW(simplify(in, guarded), InvalidInputError);
}

TEST(SimplifyBadInput, TargetLargerThanInput) {
  SimplifyOptions opt;
  opt.target_faces = 13;
  try {
    simplify(test::cube(), opt);
    FAIL() << "no throw";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("13 faces is more than the mesh's 12"), std::string::npos)
        << e.what();
  }
  opt.target_faces = 12;  // equal: nothing to do, the mesh comes back whole
  const SimplifyResult r = simplify(test::cube(), opt);
  EXPECT_EQ(r.stop_reason, StopReason::kNothingToDo);
  EXPECT_EQ(r.mesh.num_faces(), 12);
}

TEST(SimplifyBadInput, EmptyMeshAndBadRatio) {
  TexturedMesh empty;
  empty.source_path = "empty.obj";
  try {
    simplify(empty, {});
    FAIL() << "no throw";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.obj: the mesh has no faces"), std::string::npos);
  }
  SimplifyOptions opt;
  opt.target_ratio = 1.5;
  EXPECT_THROW(simplify(test::cube(), opt), InvalidInputError);
  opt.target_ratio = 0.5;
  opt.parts = 0;
  try {
    simplify(test::cube(), opt);
    FAIL() << "no throw";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("0 parts is outside 1 to 64"), std::string::npos);
  }
}

TEST(SimplifyBadInput, SaliencyOfTheWrongLength) {
  SimplifyOptions opt;
  opt.target_faces = 6;
  opt.saliency.assign(11, 1.f);
  try {
    simplify(test::cube(), opt);
    FAIL() << "no throw";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("11 values but the mesh has 12 faces"), std::string::npos)
        << e.what();
  }
}

TEST(SimplifyBadInput, NonManifoldInputIsSimplifiedWhereItCanBeAndReported) {
  // A 16x16 seam grid plus a fin: a third triangle on one interior edge makes it non-manifold.
  TexturedMesh m = seam_grid(16);
  const int32_t a = 3 * 17 + 3, b = 3 * 17 + 4;  // an interior edge on row 3
  const int32_t apex = m.num_vertices();
  m.positions.insert(m.positions.end(), {0.2f, 0.2f, 0.3f});
  m.faces.insert(m.faces.end(), {a, b, apex});
  m.face_uvs.insert(m.face_uvs.end(), {kNone, kNone, kNone});
  m.face_materials.push_back(0);
  SimplifyOptions opt;
  opt.target_faces = 150;
  const SimplifyResult r = simplify(m, opt);
  EXPECT_GE(r.nonmanifold_edges, 1);
  EXPECT_LT(r.mesh.num_faces(), 200);  // the rest was simplified
  // The fin and its non-manifold edge survive untouched.
  const Topology t = build_topology(r.mesh);
  EXPECT_EQ(t.num_nonmanifold_edges, 1);
  bool apex_kept = false;
  for (int32_t v = 0; v < r.mesh.num_vertices(); ++v)
    apex_kept |= (r.mesh.position(v) - Eigen::Vector3f(0.2f, 0.2f, 0.3f)).norm() < 1e-6f;
  EXPECT_TRUE(apex_kept);
}

}  // namespace
}  // namespace texsal
