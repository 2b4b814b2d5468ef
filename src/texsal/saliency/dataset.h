// The published dataset layout (docs/formats.md "Dataset", docs/reference-network.md section 6),
// read as is:
//
//   ROOT/MeshFile/<condition>/<folder>/<name>.obj   (+ .mtl + image; .gltf / .glb also accepted)
//   ROOT/SaliencyMap/<target condition>/<name>.csv  (#F lines, face_values.h)
//   ROOT/FixationMap/<name>.csv                     (optional)
//
// and a split: either a split file (the published paths_dataset_tex.txt, a list of OBJ paths) or
// every mesh found, sorted by path. <name> is the mesh file's stem, not its folder's name.
//
// read_dataset only finds files: it never loads a mesh or a CSV, and a missing CSV is not an error
// there (a trainer checks each item with missing_files / require_files and may skip bad ones).
#pragma once

#include <string>
#include <vector>

namespace texsal {

struct DatasetItem {
  std::string name;          ///< mesh file stem ("Apple"); unique within a Dataset
  std::string condition;     ///< the MeshFile/<condition> folder ("" if the mesh is not under one)
  std::string mesh_path;     ///< resolved existing path of the OBJ (or glTF / GLB)
  std::string saliency_csv;  ///< ROOT/SaliencyMap/<target condition>/<name>.csv (may not exist)
  std::string fixation_csv;  ///< ROOT/FixationMap/<name>.csv, "" if that file does not exist
};

struct DatasetOptions {
  /// Only meshes under MeshFile/<condition>/; "" = every condition folder under MeshFile/.
  /// With a split file, a listed mesh of another condition is an error (the split is not
  /// silently changed).
  std::string condition;
  /// The SaliencyMap/<folder> the targets come from; "" = the mesh's own condition. The published
  /// training code reads meshes from rgb_texture and targets from non_texture: set it to choose.
  std::string target_condition;
  /// "" = every mesh found under MeshFile/ (recursively; .obj, .gltf, .glb), sorted by path, the
  /// first train_fraction of them train and the rest test. Otherwise a list of mesh paths, one a
  /// line (see read_dataset).
  std::string split_file;
  /// Fraction of the list that is train when there are no sections: the first
  /// round(n * train_fraction) items (80 of the published 100). In [0, 1].
  double train_fraction = 0.8;
};

struct Dataset {
  std::string root;
  /// In list order (split file order, or sorted by path).
  std::vector<DatasetItem> train, test;
  /// Only from a `[val]` / `[validation]` section of a split file; empty otherwise (the caller
  /// carves a validation set out of train if it wants one, never out of test).
  std::vector<DatasetItem> validation;
};

/// Finds the dataset's items. Split file lines (blank lines and lines starting with '#' skipped,
/// surrounding whitespace and a trailing '\r' ignored) are mesh paths, resolved in this order:
///   1. as given, if that file exists;
///   2. the part after the last "MeshFile/" of the line, under ROOT/MeshFile/ (the published
///      list's absolute paths from another machine, /home/kaiwei/Dataset/ColorMesh/MeshFile/...);
///   3. relative to the split file's folder;
/// else InvalidInputError "<split file>:<line>: <path>: no such mesh (tried ...); fix the line".
/// A mesh's condition is the folder under ROOT/MeshFile/ it resolved into, else the one after
/// "MeshFile/" in the line, else options.condition. Without section lines the first
/// round(n * train_fraction) lines are train; with `[train]` / `[test]` (and optionally `[val]`)
/// section lines the sections decide, and a path before the first section is an error.
/// Errors: IOError (no ROOT/MeshFile/, unreadable split file, no such condition folder),
/// InvalidInputError (no meshes, two meshes with the same name, a bad line or section,
/// train_fraction outside [0, 1], an item's condition or target condition unknown).
/// O(files under MeshFile/) without a split file; O(lines) file-system checks with one.
Dataset read_dataset(const std::string& root, const DatasetOptions& options = {});

/// The condition folders under ROOT/MeshFile/, sorted. IOError if ROOT/MeshFile/ is missing.
std::vector<std::string> dataset_conditions(const std::string& root);

/// train, then validation, then test.
std::vector<DatasetItem> all_items(const Dataset& dataset);

/// The item's required files that do not exist: mesh_path and saliency_csv (in that order);
/// empty when the item is usable. The fixation CSV is optional and never listed.
std::vector<std::string> missing_files(const DatasetItem& item);

/// Throws IOError for the first missing file, e.g.
/// "ROOT/SaliencyMap/non_texture/Apple.csv: missing ground truth for ROOT/MeshFile/.../Apple.obj;
/// every mesh needs SaliencyMap/<condition>/<name>.csv (or choose another --target-condition)".
void require_files(const DatasetItem& item);

}  // namespace texsal
