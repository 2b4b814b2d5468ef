// The test corpus (tests/data) stands alone: every file in it has a MANIFEST.txt row with its size,
// sha256 prefix, source and license; every row names a file that is there; every asset is credited
// in THIRD_PARTY.md; and the corpus stays small enough to clone (about 50 MB, plus about 12 MB
// of comparison-model vectors).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_helpers.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

struct Row {
  std::string path, bytes, sha, triangles, source, license;
};

std::vector<std::string> split_columns(const std::string& line) {
  std::vector<std::string> cols;
  std::stringstream ss(line);
  for (std::string col; std::getline(ss, col, '|');) {
    const size_t a = col.find_first_not_of(' '), b = col.find_last_not_of(' ');
    cols.push_back(a == std::string::npos ? "" : col.substr(a, b - a + 1));
  }
  return cols;
}

std::map<std::string, Row> read_manifest() {
  std::ifstream in(test::corpus_dir() + "/MANIFEST.txt");
  EXPECT_TRUE(in) << test::corpus_dir() << "/MANIFEST.txt is missing";
  std::map<std::string, Row> rows;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> c = split_columns(line);
    if (c.size() < 7) {
      ADD_FAILURE() << "MANIFEST.txt line " << line_no << ": " << c.size() << " columns, want 7";
      continue;
    }
    EXPECT_EQ(rows.count(c[0]), 0u) << "MANIFEST.txt line " << line_no << ": " << c[0] << " twice";
    rows[c[0]] = Row{c[0], c[1], c[2], c[3], c[4], c[5]};
  }
  return rows;
}

// sha256 of a file through coreutils' sha256sum (first 16 hex digits), or "" if it fails.
std::string sha256_prefix(const std::string& path) {
  const std::string cmd = "sha256sum '" + path + "'";
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "";
  char buf[128] = {};
  const size_t n = std::fread(buf, 1, sizeof buf - 1, p);
  pclose(p);
  return n >= 16 ? std::string(buf, 16) : "";
}

TEST(Corpus, EveryFileHasAManifestRowWithSizeHashSourceAndLicense) {
  const std::map<std::string, Row> rows = read_manifest();
  const fs::path root = test::corpus_dir();
  std::set<std::string> on_disk;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), root).generic_string();
    if (rel != "MANIFEST.txt") on_disk.insert(rel);
  }
  ASSERT_GT(on_disk.size(), 50u);
  for (const std::string& rel : on_disk) {
    SCOPED_TRACE(rel);
    const auto it = rows.find(rel);
    if (it == rows.end()) {
      ADD_FAILURE() << "tests/data/" << rel
                    << " has no row in tests/data/MANIFEST.txt: add one with "
                    << "its bytes, sha256[:16], source and license";
      continue;
    }
    const Row& r = it->second;
    EXPECT_EQ(r.bytes, std::to_string(fs::file_size(root / rel)));
    EXPECT_EQ(r.sha, sha256_prefix((root / rel).string()));
    EXPECT_FALSE(r.source.empty());
    EXPECT_FALSE(r.license.empty());
  }
  for (const auto& [rel, row] : rows) {
    EXPECT_EQ(on_disk.count(rel), 1u) << "MANIFEST.txt lists tests/data/" << rel << ", not there";
  }
}

TEST(Corpus, MeshRowsGiveTriangleCountsThatLoad) {
  // The rows tests iterate over (manifest_meshes): every .obj / .gltf / .glb with a count.
  const std::vector<test::ManifestMesh> meshes = test::manifest_meshes();
  std::set<std::string> kinds;
  for (const test::ManifestMesh& m : meshes) {
    EXPECT_GT(m.faces, 0) << m.path;
    kinds.insert(fs::path(m.path).extension().string());
  }
  EXPECT_GE(meshes.size(), 15u);
  EXPECT_EQ(kinds, (std::set<std::string>{".glb", ".gltf", ".obj"}));
  bool dataset_sized = false;  // one mesh of the published dataset's face count
  for (const test::ManifestMesh& m : meshes) dataset_sized |= m.faces == 32868;
  EXPECT_TRUE(dataset_sized);
}

TEST(Corpus, EveryAssetIsCreditedInThirdParty) {
  const std::string third_party =
      test::read_text(std::string(TEXSAL_SOURCE_DIR) + "/THIRD_PARTY.md");
  ASSERT_FALSE(third_party.empty()) << "THIRD_PARTY.md is missing";
  // An asset: a model folder meshes/<collection>/<model>/, a mesh file directly in a collection
  // (meshes/derived/X.glb), reference/<name>/ or models/<model>/ (the comparison models'
  // weight-compatibility vectors). A collection's own license texts are not assets.
  std::set<std::string> assets;
  for (const auto& [rel, row] : read_manifest()) {
    std::vector<std::string> parts;
    for (const auto& part : fs::path(rel)) parts.push_back(part.string());
    if ((parts[0] == "reference" || parts[0] == "models") && parts.size() >= 3) {
      assets.insert(parts[0] + "/" + parts[1] + "/");
    } else if (parts[0] == "meshes" && parts.size() >= 4) {
      assets.insert("meshes/" + parts[1] + "/" + parts[2] + "/");
    } else if (parts[0] == "meshes" && parts.size() == 3) {
      const std::string ext = fs::path(rel).extension().string();
      if (ext == ".obj" || ext == ".gltf" || ext == ".glb") assets.insert(rel);
    } else {
      ADD_FAILURE() << "tests/data/" << rel
                    << ": outside meshes/<collection>/, reference/<name>/ and models/<model>/";
    }
  }
  EXPECT_GE(assets.size(), 15u);
  for (const std::string& a : assets) {
    EXPECT_NE(third_party.find("`" + a + "`"), std::string::npos)
        << "THIRD_PARTY.md's table of tests/data has no row for `" << a << "`";
  }
}

// Two budgets: the meshes and the published network's vectors near 50 MB (benchmarks take
// --assets DIR for more), and the comparison models' weight-compatibility vectors (models/, their
// random weights gzip-compressed) near 12 MB.
TEST(Corpus, StaysWithinItsBudgets) {
  uintmax_t corpus = 0, models = 0;
  const fs::path models_dir = fs::path(test::corpus_dir()) / "models";
  for (const auto& e : fs::recursive_directory_iterator(test::corpus_dir())) {
    if (!e.is_regular_file()) continue;
    const std::string rel = e.path().lexically_relative(test::corpus_dir()).generic_string();
    (rel.rfind("models/", 0) == 0 ? models : corpus) += e.file_size();
  }
  std::printf("tests/data: %.1f MB of meshes and reference vectors, %.1f MB of model vectors\n",
              corpus / 1e6, models / 1e6);
  EXPECT_LT(corpus, 50'000'000u) << "keep the corpus near 50 MB: benchmarks take --assets DIR";
  EXPECT_LT(models, 12'000'000u) << "keep the model vectors small: compressible random weights";
}

}  // namespace
}  // namespace texsal
