// Extra meshes for the weld, topology, ring, geometry and curvature suites (tests/support has the
// shared ones): procedural builders, each documenting the counts a test may rely on, and a
// positions-and-faces OBJ reader independent of obj_io. Header-only.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal::test {

inline void push_vertex(TexturedMesh& m, double x, double y, double z) {
  m.positions.insert(m.positions.end(),
                     {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
}

inline void push_face(TexturedMesh& m, int a, int b, int c) {
  m.faces.insert(m.faces.end(), {a, b, c});
}

/// Torus with major radius R about +z, minor radius r: n x m vertex grid (n around z, m around the
/// tube), each quad split along the same diagonal, so every vertex has valence 6 (regular).
/// 2nm faces, outward orientation, closed, genus 1.
inline TexturedMesh torus(int n, int m, double R = 3.0, double r = 1.0) {
  TexturedMesh t;
  const double kTwoPi = 6.283185307179586;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const double u = kTwoPi * i / n, v = kTwoPi * j / m;
      push_vertex(t, (R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                  r * std::sin(v));
    }
  }
  auto id = [&](int i, int j) { return ((i + n) % n) * m + (j + m) % m; };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      push_face(t, a, b, c);
      push_face(t, a, c, d);
    }
  }
  t.face_materials.assign(t.faces.size() / 3, kNone);
  t.source_path = "torus";
  return t;
}

/// Flat n x n grid of unit squares in z = 0 ((n+1)^2 vertices, 2 n^2 faces, normals +z), quads
/// split along alternating diagonals so interior vertices have valence 4 or 8 (not all regular).
inline TexturedMesh plane_grid(int n) {
  TexturedMesh g;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) push_vertex(g, i, j, 0);
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 2 == 0) {
        push_face(g, a, b, c);
        push_face(g, a, c, d);
      } else {
        push_face(g, a, b, d);
        push_face(g, b, c, d);
      }
    }
  }
  g.face_materials.assign(g.faces.size() / 3, kNone);
  g.source_path = "plane_grid";
  return g;
}

/// Splits face f 1-to-3 at its centroid, moved by `lift` along the face normal: the new vertex
/// (appended last) has valence 3. Face f becomes the first of the three, the other two go last.
inline TexturedMesh split_face(const TexturedMesh& in, int f, double lift) {
  TexturedMesh m = in;
  const int a = m.faces[3 * f], b = m.faces[3 * f + 1], c = m.faces[3 * f + 2];
  const Eigen::Vector3d pa = m.position(a).cast<double>(), pb = m.position(b).cast<double>(),
                        pc = m.position(c).cast<double>();
  const Eigen::Vector3d n = (pb - pa).cross(pc - pa).normalized();
  const Eigen::Vector3d p = (pa + pb + pc) / 3.0 + lift * n;
  const int v = m.num_vertices();
  push_vertex(m, p.x(), p.y(), p.z());
  m.faces[3 * f + 2] = v;  // (a, b, v)
  push_face(m, b, c, v);
  push_face(m, c, a, v);
  m.face_materials.assign(m.faces.size() / 3, kNone);
  return m;
}

/// The `v` and `f` lines of an OBJ (polygons fan-triangulated (v0, vi, vi+1), 1-based and
/// negative indices), nothing else: what pytorch3d's verts / verts_idx hold. Returns an empty mesh
/// if the file cannot be read.
inline TexturedMesh read_obj_geometry(const std::string& path) {
  TexturedMesh m;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      double x = 0, y = 0, z = 0;
      ls >> x >> y >> z;
      push_vertex(m, x, y, z);
    } else if (tag == "f") {
      std::vector<int> ids;
      std::string corner;
      while (ls >> corner) {
        const int i = std::stoi(corner.substr(0, corner.find('/')));
        ids.push_back(i > 0 ? i - 1 : m.num_vertices() + i);
      }
      for (size_t k = 1; k + 1 < ids.size(); ++k) push_face(m, ids[0], ids[k], ids[k + 1]);
    }
  }
  m.face_materials.assign(m.faces.size() / 3, kNone);
  m.source_path = path;
  return m;
}

}  // namespace texsal::test
