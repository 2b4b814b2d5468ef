// texsal table RUN... [-o OUT] [--pick error|last] [--skip-incomplete]
//              [--figure] [--figure-stage S] [--meshes N] [--cell PX]
// The paper's comparison table (Table 1: each model at the Geometry, Color and Texture stage by
// CC, SIM, KLD and SE) from the results.json files of `texsal train` runs, as OUT.md and OUT.json,
// and with --figure the paper's comparison picture (ground truth and each model's prediction on
// a few test meshes) as OUT.png. Reads files only: no network code (docs/table.md).
// Everything is read and drawn before anything is written; each output is written atomically.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include "cli/canvas.h"
#include "cli/commands.h"
#include "cli/mesh_picture.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal::cli {

namespace {

/// The rows' order: the registered models of nn::model_names() (src/texsal/nn/network_config.h),
/// the published network first, and their names in the paper. The list is kept here because
/// `texsal` is built without the nn module (it reads files only); names it does not know sort
/// after these, alphabetically, under their own name.
struct ModelName {
  const char* name;
  const char* title;
};
const ModelName kModels[] = {
    {"texmeshnet", "Ours (TexMeshSaliency)"},
    {"pointnet", "PointNet"},
    {"pointnet2-ssg", "PointNet++ (SSG)"},
    {"pointnet2-msg", "PointNet++ (MSG)"},
    {"sal3d", "SAL3D"},
    {"meshnet", "MeshNet"},
    {"meshnet++", "MeshNet++"},
    {"point-transformer", "Point Transformer"},
    {"pointmixer", "PointMixer"},
    {"stratified-transformer", "Stratified Transformer"},
    {"diffusionnet-xyz", "DiffusionNet (xyz)"},
    {"diffusionnet-hks", "DiffusionNet (HKS)"},
    {"dsm-cnn", "DSM-CNN"},
    {"dsm-fcn", "DSM-FCN"},
};
constexpr int kKnownModels = static_cast<int>(sizeof kModels / sizeof kModels[0]);

int model_rank(const std::string& model) {
  for (int i = 0; i < kKnownModels; ++i)
    if (model == kModels[i].name) return i;
  return kKnownModels;
}

std::string model_title(const std::string& model) {
  const int r = model_rank(model);
  return r < kKnownModels ? kModels[r].title : model;
}

bool model_before(const std::string& a, const std::string& b) {
  const int ra = model_rank(a), rb = model_rank(b);
  return ra != rb ? ra < rb : a < b;
}

constexpr int kStages = 3;
const char* const kStageKeys[kStages] = {"geometry", "color", "texture"};
const char* const kStageTitles[kStages] = {"Geometry", "Color", "Texture"};

constexpr int kMetrics = 4;
const char* const kMetricKeys[kMetrics] = {"CC", "SIM", "KLD", "SE"};
const char* const kMetricHeads[kMetrics] = {"CC↑", "SIM↑", "KLD↓", "SE↓"};
const bool kHigherBetter[kMetrics] = {true, true, false, false};

int stage_index(const std::string& stage) {
  for (int s = 0; s < kStages; ++s)
    if (stage == kStageKeys[s]) return s;
  return -1;
}

struct TestItem {
  std::string name, mesh, target;
};

/// One finished run, as read from RUN/results.json.
struct Run {
  std::string dir;  ///< the folder as given (or found under a given folder)
  std::string label, model;
  int stage = -1;                ///< index into kStageKeys
  double metric[kMetrics] = {};  ///< CC, SIM, KLD, SE (the published pooled SE)
  int test_meshes = 0;
  std::vector<std::string> mesh_names;  ///< the evaluated test meshes, in test order
  std::vector<TestItem> items;          ///< "test_items" (empty when the run has none)
  std::string dataset_root;
};

struct TableArgs {
  std::vector<std::string> runs;
  std::string output = "table";
  std::string pick = "error";
  bool skip_incomplete = false;
  bool figure = false;
  std::string figure_stage;
  int figure_meshes = 3;
  int cell = 256;
  bool quiet = false;
};

void warn(const TableArgs& a, const std::string& message) {
  if (!a.quiet) std::fprintf(stderr, "texsal: warning: %s\n", message.c_str());
}

bool path_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}
bool is_folder(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

/// What `texsal train` leaves in a run folder before results.json is written.
bool looks_like_run(const fs::path& dir) {
  for (const char* f : {"metrics.jsonl", "best.pt", "last.pt", "state", "test_predictions"})
    if (path_exists(dir / f)) return true;
  return false;
}

/// The run folders named by the arguments: a folder holding results.json is a run; a folder
/// without one that `texsal train` wrote into is an incomplete run; any other folder is a folder
/// of runs (its subfolders that are runs or incomplete runs, in name order; others are ignored).
/// Incomplete runs go to `incomplete` as one message each.
std::vector<std::string> find_runs(const std::vector<std::string>& args,
                                   std::vector<std::string>* incomplete) {
  std::vector<std::string> runs;
  std::set<std::string> seen;  // a run named twice (itself and through its parent) counts once
  auto add = [&](const fs::path& dir) {
    std::error_code ec;
    const fs::path key = fs::weakly_canonical(dir, ec);
    if (seen.insert(ec ? dir.lexically_normal().string() : key.string()).second)
      runs.push_back(dir.string());
  };
  const std::string missing =
      ": no results.json (the run has not finished, or texsal train did not write it)";
  for (const std::string& arg : args) {
    const fs::path dir(arg);
    if (!is_folder(dir)) {
      throw InvalidInputError(arg +
                              ": not a folder; give run folders of texsal train (RUN/results.json) "
                              "or folders of them");
    }
    if (path_exists(dir / "results.json")) {
      add(dir);
      continue;
    }
    if (looks_like_run(dir)) {
      incomplete->push_back(arg + missing);
      continue;
    }
    std::vector<fs::path> subs;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
      if (is_folder(e.path())) subs.push_back(e.path());
    if (ec) throw IOError(arg + ": cannot list: " + ec.message());
    std::sort(subs.begin(), subs.end());
    size_t found = 0;
    for (const fs::path& sub : subs) {
      if (path_exists(sub / "results.json")) {
        add(sub);
        ++found;
      } else if (looks_like_run(sub)) {
        incomplete->push_back(sub.string() + missing);
        ++found;
      }
    }
    if (found == 0) {
      incomplete->push_back(arg +
                            ": no results.json, and no subfolder holds one; give run folders of "
                            "texsal train");
    }
  }
  return runs;
}

const nlohmann::json* member(const nlohmann::json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  auto it = j.find(key);
  return it == j.end() || it->is_null() ? nullptr : &*it;
}

std::string string_member(const nlohmann::json& j, const char* key, const std::string& where) {
  const nlohmann::json* v = member(j, key);
  if (v == nullptr) return "";
  if (!v->is_string()) throw InvalidInputError(where + ": \"" + key + "\" is not a string");
  return v->get<std::string>();
}

double number_at(const nlohmann::json& mean, const char* key, bool has_value,
                 const std::string& where) {
  const nlohmann::json* v = member(mean, key);
  if (v != nullptr && has_value) v = member(*v, "value");
  if (v == nullptr || !v->is_number()) {
    throw InvalidInputError(where + ": \"test\".\"mean\".\"" + key + "\"" +
                            (has_value ? ".\"value\"" : "") +
                            " is missing or not a number; rewrite it with texsal train");
  }
  return v->get<double>();
}

/// Reads RUN/results.json. A run without a "test" entry (no test meshes) is incomplete: returns
/// false with the message in *why. Broken files throw.
bool read_run(const std::string& dir, Run* run, std::string* why) {
  const std::string path = (fs::path(dir) / "results.json").string();
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(path + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw InvalidInputError(path + ": not a JSON object");
  run->dir = dir;
  run->label = string_member(j, "label", path);
  const nlohmann::json* network = member(j, "network");
  // The top-level "model" and "stage", else the network record's; a record without "model" is
  // the published network (NetworkConfig::to_json leaves the default out).
  run->model = string_member(j, "model", path);
  if (run->model.empty() && network != nullptr)
    run->model = string_member(*network, "model", path + ": \"network\"");
  if (run->model.empty()) run->model = "texmeshnet";
  std::string stage = string_member(j, "stage", path);
  if (stage.empty() && network != nullptr)
    stage = string_member(*network, "stage", path + ": \"network\"");
  if (stage.empty()) stage = "texture";  // NetworkConfig's default
  run->stage = stage_index(stage);
  if (run->stage < 0) {
    throw InvalidInputError(path + ": stage '" + stage + "': expected geometry, color or texture");
  }
  run->dataset_root = string_member(j, "dataset_root", path);

  const nlohmann::json* test = member(j, "test");
  if (test == nullptr) {
    *why = path + ": no \"test\" entry (the run had no test meshes to evaluate)";
    return false;
  }
  const nlohmann::json* mean = member(*test, "mean");
  if (mean == nullptr) throw InvalidInputError(path + ": \"test\" has no \"mean\"");
  run->metric[0] = number_at(*mean, "cc", true, path);
  run->metric[1] = number_at(*mean, "sim", true, path);
  run->metric[2] = number_at(*mean, "kld", true, path);
  // The published SE is pooled over all test faces (saliency/evaluation.h); older files may lack
  // it, then the mean of the per-mesh SE is the closest figure.
  run->metric[3] = member(*mean, "se_pooled") != nullptr
                       ? number_at(*mean, "se_pooled", false, path)
                       : number_at(*mean, "se", true, path);
  if (const nlohmann::json* meshes = member(*test, "meshes"); meshes && meshes->is_array()) {
    for (const nlohmann::json& m : *meshes)
      run->mesh_names.push_back(string_member(m, "name", path + ": \"test\".\"meshes\""));
    run->test_meshes = static_cast<int>(meshes->size());
  } else if (const nlohmann::json* n = member(j, "test_meshes"); n && n->is_number_integer()) {
    run->test_meshes = n->get<int>();
  }
  if (const nlohmann::json* items = member(j, "test_items")) {
    if (!items->is_array()) throw InvalidInputError(path + ": \"test_items\" is not an array");
    for (const nlohmann::json& it : *items) {
      const std::string where = path + ": \"test_items\"";
      TestItem t{string_member(it, "name", where), string_member(it, "mesh", where),
                 string_member(it, "target", where)};
      if (t.name.empty() || t.mesh.empty() || t.target.empty()) {
        throw InvalidInputError(where + ": each entry needs \"name\", \"mesh\" and \"target\"");
      }
      run->items.push_back(std::move(t));
    }
  }
  return true;
}

/// The table: row per model (registry order), a run or none per stage.
struct Table {
  std::vector<std::string> models;
  std::map<std::string, std::array<const Run*, kStages>> cells;
  /// Per stage and metric: the best value and whether any run has it.
  double best[kStages][kMetrics] = {};
  bool has_best[kStages] = {};
};

/// The 3-decimal text of a value, as printed.
std::string fmt3(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

Table build_table(const std::vector<Run>& runs, const TableArgs& a) {
  Table t;
  for (const Run& r : runs) {
    auto [it, fresh] = t.cells.try_emplace(r.model);
    if (fresh) {
      it->second.fill(nullptr);
      t.models.push_back(r.model);
    }
    const Run*& cell = it->second[r.stage];
    if (cell != nullptr) {
      if (a.pick != "last") {
        auto named = [](const Run* x) {
          return x->dir + (x->label.empty() ? "" : " ('" + x->label + "')");
        };
        throw InvalidInputError(named(cell) + " and " + named(&r) + ": two runs of " + r.model +
                                " at the " + kStageKeys[r.stage] +
                                " stage; the table holds one run per model and stage: leave one "
                                "out, or pass --pick last");
      }
      warn(a, cell->dir + ": left out; " + r.dir + " is a later run of " + r.model + " at the " +
                  kStageKeys[r.stage] + " stage (--pick last)");
    }
    cell = &r;
  }
  std::sort(t.models.begin(), t.models.end(), model_before);
  for (int s = 0; s < kStages; ++s) {
    for (const auto& [model, cells] : t.cells) {
      const Run* r = cells[s];
      if (r == nullptr) continue;
      for (int m = 0; m < kMetrics; ++m) {
        const double v = r->metric[m];
        const bool better = kHigherBetter[m] ? v > t.best[s][m] : v < t.best[s][m];
        if (!t.has_best[s] || better) t.best[s][m] = v;
      }
      t.has_best[s] = true;
    }
  }
  return t;
}

/// Bold when the printed value equals the printed best (ties at 3 decimals are all bold).
bool is_best(const Table& t, int s, int m, double v) {
  return t.has_best[s] && fmt3(v) == fmt3(t.best[s][m]);
}

std::string markdown(const Table& t) {
  std::string head = "| Model |", rule = "|---|", metrics = "| |";
  for (int s = 0; s < kStages; ++s) {
    head += std::string(" ") + kStageTitles[s] + " |" + std::string(" |") + " |" + " |";
    for (int m = 0; m < kMetrics; ++m) {
      rule += "---:|";
      metrics += std::string(" ") + kMetricHeads[m] + " |";
    }
  }
  std::string out = head + "\n" + rule + "\n" + metrics + "\n";
  for (const std::string& model : t.models) {
    out += "| " + model_title(model) + " |";
    const auto& cells = t.cells.at(model);
    for (int s = 0; s < kStages; ++s) {
      for (int m = 0; m < kMetrics; ++m) {
        if (cells[s] == nullptr) {
          out += " |";
          continue;
        }
        const double v = cells[s]->metric[m];
        out += is_best(t, s, m, v) ? " **" + fmt3(v) + "** |" : " " + fmt3(v) + " |";
      }
    }
    out += "\n";
  }
  out +=
      "\nCC and SIM: higher is better; KLD and SE: lower is better. Bold: the best of each column. "
      "SE: squared error over all test faces (the published SE). Empty: no run.\n";
  return out;
}

nlohmann::json table_json(const Table& t) {
  nlohmann::json j;
  j["columns"] = nlohmann::json::array();
  for (int s = 0; s < kStages; ++s)
    for (int m = 0; m < kMetrics; ++m)
      j["columns"].push_back({{"stage", kStageKeys[s]},
                              {"metric", kMetricKeys[m]},
                              {"better", kHigherBetter[m] ? "higher" : "lower"}});
  j["rows"] = nlohmann::json::array();
  for (const std::string& model : t.models) {
    nlohmann::json row = {{"model", model}, {"title", model_title(model)}};
    row["stages"] = nlohmann::json::object();
    const auto& cells = t.cells.at(model);
    for (int s = 0; s < kStages; ++s) {
      const Run* r = cells[s];
      if (r == nullptr) {
        row["stages"][kStageKeys[s]] = nullptr;
        continue;
      }
      nlohmann::json c;
      for (int m = 0; m < kMetrics; ++m) c[kMetricKeys[m]] = r->metric[m];
      c["run"] = r->dir;
      c["label"] = r->label;
      c["test_meshes"] = r->test_meshes;
      row["stages"][kStageKeys[s]] = std::move(c);
    }
    j["rows"].push_back(std::move(row));
  }
  j["best"] = nlohmann::json::object();
  for (int s = 0; s < kStages; ++s) {
    if (!t.has_best[s]) {
      j["best"][kStageKeys[s]] = nullptr;
      continue;
    }
    nlohmann::json b;
    for (int m = 0; m < kMetrics; ++m) {
      nlohmann::json models = nlohmann::json::array();
      for (const std::string& model : t.models) {
        const Run* r = t.cells.at(model)[s];
        if (r != nullptr && is_best(t, s, m, r->metric[m])) models.push_back(model);
      }
      b[kMetricKeys[m]] = {{"value", t.best[s][m]}, {"models", std::move(models)}};
    }
    j["best"][kStageKeys[s]] = std::move(b);
  }
  return j;
}

// ---- The figure ----------------------------------------------------------------------------

// Layout (docs/table.md): a margin around and between the cells, the column titles on top, a
// mesh-name strip above each row of cells, the caption line at the bottom.
constexpr int kMargin = 12, kHeader = 24, kRowTitle = 16, kFooter = 24;
// Cells are drawn this many times larger and averaged down, so that draw_mesh's edge lines
// (0.6 px either side of each edge) do not hide the heat map of a dense mesh in a small cell.
constexpr int kSupersample = 4;

/// `values` rescaled to [0,1] by their min and max (a constant map: all 0).
std::vector<float> normalized(std::vector<float> values) {
  if (values.empty()) return values;
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  const float a = *lo, range = *hi - *lo;
  for (float& v : values) v = range > 0 ? (v - a) / range : 0.f;
  return values;
}

/// Resolves a path of results.json: as written, else under the run's dataset root.
std::string resolve(const std::string& path, const Run& run) {
  if (path_exists(path) || fs::path(path).is_absolute() || run.dataset_root.empty()) return path;
  const std::string under = (fs::path(run.dataset_root) / path).string();
  return path_exists(under) ? under : path;
}

/// Draws `mesh` with the per-face map `values` in [0,1] into the cell at (x0, y0).
void draw_cell(Canvas& cv, const TexturedMesh& mesh, const OrthoView& view,
               const std::vector<float>& values, int x0, int y0, int size) {
  const int big = size * kSupersample;
  Canvas scratch(big, big);
  draw_mesh(scratch, mesh, view, 0, 0, big, &values);
  const int n = kSupersample * kSupersample;
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      int sum[3] = {0, 0, 0};
      for (int dy = 0; dy < kSupersample; ++dy)
        for (int dx = 0; dx < kSupersample; ++dx) {
          const uint8_t* p =
              &scratch
                   .px[(static_cast<size_t>(y * kSupersample + dy) * big + x * kSupersample + dx) *
                       3];
          for (int k = 0; k < 3; ++k) sum[k] += p[k];
        }
      cv.set(x0 + x, y0 + y,
             Rgb{static_cast<uint8_t>((sum[0] + n / 2) / n),
                 static_cast<uint8_t>((sum[1] + n / 2) / n),
                 static_cast<uint8_t>((sum[2] + n / 2) / n)});
    }
  }
}

/// Text at scale 2 if it fits in `width` pixels, else at scale 1, cut to the width.
void label(Canvas& cv, int x, int y, const std::string& s, int width) {
  const int scale = Canvas::text_width(s, 2) <= width ? 2 : 1;
  const size_t fit = static_cast<size_t>(std::max(0, width / (4 * scale)));
  cv.text(x, y, s.substr(0, fit), scale, Rgb{30, 30, 30});
}

/// The stage the figure shows: --figure-stage, else texture if it has runs, else color, else
/// geometry.
int figure_stage(const Table& t, const TableArgs& a) {
  auto has_runs = [&](int s) {
    for (const auto& [model, cells] : t.cells)
      if (cells[s] != nullptr) return true;
    return false;
  };
  if (!a.figure_stage.empty()) {
    const int s = stage_index(a.figure_stage);
    if (s < 0) {
      throw InvalidInputError("table: --figure-stage " + a.figure_stage +
                              ": use geometry, color or texture");
    }
    if (!has_runs(s)) {
      throw InvalidInputError("table: --figure-stage " + a.figure_stage +
                              ": no run at this stage among the runs given");
    }
    return s;
  }
  for (int s = kStages - 1; s >= 0; --s)
    if (has_runs(s)) return s;
  return kStages - 1;  // unreachable: a table has at least one run
}

std::vector<uint8_t> render_figure(const Table& t, const TableArgs& a, int stage,
                                   std::vector<std::string>* shown) {
  std::vector<const Run*> cols;
  for (const std::string& model : t.models)
    if (const Run* r = t.cells.at(model)[stage]) cols.push_back(r);
  for (const Run* r : cols) {
    if (r->items.empty()) {
      throw InvalidInputError(r->dir +
                              "/results.json: no \"test_items\" (the test meshes' files); "
                              "--figure needs them: rerun the test with a newer texsal train");
    }
  }
  // The test meshes every run evaluated, in the first run's order; mesh and ground truth from it.
  std::vector<TestItem> items;
  for (const TestItem& it : cols.front()->items) {
    bool everywhere = true;
    for (const Run* r : cols)
      everywhere = everywhere && std::any_of(r->items.begin(), r->items.end(),
                                             [&](const TestItem& o) { return o.name == it.name; });
    if (everywhere) items.push_back(it);
    if (static_cast<int>(items.size()) == a.figure_meshes) break;
  }
  if (items.empty()) {
    std::string dirs;
    for (const Run* r : cols) dirs += (dirs.empty() ? "" : ", ") + r->dir;
    throw InvalidInputError("table: --figure: no test mesh is common to the " +
                            std::string(kStageKeys[stage]) + " runs (" + dirs +
                            "); pick another --figure-stage or runs on one split");
  }
  const int ncols = static_cast<int>(cols.size()) + 1, nrows = static_cast<int>(items.size());
  const int cell = a.cell;
  Canvas cv(kMargin + ncols * (cell + kMargin),
            kMargin + kHeader + nrows * (kRowTitle + cell + kMargin) + kFooter);
  auto cell_x = [&](int c) { return kMargin + c * (cell + kMargin); };
  label(cv, cell_x(0), kMargin, "Ground truth", cell);
  for (size_t c = 0; c < cols.size(); ++c)
    label(cv, cell_x(static_cast<int>(c) + 1), kMargin, model_title(cols[c]->model), cell);
  for (int r = 0; r < nrows; ++r) {
    const TestItem& item = items[r];
    const Run& first = *cols.front();
    LoadOptions lo;
    lo.load_images = false;
    lo.require_images = false;
    const TexturedMesh mesh = load_mesh(resolve(item.mesh, first), lo);
    const long faces = mesh.num_faces();
    const OrthoView view = box_view(mesh);
    const int y0 = kMargin + kHeader + r * (kRowTitle + cell + kMargin);
    label(cv, cell_x(0), y0 + 2, item.name, ncols * (cell + kMargin));
    const std::vector<float> gt = normalized(read_face_values(resolve(item.target, first), faces));
    draw_cell(cv, mesh, view, gt, cell_x(0), y0 + kRowTitle, cell);
    for (size_t c = 0; c < cols.size(); ++c) {
      const std::string pred =
          (fs::path(cols[c]->dir) / "test_predictions" / (item.name + ".csv")).string();
      const std::vector<float> p = normalized(read_face_values(pred, faces));
      draw_cell(cv, mesh, view, p, cell_x(static_cast<int>(c) + 1), y0 + kRowTitle, cell);
    }
    shown->push_back(item.name);
  }
  const std::string caption =
      std::string(kStageTitles[stage]) +
      " stage. Each map scaled to its own min/max (turbo: blue 0 to red 1). A constant map: 0";
  label(cv, kMargin, cv.h - kFooter + 7, caption, cv.w - 2 * kMargin);
  return cv.encode_png();
}

/// OUT without a trailing .md, .json or .png.
std::string output_base(std::string out) {
  for (const char* ext : {".md", ".json", ".png"}) {
    const std::string e(ext);
    if (out.size() > e.size() && out.compare(out.size() - e.size(), e.size(), e) == 0) {
      out.resize(out.size() - e.size());
      break;
    }
  }
  return out;
}

void run_table(const TableArgs& a) {
  if (a.pick != "error" && a.pick != "last") {
    throw InvalidInputError("table: --pick " + a.pick + ": use error or last");
  }
  if (a.figure_meshes < 1) throw InvalidInputError("table: --meshes must be >= 1");
  if (a.cell < 32 || a.cell > 2048) throw InvalidInputError("table: --cell must be in 32..2048");
  std::vector<std::string> incomplete;
  const std::vector<std::string> dirs = find_runs(a.runs, &incomplete);
  std::vector<Run> runs;
  runs.reserve(dirs.size());
  for (const std::string& d : dirs) {
    Run r;
    std::string why;
    if (read_run(d, &r, &why)) {
      runs.push_back(std::move(r));
    } else {
      incomplete.push_back(why);
    }
  }
  if (!incomplete.empty()) {
    if (!a.skip_incomplete) {
      const size_t more = incomplete.size() - 1;
      throw InvalidInputError(incomplete.front() +
                              (more ? " (and " + std::to_string(more) + " more incomplete run" +
                                          (more > 1 ? "s" : "") + ")"
                                    : std::string()) +
                              "; leave it out, or pass --skip-incomplete");
    }
    for (const std::string& w : incomplete) warn(a, w + "; left out (--skip-incomplete)");
  }
  if (runs.empty()) throw InvalidInputError("table: no finished run among the folders given");
  const Table t = build_table(runs, a);
  // A fair comparison tests every run of the table on the same meshes.
  std::vector<const Run*> in_table;
  for (const std::string& model : t.models)
    for (const Run* r : t.cells.at(model))
      if (r != nullptr) in_table.push_back(r);
  auto sorted_names = [](const Run* r) {
    std::vector<std::string> names = r->mesh_names;
    std::sort(names.begin(), names.end());
    return names;
  };
  for (const Run* r : in_table) {
    if (sorted_names(r) != sorted_names(in_table.front())) {
      warn(a, in_table.front()->dir + " and " + r->dir + " were tested on different meshes (" +
                  std::to_string(in_table.front()->mesh_names.size()) + " and " +
                  std::to_string(r->mesh_names.size()) +
                  "); the table compares their means as they are");
      break;
    }
  }
  const std::string md = markdown(t);
  nlohmann::json j = table_json(t);
  const std::string base = output_base(a.output);
  std::vector<uint8_t> png;
  if (a.figure) {
    const int stage = figure_stage(t, a);
    std::vector<std::string> shown;
    png = render_figure(t, a, stage, &shown);
    j["figure"] = {{"path", base + ".png"}, {"stage", kStageKeys[stage]}, {"meshes", shown}};
  }
  ensure_parent_directory(base + ".md");
  write_file_atomic(base + ".md", md);
  write_file_atomic(base + ".json", j.dump(2) + "\n");
  if (a.figure) write_file_atomic(base + ".png", png.data(), png.size());
  std::printf("%s\nwrote %s.md, %s.json%s\n", md.c_str(), base.c_str(), base.c_str(),
              a.figure ? (", " + base + ".png").c_str() : "");
}

void add_table_command(CLI::App& app) {
  auto a = std::make_shared<TableArgs>();
  CLI::App* cmd = app.add_subcommand(
      "table",
      "The paper's comparison table (models x stages by CC, SIM, KLD, SE) of texsal train runs, "
      "as Markdown and JSON; --figure adds a picture");
  cmd->add_option("runs", a->runs,
                  "Run folders of texsal train (RUN/results.json), or folders of run folders")
      ->required();
  cmd->add_option("-o,--output", a->output, "Output base name: writes OUT.md, OUT.json (OUT.png)")
      ->capture_default_str();
  cmd->add_option("--pick", a->pick,
                  "Two runs of one model and stage: error, or last (the later argument wins)")
      ->capture_default_str();
  cmd->add_flag("--skip-incomplete", a->skip_incomplete,
                "A run without results.json or test results is a warning (left out), not an error");
  cmd->add_flag("--figure", a->figure,
                "Also OUT.png: ground truth and each model's prediction on common test meshes");
  cmd->add_option("--figure-stage", a->figure_stage,
                  "Figure: geometry, color or texture (default: texture, else a stage with runs)");
  cmd->add_option("--meshes", a->figure_meshes, "Figure: test meshes shown, one row each")
      ->capture_default_str();
  cmd->add_option("--cell", a->cell, "Figure: size of each mesh picture in pixels")
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", a->quiet, "No warnings on stderr");
  cmd->callback([a]() { run_table(*a); });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(58, add_table_command);

}  // namespace texsal::cli
