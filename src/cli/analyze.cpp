// texsal analyze --dataset ROOT [--condition C] [--target-condition T] [--json] [--plot PNG]
// texsal analyze MESH --gt CSV [--json] [--plot PNG]
// The paper's statistics (saliency/statistics.h): P(|K| salient > non-salient) and P(colour
// variance salient > non-salient) for the top 10/20/30 % of faces, per mesh and pooled.
// Everything is computed before anything is written: a bad input leaves no plot and no report.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/canvas.h"
#include "cli/commands.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/dataset.h"
#include "texsal/saliency/face_values.h"
#include "texsal/saliency/statistics.h"

namespace fs = std::filesystem;

namespace texsal::cli {

namespace {

struct AnalyzeArgs {
  std::string mesh;
  std::string gt;
  std::string dataset;
  std::string condition;
  std::string target_condition;
  std::string plot;
  bool json = false;
  bool quiet = false;
  StatisticsOptions stats;
};

struct Item {
  std::string name;  // "<condition>/<stem>" or the mesh file name
  std::string mesh;
  std::string csv;
};

// Every mesh of the dataset (saliency/dataset.h), condition by condition, so that the same mesh
// name may appear under several conditions; named "<condition>/<stem>". A missing ground truth is
// an error here: the statistics need every mesh's map.
std::vector<Item> dataset_items(const std::string& root, const std::string& condition,
                                const std::string& target_condition) {
  std::vector<std::string> conditions;
  if (!condition.empty()) {
    conditions.push_back(condition);
  } else {
    conditions = dataset_conditions(root);
  }
  std::vector<Item> items;
  for (const std::string& c : conditions) {
    DatasetOptions o;
    o.condition = c;
    o.target_condition = target_condition;
    o.train_fraction = 1.0;
    for (const DatasetItem& d : all_items(read_dataset(root, o))) {
      require_files(d);
      items.push_back({d.condition + "/" + d.name, d.mesh_path, d.saliency_csv});
    }
  }
  if (items.empty()) {
    throw InvalidInputError(root +
                            ": no condition folders under MeshFile/; the published layout is "
                            "ROOT/MeshFile/<condition>/<folder>/<name>.obj");
  }
  return items;
}

nlohmann::json comparison_json(const std::vector<PairComparison>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (const PairComparison& c : v) {
    a.push_back({{"percent", c.percent},
                 {"p_greater", c.p_greater},
                 {"ci", {c.ci_low, c.ci_high}},
                 {"p_tie", c.p_tie},
                 {"mann_whitney",
                  {{"u", c.mann_whitney.u},
                   {"auc", c.mann_whitney.auc},
                   {"z", c.mann_whitney.z},
                   {"p_value", c.mann_whitney.p_value},
                   {"n_salient", c.mann_whitney.n_salient},
                   {"n_nonsalient", c.mann_whitney.n_nonsalient}}}});
  }
  return a;
}

// ---- plot ---------------------------------------------------------------------------------
/// Bars: pooled P per q for curvature (blue, "K") and colour variance (orange, "V") with their
/// confidence intervals; dots: the per-mesh values; dashed line: chance (0.5).
std::vector<uint8_t> render_plot(const std::vector<MeshStatistics>& meshes,
                                 const PooledStatistics& pooled) {
  const int W = 900, H = 520, left = 80, right = 30, top = 40, bottom = 70;
  Canvas cv(W, H);
  const std::array<uint8_t, 3> black{0, 0, 0}, grid{220, 220, 220}, blue{31, 119, 180},
      orange{255, 127, 14}, dark{60, 60, 60};
  auto ypix = [&](double p) {
    return top + static_cast<int>(std::lround((1.0 - p) * (H - top - bottom)));
  };
  for (int t = 0; t <= 4; ++t) cv.rect(left, ypix(t / 4.0), W - right, ypix(t / 4.0), grid);
  for (int x = left; x < W - right; x += 12) cv.rect(x, ypix(0.5), x + 6, ypix(0.5), dark);
  cv.rect(left, top, left + 1, H - bottom, black);
  cv.rect(left, H - bottom, W - right, H - bottom + 1, black);
  cv.text(left - 20, ypix(0) - 7, "0", 3, black);
  cv.text(left - 44, ypix(0.5) - 7, "0.5", 3, black);
  cv.text(left - 20, ypix(1) - 7, "1", 3, black);
  cv.text(12, top - 30, "P", 4, black);
  const size_t nq = pooled.curvature.size();
  const int group = (W - left - right) / static_cast<int>(std::max<size_t>(nq, 1));
  for (size_t q = 0; q < nq; ++q) {
    const int gx = left + static_cast<int>(q) * group;
    for (int f = 0; f < 2; ++f) {
      const PairComparison& c = f == 0 ? pooled.curvature[q] : pooled.variance[q];
      const int x0 = gx + group / 6 + f * (group / 3), x1 = x0 + group / 4;
      cv.rect(x0, ypix(c.p_greater), x1, ypix(0), f == 0 ? blue : orange);
      const int xc = (x0 + x1) / 2;
      cv.rect(xc - 1, ypix(c.ci_high), xc + 1, ypix(c.ci_low), black);
      cv.rect(xc - 8, ypix(c.ci_high), xc + 8, ypix(c.ci_high) + 1, black);
      cv.rect(xc - 8, ypix(c.ci_low), xc + 8, ypix(c.ci_low) + 1, black);
      for (size_t m = 0; m < meshes.size(); ++m) {
        const double p =
            f == 0 ? meshes[m].curvature[q].p_greater : meshes[m].variance[q].p_greater;
        const int jitter = static_cast<int>((m * 7919) % 21) - 10;
        cv.rect(xc + jitter - 2, ypix(p) - 2, xc + jitter + 2, ypix(p) + 2, dark);
      }
      cv.text(xc - 4, H - bottom + 10, f == 0 ? "K" : "V", 3, f == 0 ? blue : orange);
    }
    char label[16];
    std::snprintf(label, sizeof label, "%.0f%%", pooled.curvature[q].percent);
    cv.text(gx + group / 2 - 20, H - bottom + 35, label, 4, black);
  }
  return cv.encode_png();
}

void print_table(const std::vector<MeshStatistics>& meshes, const PooledStatistics& pooled) {
  std::printf("%-28s %7s %4s  %-26s %9s  %-26s %9s\n", "mesh", "faces", "q%",
              "P(|K|s>|K|n) [95% CI]", "MWU p", "P(var s>var n) [95% CI]", "MWU p");
  auto row = [](const std::string& name, long faces, const PairComparison& k,
                const PairComparison& v) {
    std::printf("%-28s %7ld %4.0f  %.4f [%.4f, %.4f]  %9.2e  %.4f [%.4f, %.4f]  %9.2e\n",
                name.c_str(), faces, k.percent, k.p_greater, k.ci_low, k.ci_high,
                k.mann_whitney.p_value, v.p_greater, v.ci_low, v.ci_high, v.mann_whitney.p_value);
  };
  long total = 0;
  for (const MeshStatistics& m : meshes) {
    total += m.faces;
    for (size_t q = 0; q < m.curvature.size(); ++q)
      row(m.name, m.faces, m.curvature[q], m.variance[q]);
  }
  const std::string name = "pooled (" + std::to_string(meshes.size()) + " meshes)";
  for (size_t q = 0; q < pooled.curvature.size(); ++q)
    row(name, total, pooled.curvature[q], pooled.variance[q]);
}

void add_analyze_command(CLI::App& app) {
  auto a = std::make_shared<AnalyzeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "The paper's statistics: are salient faces more curved / more textured than the rest?");
  auto* mesh = cmd->add_option("mesh", a->mesh, "One mesh file (with --gt)");
  auto* gt = cmd->add_option("--gt", a->gt, "Per-face ground-truth CSV for MESH (#F lines)");
  auto* dataset = cmd->add_option("--dataset", a->dataset,
                                  "Dataset root: ROOT/MeshFile/<condition>/<folder>/<name>.obj, "
                                  "ROOT/SaliencyMap/<condition>/<name>.csv");
  cmd->add_option("--condition", a->condition, "Only this condition (default: all)")
      ->needs(dataset);
  cmd->add_option("--target-condition", a->target_condition,
                  "The SaliencyMap/ folder of the ground truth (default: the mesh's condition)")
      ->needs(dataset);
  dataset->excludes(mesh)->excludes(gt);
  mesh->needs(gt);
  gt->needs(mesh);
  cmd->add_flag("--json", a->json, "Print JSON instead of the table");
  cmd->add_option("--plot", a->plot, "Write a PNG plot (bars: pooled, dots: meshes)");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress on stderr");
  cmd->add_option("--repetitions", a->stats.repetitions, "Repetitions per mesh")
      ->capture_default_str();
  cmd->add_option("--pairs", a->stats.pairs, "Random pairs per repetition")->capture_default_str();
  cmd->add_option("--seed", a->stats.seed, "RNG seed")->capture_default_str();
  cmd->callback([a]() {
    if (a->dataset.empty() && a->mesh.empty()) {
      throw InvalidInputError("analyze: give --dataset ROOT, or MESH --gt CSV");
    }
    if (!a->plot.empty() && file_extension(a->plot) != ".png") {
      throw InvalidInputError(a->plot + ": --plot writes a .png");
    }
    std::vector<Item> items;
    if (!a->dataset.empty()) {
      items = dataset_items(a->dataset, a->condition, a->target_condition);
    } else {
      items.push_back({fs::path(a->mesh).filename().string(), a->mesh, a->gt});
    }
    std::vector<MeshStatistics> results;
    for (size_t i = 0; i < items.size(); ++i) {
      const TexturedMesh m = load_mesh(items[i].mesh);
      const std::vector<float> g = read_face_values(items[i].csv, m.num_faces());
      StatisticsOptions o = a->stats;
      o.seed = a->stats.seed + 2 * i;
      results.push_back(analyze_mesh(m, g, items[i].name, o));
      if (!a->quiet && items.size() > 1) {
        std::fprintf(stderr, "analyze: [%zu/%zu] %s (%d faces)\n", i + 1, items.size(),
                     items[i].name.c_str(), m.num_faces());
      }
    }
    const PooledStatistics pooled = pool_statistics(results, a->stats);
    if (!a->plot.empty()) {
      ensure_parent_directory(a->plot);
      const std::vector<uint8_t> png = render_plot(results, pooled);
      write_file_atomic(a->plot, png.data(), png.size());
    }
    if (a->json) {
      nlohmann::json j;
      j["options"] = {{"salient_percents", a->stats.salient_percents},
                      {"repetitions", a->stats.repetitions},
                      {"pairs", a->stats.pairs},
                      {"bootstrap", a->stats.bootstrap},
                      {"confidence", a->stats.confidence},
                      {"seed", a->stats.seed}};
      j["meshes"] = nlohmann::json::array();
      for (const MeshStatistics& m : results) {
        j["meshes"].push_back({{"name", m.name},
                               {"faces", m.faces},
                               {"textured", m.textured},
                               {"curvature", comparison_json(m.curvature)},
                               {"variance", comparison_json(m.variance)}});
      }
      j["pooled"] = {{"meshes", pooled.meshes},
                     {"curvature", comparison_json(pooled.curvature)},
                     {"variance", comparison_json(pooled.variance)}};
      std::printf("%s\n", j.dump(2).c_str());
    } else {
      print_table(results, pooled);
      if (!a->plot.empty()) std::printf("wrote %s\n", a->plot.c_str());
    }
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(60, add_analyze_command);

}  // namespace texsal::cli
