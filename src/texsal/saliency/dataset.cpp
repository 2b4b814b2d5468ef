#include "texsal/saliency/dataset.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <system_error>

#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"

namespace fs = std::filesystem;

namespace texsal {

namespace {

constexpr const char* kLayout =
    "the published layout is ROOT/MeshFile/<condition>/<folder>/<name>.obj and "
    "ROOT/SaliencyMap/<condition>/<name>.csv";

bool is_mesh_file(const fs::path& p) {
  const std::string ext = file_extension(p.string());
  return ext == ".obj" || ext == ".gltf" || ext == ".glb";
}

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

fs::path mesh_root(const std::string& root) {
  return fs::path(root) / "MeshFile";
}

void require_mesh_root(const std::string& root) {
  std::error_code ec;
  if (!fs::is_directory(mesh_root(root), ec)) {
    throw IOError(root + ": no MeshFile/ folder; " + kLayout);
  }
}

/// The first component of `p` below `base` if p is at least two levels below it, else "".
std::string condition_below(const fs::path& base, const fs::path& p) {
  std::error_code ec;
  const fs::path b = fs::weakly_canonical(base, ec);
  if (ec) return "";
  const fs::path q = fs::weakly_canonical(p, ec);
  if (ec) return "";
  const fs::path rel = q.lexically_relative(b);
  if (rel.empty()) return "";
  auto it = rel.begin();
  const std::string first = it->string();
  if (first == ".." || first == ".") return "";
  if (++it == rel.end()) return "";  // a file directly in MeshFile/: no condition folder
  return first;
}

/// The text after the last "MeshFile/" that starts a path component ("" if none), with '\' read
/// as '/'.
std::string after_mesh_file(std::string line) {
  std::replace(line.begin(), line.end(), '\\', '/');
  const std::string key = "MeshFile/";
  size_t pos = line.rfind(key);
  while (pos != std::string::npos && pos > 0 && line[pos - 1] != '/') {
    pos = pos == 0 ? std::string::npos : line.rfind(key, pos - 1);
  }
  if (pos == std::string::npos) return "";
  return line.substr(pos + key.size());
}

DatasetItem make_item(const std::string& root, const fs::path& mesh, const std::string& condition,
                      const DatasetOptions& options, const std::string& where) {
  DatasetItem item;
  item.name = mesh.stem().string();
  item.condition = condition;
  item.mesh_path = mesh.lexically_normal().string();
  const std::string target =
      options.target_condition.empty() ? condition : options.target_condition;
  if (target.empty()) {
    throw InvalidInputError(where + ": " + item.mesh_path +
                            " is not under ROOT/MeshFile/<condition>/, so its SaliencyMap folder "
                            "is unknown; move it there or set the target condition");
  }
  item.saliency_csv = (fs::path(root) / "SaliencyMap" / target / (item.name + ".csv")).string();
  const fs::path fix = fs::path(root) / "FixationMap" / (item.name + ".csv");
  if (is_file(fix)) item.fixation_csv = fix.string();
  return item;
}

void check_fraction(double f) {
  if (!(f >= 0.0 && f <= 1.0)) {
    throw InvalidInputError("train_fraction " + std::to_string(f) +
                            " is outside [0, 1]; give the fraction of meshes used for training");
  }
}

size_t train_count(size_t n, double fraction) {
  return std::min(n, static_cast<size_t>(std::llround(static_cast<double>(n) * fraction)));
}

Dataset read_by_walking(const std::string& root, const DatasetOptions& options) {
  std::vector<std::string> conditions;
  if (!options.condition.empty()) {
    std::error_code ec;
    if (!fs::is_directory(mesh_root(root) / options.condition, ec)) {
      throw IOError((mesh_root(root) / options.condition).string() +
                    ": no such condition folder; check the condition against ROOT/MeshFile/");
    }
    conditions.push_back(options.condition);
  } else {
    conditions = dataset_conditions(root);
  }
  std::vector<std::pair<fs::path, std::string>> meshes;  // path, condition
  for (const std::string& c : conditions) {
    std::error_code ec;
    fs::recursive_directory_iterator it(mesh_root(root) / c,
                                        fs::directory_options::follow_directory_symlink, ec);
    if (ec) throw IOError((mesh_root(root) / c).string() + ": cannot list: " + ec.message());
    for (const fs::directory_entry& e : it) {
      if (e.is_regular_file() && is_mesh_file(e.path())) meshes.emplace_back(e.path(), c);
    }
  }
  std::sort(meshes.begin(), meshes.end());
  if (meshes.empty()) {
    throw InvalidInputError(root + ": no .obj / .gltf / .glb meshes under MeshFile/" +
                            (options.condition.empty() ? std::string() : options.condition + "/") +
                            "; " + kLayout);
  }
  std::map<std::string, std::string> seen;  // name -> path
  std::vector<DatasetItem> items;
  for (const auto& [path, c] : meshes) {
    DatasetItem item = make_item(root, path, c, options, path.string());
    auto [it, fresh] = seen.emplace(item.name, item.mesh_path);
    if (!fresh) {
      throw InvalidInputError(it->second + " and " + item.mesh_path + ": two meshes named '" +
                              item.name +
                              "'; mesh file names (stems) must be unique: rename one, or choose "
                              "one condition");
    }
    items.push_back(std::move(item));
  }
  Dataset d;
  d.root = root;
  const size_t n_train = train_count(items.size(), options.train_fraction);
  d.train.assign(items.begin(), items.begin() + static_cast<long>(n_train));
  d.test.assign(items.begin() + static_cast<long>(n_train), items.end());
  return d;
}

enum class Section { kNone, kTrain, kValidation, kTest };

Dataset read_split_file(const std::string& root, const DatasetOptions& options) {
  const std::string& split = options.split_file;
  std::ifstream in(split);
  if (!in) {
    throw IOError(split + ": cannot open the split file; give a list of mesh paths, one a line");
  }
  const fs::path split_dir = fs::path(split).parent_path();
  struct Entry {
    long line;
    Section section;
    DatasetItem item;
  };
  std::vector<Entry> entries;
  bool has_sections = false;
  Section section = Section::kNone;
  std::map<std::string, long> seen;  // name -> line
  std::string raw;
  long line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = trim(raw);
    const std::string where = split + ":" + std::to_string(line_no);
    if (line.empty() || line[0] == '#') continue;
    if (line.front() == '[' && line.back() == ']') {
      const std::string s = lower(trim(line.substr(1, line.size() - 2)));
      if (s == "train") {
        section = Section::kTrain;
      } else if (s == "test") {
        section = Section::kTest;
      } else if (s == "val" || s == "validation") {
        section = Section::kValidation;
      } else {
        throw InvalidInputError(where + ": unknown section '" + line +
                                "'; sections are [train], [val] and [test]");
      }
      has_sections = true;
      continue;
    }
    // Resolve: as given, under ROOT/MeshFile/ by the part after "MeshFile/", beside the list.
    std::vector<fs::path> tried;
    tried.emplace_back(line);
    const std::string tail = after_mesh_file(line);
    if (!tail.empty()) tried.push_back(mesh_root(root) / tail);
    if (fs::path(line).is_relative()) tried.push_back(split_dir / line);
    fs::path found;
    for (const fs::path& p : tried) {
      if (is_file(p)) {
        found = p;
        break;
      }
    }
    if (found.empty()) {
      std::string list;
      for (const fs::path& p : tried) list += (list.empty() ? "" : ", ") + p.string();
      throw InvalidInputError(where + ": " + line + ": no such mesh (tried " + list +
                              "); fix the line or the dataset root");
    }
    std::string condition = condition_below(mesh_root(root), found);
    if (condition.empty() && !tail.empty()) {
      const size_t slash = tail.find('/');
      if (slash != std::string::npos && slash > 0) condition = tail.substr(0, slash);
    }
    if (condition.empty()) condition = options.condition;
    if (!options.condition.empty() && condition != options.condition) {
      throw InvalidInputError(where + ": " + found.string() + " is in condition '" + condition +
                              "', not the chosen condition '" + options.condition +
                              "'; fix the split file or the condition");
    }
    DatasetItem item = make_item(root, found, condition, options, where);
    auto [it, fresh] = seen.emplace(item.name, line_no);
    if (!fresh) {
      throw InvalidInputError(where + ": a second mesh named '" + item.name +
                              "' (the first is on line " + std::to_string(it->second) +
                              "); mesh file names (stems) must be unique in a dataset");
    }
    entries.push_back({line_no, section, std::move(item)});
  }
  if (in.bad()) throw IOError(split + ": read error");
  if (entries.empty()) {
    throw InvalidInputError(split + ": no mesh paths in the split file; list one mesh path a line");
  }
  Dataset d;
  d.root = root;
  if (has_sections) {
    for (Entry& e : entries) {
      switch (e.section) {
        case Section::kNone:
          throw InvalidInputError(split + ":" + std::to_string(e.line) +
                                  ": a path before the first section; with [train] / [test] "
                                  "sections every path must be in one");
        case Section::kTrain:
          d.train.push_back(std::move(e.item));
          break;
        case Section::kValidation:
          d.validation.push_back(std::move(e.item));
          break;
        case Section::kTest:
          d.test.push_back(std::move(e.item));
          break;
      }
    }
  } else {
    const size_t n_train = train_count(entries.size(), options.train_fraction);
    for (size_t i = 0; i < entries.size(); ++i) {
      (i < n_train ? d.train : d.test).push_back(std::move(entries[i].item));
    }
  }
  return d;
}

}  // namespace

std::vector<std::string> dataset_conditions(const std::string& root) {
  require_mesh_root(root);
  std::vector<std::string> conditions;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(mesh_root(root), ec)) {
    if (e.is_directory()) conditions.push_back(e.path().filename().string());
  }
  if (ec) throw IOError(mesh_root(root).string() + ": cannot list: " + ec.message());
  std::sort(conditions.begin(), conditions.end());
  return conditions;
}

Dataset read_dataset(const std::string& root, const DatasetOptions& options) {
  check_fraction(options.train_fraction);
  require_mesh_root(root);
  if (options.split_file.empty()) return read_by_walking(root, options);
  return read_split_file(root, options);
}

std::vector<DatasetItem> all_items(const Dataset& dataset) {
  std::vector<DatasetItem> v = dataset.train;
  v.insert(v.end(), dataset.validation.begin(), dataset.validation.end());
  v.insert(v.end(), dataset.test.begin(), dataset.test.end());
  return v;
}

std::vector<std::string> missing_files(const DatasetItem& item) {
  std::vector<std::string> missing;
  if (!is_file(item.mesh_path)) missing.push_back(item.mesh_path);
  if (!is_file(item.saliency_csv)) missing.push_back(item.saliency_csv);
  return missing;
}

void require_files(const DatasetItem& item) {
  if (!is_file(item.mesh_path)) {
    throw IOError(item.mesh_path + ": missing mesh '" + item.name +
                  "'; it was listed but is not there any more");
  }
  if (!is_file(item.saliency_csv)) {
    throw IOError(item.saliency_csv + ": missing ground truth for " + item.mesh_path +
                  "; every mesh needs SaliencyMap/<condition>/<name>.csv (or choose another "
                  "target condition)");
  }
}

}  // namespace texsal
