// Test helpers: tiny procedural meshes (pmp tests/helpers.h style), the test corpus (tests/data),
// temporary folders, and running the texsal binary.
#pragma once

#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal::test {

/// The test corpus, tests/data of the source tree: real meshes by outside artists under meshes/,
/// the published network's conformance vectors under reference/, every file listed with its
/// source and license in tests/data/MANIFEST.txt. Nothing outside the repository is read.
std::string corpus_dir();
/// corpus_dir() + "/meshes/" + rel.
std::string corpus_mesh(const std::string& rel);
/// corpus_dir() + "/reference/spot/" + rel: the conformance vectors of Spot (weights.pt,
/// expected_saliency.csv, info.json).
std::string reference_file(const std::string& rel);
/// A folder holding the reference network inputs of Spot as plain .npy files (centers, normals,
/// corners, neighbors, ring_1..3, uv_grid, texture), decompressed once per test process from the
/// corpus's .npy.gz files. Fails the calling test (and returns "") if one is missing or broken.
std::string reference_inputs();
/// Decompresses a .gz file of the corpus to `out` (or to a fresh temp file named as the file
/// without ".gz"); returns the path. Fails the calling test (and returns "") if the file is
/// missing or not a complete gzip stream.
std::string gunzip_to(const std::string& gz, const std::string& out);
std::string gunzip_to_temp(const std::string& gz);
/// The published network's conformance contract, as README.md and docs/reference-network.md state
/// it: texsal's outputs equal the reference outputs within this max abs difference.
inline constexpr double kConformanceTolerance = 1e-3;
/// A mesh row of tests/data/MANIFEST.txt: its path under meshes/ and its triangle count.
/// glTF rows give the per-mesh count in the triangle column and the count with instances expanded
/// as "inst_tris=N" in the details; `faces` is the expanded one (texsal expands instances).
struct ManifestMesh {
  std::string path;
  long faces = 0;
};
/// Every .obj / .gltf / .glb row of MANIFEST.txt, in file order.
std::vector<ManifestMesh> manifest_meshes();
/// A fresh empty folder under the build tree's temp area, unique per call.
std::string temp_dir(const std::string& tag);
/// Writes text to a file (creating folders); returns the path.
std::string write_text(const std::string& path, const std::string& text);

/// Regular tetrahedron (closed 2-manifold, 4 faces), outward normals, no UVs.
TexturedMesh tetrahedron();
/// Unit cube of 12 triangles, closed, outward normals, per-face-corner UVs on a 2x... atlas with
/// seams (24 distinct UVs), one material without image.
TexturedMesh cube();
/// Open strip of 2*n triangles in the z = 0 plane (n quads), UVs = xy / n.
TexturedMesh open_strip(int n);
/// Two triangles sharing an edge in position but with different UVs on it (a UV seam), and
/// positions duplicated as a glTF exporter would write them (6 vertices).
TexturedMesh seam_strip();
/// Three triangles sharing one edge (a non-manifold fan).
TexturedMesh nonmanifold_fan();
/// UV sphere-like closed mesh: icosphere subdivided `level` times (20 * 4^level faces), radius r.
TexturedMesh icosphere(int level, double radius = 1.0);
/// A w x h RGB image filled by f(x, y) -> {r,g,b}.
Image make_image(int w, int h, unsigned (*rgb)(int x, int y));

/// Runs "<texsal binary> args" through the shell; returns the exit code, captures stdout and
/// stderr.
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
RunResult run_texsal(const std::string& args);

std::string read_text(const std::string& path);
bool file_exists(const std::string& path);
/// Lists file names in a folder (not recursive), sorted.
std::vector<std::string> list_dir(const std::string& dir);

}  // namespace texsal::test
