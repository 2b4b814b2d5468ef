// read_dataset on generated datasets in the published layout: walking, conditions, target
// condition, split files (the published absolute foreign paths, relative paths, sections) and
// errors.
#include "texsal/saliency/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

/// Writes ROOT/MeshFile/<condition>/<folder>/<name>.obj (a tetrahedron).
std::string add_mesh(const std::string& root, const std::string& condition,
                     const std::string& folder, const std::string& name) {
  const std::string dir = root + "/MeshFile/" + condition + "/" + folder;
  fs::create_directories(dir);
  const std::string path = dir + "/" + name + ".obj";
  save_mesh(test::tetrahedron(), path);
  return path;
}

void add_csv(const std::string& root, const std::string& sub, const std::string& name) {
  test::write_text(root + "/" + sub + "/" + name + ".csv", "0.1\n0.2\n0.3\n0.4\n");
}

std::vector<std::string> names(const std::vector<DatasetItem>& items) {
  std::vector<std::string> v;
  for (const DatasetItem& i : items) v.push_back(i.name);
  return v;
}

/// Five meshes under rgb_texture (folder names differ from stems for one), maps for four of them
/// under SaliencyMap/rgb_texture and all five under SaliencyMap/non_texture, fixations for two.
std::string make_root(const std::string& tag) {
  const std::string root = test::temp_dir(tag) + "/ColorMesh";
  add_mesh(root, "rgb_texture", "Pear", "Pear");
  add_mesh(root, "rgb_texture", "Apple", "Apple");
  add_mesh(root, "rgb_texture", "radio", "modern_tabletop_radio_v1_NEW");
  add_mesh(root, "rgb_texture", "Duck", "Rubber_Duck");
  add_mesh(root, "rgb_texture", "Zebra", "Zebra");
  for (const char* n : {"Pear", "Apple", "modern_tabletop_radio_v1_NEW", "Rubber_Duck"})
    add_csv(root, "SaliencyMap/rgb_texture", n);
  for (const char* n : {"Pear", "Apple", "modern_tabletop_radio_v1_NEW", "Rubber_Duck", "Zebra"})
    add_csv(root, "SaliencyMap/non_texture", n);
  add_csv(root, "FixationMap", "Apple");
  add_csv(root, "FixationMap", "Zebra");
  return root;
}

std::string error_of(const std::string& root, const DatasetOptions& o) {
  try {
    read_dataset(root, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Dataset, WalkSortsByPathAndSplitsByFraction) {
  const std::string root = make_root("ds-walk");
  const Dataset d = read_dataset(root);
  EXPECT_EQ(d.root, root);
  // Sorted by path: folders Apple, Duck, Pear, Zebra, radio (byte order: upper case first).
  EXPECT_EQ(names(d.train), (std::vector<std::string>{"Apple", "Rubber_Duck", "Pear", "Zebra"}));
  EXPECT_EQ(names(d.test), (std::vector<std::string>{"modern_tabletop_radio_v1_NEW"}));
  EXPECT_TRUE(d.validation.empty());
  const DatasetItem& apple = d.train[0];
  EXPECT_EQ(apple.condition, "rgb_texture");
  EXPECT_EQ(apple.mesh_path, root + "/MeshFile/rgb_texture/Apple/Apple.obj");
  EXPECT_EQ(apple.saliency_csv, root + "/SaliencyMap/rgb_texture/Apple.csv");
  EXPECT_EQ(apple.fixation_csv, root + "/FixationMap/Apple.csv");
  EXPECT_EQ(d.train[1].fixation_csv, "");  // no FixationMap/Rubber_Duck.csv
  // The radio's name is its stem, not its folder.
  EXPECT_EQ(d.test[0].mesh_path,
            root + "/MeshFile/rgb_texture/radio/modern_tabletop_radio_v1_NEW.obj");
  EXPECT_TRUE(missing_files(apple).empty());
  // Zebra has no rgb_texture map: listed, not an error here.
  const DatasetItem& zebra = d.train[3];
  EXPECT_EQ(missing_files(zebra), (std::vector<std::string>{zebra.saliency_csv}));
  try {
    require_files(zebra);
    FAIL() << "expected IOError";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("SaliencyMap/rgb_texture/Zebra.csv: missing ground truth"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(all_items(d).size(), 5u);
}

TEST(Dataset, TargetConditionSelectsTheSaliencyFolder) {
  const std::string root = make_root("ds-target");
  DatasetOptions o;
  o.target_condition = "non_texture";  // what the published training code reads
  const Dataset d = read_dataset(root, o);
  for (const DatasetItem& i : all_items(d)) {
    EXPECT_EQ(i.condition, "rgb_texture");
    EXPECT_EQ(i.saliency_csv, root + "/SaliencyMap/non_texture/" + i.name + ".csv");
    EXPECT_TRUE(missing_files(i).empty()) << i.name;
  }
}

TEST(Dataset, TrainFractionRoundsAndBounds) {
  const std::string root = make_root("ds-frac");
  DatasetOptions o;
  o.train_fraction = 0.5;  // 2.5 -> 3 (round half away from zero)
  EXPECT_EQ(read_dataset(root, o).train.size(), 3u);
  o.train_fraction = 0.0;
  EXPECT_EQ(read_dataset(root, o).test.size(), 5u);
  o.train_fraction = 1.0;
  EXPECT_EQ(read_dataset(root, o).train.size(), 5u);
  o.train_fraction = 1.5;
  EXPECT_THROW(read_dataset(root, o), InvalidInputError);
}

TEST(Dataset, ConditionsAreFoldersAndCanBeChosen) {
  const std::string root = make_root("ds-cond");
  add_mesh(root, "vertex_color", "Cup", "Cup");
  EXPECT_EQ(dataset_conditions(root), (std::vector<std::string>{"rgb_texture", "vertex_color"}));
  DatasetOptions o;
  o.condition = "vertex_color";
  o.train_fraction = 1.0;
  const Dataset d = read_dataset(root, o);
  ASSERT_EQ(d.train.size(), 1u);
  EXPECT_EQ(d.train[0].condition, "vertex_color");
  EXPECT_EQ(d.train[0].saliency_csv, root + "/SaliencyMap/vertex_color/Cup.csv");
  // All conditions: six meshes, rgb_texture first.
  EXPECT_EQ(all_items(read_dataset(root)).size(), 6u);
  o.condition = "nope";
  const std::string e = error_of(root, o);
  EXPECT_NE(e.find("MeshFile/nope: no such condition folder"), std::string::npos) << e;
}

TEST(Dataset, GltfAndGlbAreMeshesToo) {
  const std::string root = test::temp_dir("ds-gltf") + "/R";
  fs::create_directories(root + "/MeshFile/c/a");
  save_mesh(test::cube(), root + "/MeshFile/c/a/Box.glb");
  add_mesh(root, "c", "b", "Tet");
  const Dataset d = read_dataset(root);
  EXPECT_EQ(names(all_items(d)), (std::vector<std::string>{"Box", "Tet"}));
}

TEST(Dataset, LayoutErrors) {
  const std::string dir = test::temp_dir("ds-err");
  std::string e = error_of(dir, {});
  EXPECT_NE(e.find(dir + ": no MeshFile/ folder"), std::string::npos) << e;
  EXPECT_THROW(read_dataset(dir), IOError);
  fs::create_directories(dir + "/MeshFile/c");
  e = error_of(dir, {});
  EXPECT_NE(e.find("no .obj / .gltf / .glb meshes under MeshFile/"), std::string::npos) << e;
  // Two meshes with one stem: names must be unique.
  add_mesh(dir, "c", "x", "Same");
  add_mesh(dir, "c", "y", "Same");
  e = error_of(dir, {});
  EXPECT_NE(e.find("x/Same.obj and "), std::string::npos) << e;
  EXPECT_NE(e.find("two meshes named 'Same'"), std::string::npos) << e;
}

TEST(Dataset, PublishedSplitFileWithForeignAbsolutePaths) {
  const std::string root = make_root("ds-split");
  // The published list's paths are from another machine; file order, not sorted order, counts.
  const std::string split = test::write_text(
      root + "/../paths_dataset_tex.txt",
      "# comment\n"
      "/home/kaiwei/Dataset/ColorMesh/MeshFile/rgb_texture/radio/"
      "modern_tabletop_radio_v1_NEW.obj\n"
      "\n"
      "/home/kaiwei/Dataset/ColorMesh/MeshFile/rgb_texture/Zebra/Zebra.obj\r\n"
      "   /home/kaiwei/Dataset/ColorMesh/MeshFile/rgb_texture/Apple/Apple.obj  \n"
      "C:\\data\\ColorMesh\\MeshFile\\rgb_texture\\Pear\\Pear.obj\n"  // Windows style
      "/home/kaiwei/Dataset/ColorMesh/MeshFile/rgb_texture/Duck/Rubber_Duck.obj\n");
  DatasetOptions o;
  o.split_file = split;
  o.target_condition = "non_texture";
  const Dataset d = read_dataset(root, o);
  EXPECT_EQ(names(d.train),
            (std::vector<std::string>{"modern_tabletop_radio_v1_NEW", "Zebra", "Apple", "Pear"}));
  EXPECT_EQ(names(d.test), (std::vector<std::string>{"Rubber_Duck"}));
  EXPECT_EQ(d.train[2].mesh_path, root + "/MeshFile/rgb_texture/Apple/Apple.obj");
  EXPECT_EQ(d.train[2].condition, "rgb_texture");
  EXPECT_EQ(d.train[2].saliency_csv, root + "/SaliencyMap/non_texture/Apple.csv");
  EXPECT_EQ(d.train[1].fixation_csv, root + "/FixationMap/Zebra.csv");
  EXPECT_EQ(d.train[3].mesh_path, root + "/MeshFile/rgb_texture/Pear/Pear.obj");
  // The condition filter must agree with the list.
  o.condition = "vertex_color";
  fs::create_directories(root + "/MeshFile/vertex_color");
  const std::string e = error_of(root, o);
  EXPECT_NE(e.find(split + ":2: "), std::string::npos) << e;
  EXPECT_NE(e.find("is in condition 'rgb_texture', not the chosen condition 'vertex_color'"),
            std::string::npos)
      << e;
}

TEST(Dataset, SplitFilePathsAsGivenAndRelativeToTheList) {
  const std::string root = make_root("ds-split-rel");
  const std::string apple = root + "/MeshFile/rgb_texture/Apple/Apple.obj";
  // An existing absolute path as given; "MeshFile/..." relative (resolved under ROOT); relative
  // to the list's folder.
  const std::string split = test::write_text(root + "/MeshFile/rgb_texture/split.txt",
                                             apple + "\n" +
                                                 "MeshFile/rgb_texture/Pear/Pear.obj\n"
                                                 "Zebra/Zebra.obj\n");
  DatasetOptions o;
  o.split_file = split;
  o.train_fraction = 1.0;
  const Dataset d = read_dataset(root, o);
  ASSERT_EQ(d.train.size(), 3u);
  EXPECT_EQ(d.train[0].mesh_path, apple);
  EXPECT_EQ(d.train[1].mesh_path, root + "/MeshFile/rgb_texture/Pear/Pear.obj");
  EXPECT_EQ(d.train[2].mesh_path, root + "/MeshFile/rgb_texture/Zebra/Zebra.obj");
  EXPECT_EQ(d.train[2].condition, "rgb_texture");
  EXPECT_EQ(d.train[2].saliency_csv, root + "/SaliencyMap/rgb_texture/Zebra.csv");
}

TEST(Dataset, SplitFileSectionsDecide) {
  const std::string root = make_root("ds-sections");
  const std::string p = "/elsewhere/MeshFile/rgb_texture/";
  const std::string split =
      test::write_text(root + "/split.txt",
                       "[test]\n" + p + "Apple/Apple.obj\n" + "[train]\n" + p + "Pear/Pear.obj\n" +
                           p + "Zebra/Zebra.obj\n" + "[val]\n" + p + "Duck/Rubber_Duck.obj\n" +
                           "[test]\n" + p + "radio/modern_tabletop_radio_v1_NEW.obj\n");
  DatasetOptions o;
  o.split_file = split;
  o.train_fraction = 0.0;  // ignored with sections
  const Dataset d = read_dataset(root, o);
  EXPECT_EQ(names(d.train), (std::vector<std::string>{"Pear", "Zebra"}));
  EXPECT_EQ(names(d.validation), (std::vector<std::string>{"Rubber_Duck"}));
  EXPECT_EQ(names(d.test), (std::vector<std::string>{"Apple", "modern_tabletop_radio_v1_NEW"}));
  EXPECT_EQ(names(all_items(d)), (std::vector<std::string>{"Pear", "Zebra", "Rubber_Duck", "Apple",
                                                           "modern_tabletop_radio_v1_NEW"}));
}

TEST(Dataset, SplitFileErrorsNameFileAndLine) {
  const std::string root = make_root("ds-split-err");
  const std::string p = "/home/kaiwei/Dataset/ColorMesh/MeshFile/rgb_texture/";
  DatasetOptions o;
  auto err = [&](const std::string& text) {
    o.split_file = test::write_text(root + "/split.txt", text);
    return error_of(root, o);
  };
  std::string e = err(p + "Apple/Apple.obj\n# x\n" + p + "Kiwi/Kiwi.obj\n");
  EXPECT_NE(e.find(root + "/split.txt:3: " + p + "Kiwi/Kiwi.obj: no such mesh (tried "),
            std::string::npos)
      << e;
  EXPECT_NE(e.find(root + "/MeshFile/rgb_texture/Kiwi/Kiwi.obj"), std::string::npos) << e;
  e = err(p + "Apple/Apple.obj\n[train]\n" + p + "Pear/Pear.obj\n");
  EXPECT_NE(e.find("split.txt:1: a path before the first section"), std::string::npos) << e;
  e = err("[training]\n" + p + "Pear/Pear.obj\n");
  EXPECT_NE(e.find("split.txt:1: unknown section '[training]'"), std::string::npos) << e;
  e = err(p + "Apple/Apple.obj\n" + p + "Pear/Pear.obj\n" + p + "Apple/Apple.obj\n");
  EXPECT_NE(e.find("split.txt:3: a second mesh named 'Apple' (the first is on line 1)"),
            std::string::npos)
      << e;
  e = err("# only a comment\n\n");
  EXPECT_NE(e.find("split.txt: no mesh paths"), std::string::npos) << e;
  o.split_file = root + "/no_such_split.txt";
  EXPECT_THROW(read_dataset(root, o), IOError);
  // A mesh outside MeshFile/<condition>/ with no condition to fall back on.
  const std::string loose = root + "/Loose.obj";
  save_mesh(test::tetrahedron(), loose);
  e = err(loose + "\n");
  EXPECT_NE(e.find("split.txt:1: " + loose + " is not under ROOT/MeshFile/<condition>/"),
            std::string::npos)
      << e;
  // ... which a target condition resolves.
  o.target_condition = "non_texture";
  o.split_file = test::write_text(root + "/split.txt", loose + "\n");
  o.train_fraction = 1.0;
  const Dataset d = read_dataset(root, o);
  ASSERT_EQ(d.train.size(), 1u);
  EXPECT_EQ(d.train[0].condition, "");
  EXPECT_EQ(d.train[0].saliency_csv, root + "/SaliencyMap/non_texture/Loose.csv");
}

}  // namespace
}  // namespace texsal
