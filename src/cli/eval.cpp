// texsal eval --pred P --gt G [--fixations FIX] [--mesh M | --meshes DIR] [--json] [-o out.json]
// texsal eval --dataset ROOT --pred DIR [--condition C] [--target-condition T] [--split FILE]
// Saliency metrics (saliency/evaluation.h) of predicted per-face maps against ground truth: one
// pair of files, or two folders matched by file name (<name>.csv). Meshes, when given, supply the
// face areas of the area-weighted variants and check the line counts.
// Everything is read and computed before anything is written: a bad input leaves no output.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <vector>

#include "cli/commands.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/dataset.h"
#include "texsal/saliency/evaluation.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal::cli {

namespace {

struct EvalArgs {
  std::string pred, gt, fixations, mesh, meshes, dataset;
  std::string condition, target_condition, split, subset = "all";
  std::string output, label;
  bool json = false, markdown = false, allow_unmatched = false, quiet = false;
  bool python_off_by_one = false;
  uint64_t seed = 0;
  int borji_splits = 100;
};

/// One mesh to evaluate: its CSVs ("" = none) and mesh file ("" = no areas).
struct Job {
  std::string name, pred, gt, fixations, mesh;
};

bool is_dir(const std::string& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool is_file(const std::string& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

void warn(const EvalArgs& a, const std::string& message) {
  if (!a.quiet) std::fprintf(stderr, "texsal: warning: %s\n", message.c_str());
}

/// <stem> -> path of the *.csv files directly in dir.
std::map<std::string, std::string> csv_files(const std::string& dir) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && file_extension(e.path().string()) == ".csv")
      out[e.path().stem().string()] = e.path().string();
  }
  if (ec) throw IOError(dir + ": cannot list: " + ec.message());
  return out;
}

/// <stem> -> path of the mesh files (.obj, .gltf, .glb) under dir, recursively.
std::map<std::string, std::string> mesh_files(const std::string& dir) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  fs::recursive_directory_iterator it(dir, fs::directory_options::follow_directory_symlink, ec);
  if (ec) throw IOError(dir + ": cannot list: " + ec.message());
  std::vector<fs::path> paths;
  for (const fs::directory_entry& e : it) {
    const std::string ext = file_extension(e.path().string());
    if (e.is_regular_file() && (ext == ".obj" || ext == ".gltf" || ext == ".glb"))
      paths.push_back(e.path());
  }
  std::sort(paths.begin(), paths.end());
  for (const fs::path& p : paths) {
    auto [it2, fresh] = out.emplace(p.stem().string(), p.string());
    if (!fresh) {
      throw InvalidInputError(it2->second + " and " + p.string() + ": two meshes named '" +
                              p.stem().string() + "' under --meshes; names must be unique");
    }
  }
  return out;
}

std::vector<Job> folder_jobs(const EvalArgs& a) {
  if (!a.mesh.empty()) {
    throw InvalidInputError("eval: --pred and --gt are folders: give --meshes DIR, not --mesh");
  }
  if (!a.fixations.empty() && !is_dir(a.fixations)) {
    throw InvalidInputError(a.fixations +
                            ": --pred and --gt are folders, so --fixations must be "
                            "a folder too");
  }
  const auto preds = csv_files(a.pred);
  const auto gts = csv_files(a.gt);
  std::map<std::string, std::string> meshes;
  if (!a.meshes.empty()) meshes = mesh_files(a.meshes);
  std::vector<Job> jobs;
  for (const auto& [name, path] : preds) {
    auto g = gts.find(name);
    if (g == gts.end()) {
      const std::string msg =
          path + ": no ground truth " + (fs::path(a.gt) / (name + ".csv")).string();
      if (!a.allow_unmatched) {
        throw InvalidInputError(msg + "; files are matched by name (or pass --allow-unmatched)");
      }
      warn(a, msg + "; skipped");
      continue;
    }
    Job j{name, path, g->second, "", ""};
    if (!a.fixations.empty()) {
      const std::string fix = (fs::path(a.fixations) / (name + ".csv")).string();
      if (is_file(fix)) {
        j.fixations = fix;
      } else if (!a.allow_unmatched) {
        throw InvalidInputError(fix + ": missing fixation map for " + path +
                                "; files are matched by name (or pass --allow-unmatched)");
      } else {
        warn(a, fix + ": missing fixation map; NSS and AUC left out for " + name);
      }
    }
    if (!a.meshes.empty()) {
      auto m = meshes.find(name);
      if (m == meshes.end()) {
        throw InvalidInputError(a.meshes + ": no mesh named " + name +
                                " (.obj, .gltf or .glb) for " + path +
                                "; add it or leave out --meshes");
      }
      j.mesh = m->second;
    }
    jobs.push_back(std::move(j));
  }
  for (const auto& [name, path] : gts) {
    if (preds.count(name)) continue;
    const std::string msg =
        path + ": no prediction " + (fs::path(a.pred) / (name + ".csv")).string();
    if (!a.allow_unmatched) {
      throw InvalidInputError(msg + "; files are matched by name (or pass --allow-unmatched)");
    }
    warn(a, msg + "; skipped");
  }
  if (jobs.empty()) {
    throw InvalidInputError(a.pred + " and " + a.gt + ": no <name>.csv file in both folders");
  }
  return jobs;
}

std::vector<Job> file_jobs(const EvalArgs& a) {
  if (!a.meshes.empty()) {
    throw InvalidInputError("eval: --pred and --gt are files: give --mesh FILE, not --meshes");
  }
  if (!a.fixations.empty() && is_dir(a.fixations)) {
    throw InvalidInputError(a.fixations +
                            ": --pred and --gt are files, so --fixations must be a "
                            "file too");
  }
  return {{fs::path(a.pred).stem().string(), a.pred, a.gt, a.fixations, a.mesh}};
}

std::vector<Job> dataset_jobs(const EvalArgs& a) {
  if (!a.gt.empty() || !a.mesh.empty() || !a.meshes.empty() || !a.fixations.empty()) {
    throw InvalidInputError(
        "eval: --dataset takes the ground truth, fixations and meshes from the layout; leave out "
        "--gt, --fixations, --mesh and --meshes");
  }
  if (!is_dir(a.pred)) {
    throw InvalidInputError(a.pred + ": with --dataset, --pred is a folder of <name>.csv files");
  }
  DatasetOptions o;
  o.condition = a.condition;
  o.target_condition = a.target_condition;
  o.split_file = a.split;
  const Dataset d = read_dataset(a.dataset, o);
  std::vector<DatasetItem> items;
  if (a.subset == "train") {
    items = d.train;
  } else if (a.subset == "test") {
    items = d.test;
  } else if (a.subset == "val" || a.subset == "validation") {
    items = d.validation;
  } else if (a.subset == "all") {
    items = all_items(d);
  } else {
    throw InvalidInputError("eval: --subset " + a.subset + ": use train, val, test or all");
  }
  std::vector<Job> jobs;
  for (const DatasetItem& item : items) {
    const std::string pred = (fs::path(a.pred) / (item.name + ".csv")).string();
    if (!is_file(pred)) {
      const std::string msg = pred + ": no prediction for " + item.mesh_path;
      if (!a.allow_unmatched) {
        throw InvalidInputError(msg + "; predict it, choose --subset, or pass --allow-unmatched");
      }
      warn(a, msg + "; skipped");
      continue;
    }
    require_files(item);
    jobs.push_back({item.name, pred, item.saliency_csv, item.fixation_csv, item.mesh_path});
  }
  if (jobs.empty()) {
    throw InvalidInputError(a.dataset + ": no meshes to evaluate (subset " + a.subset + ")");
  }
  return jobs;
}

MeshEvaluation run_job(const Job& j, const EvaluationOptions& options) {
  std::vector<float> areas;
  long faces = -1;
  if (!j.mesh.empty()) {
    LoadOptions lo;
    lo.load_images = false;
    lo.require_images = false;
    const TexturedMesh m = load_mesh(j.mesh, lo);
    areas = compute_face_geometry(m.positions, m.faces).areas;
    faces = m.num_faces();
  }
  const std::vector<float> gt = read_face_values(j.gt, faces);
  const std::vector<float> pred = read_face_values(j.pred, faces);
  if (pred.size() != gt.size()) {
    throw InvalidInputError(j.pred + ": " + std::to_string(pred.size()) +
                            " values but the ground truth " + j.gt + " has " +
                            std::to_string(gt.size()) +
                            "; both need one line per face in the mesh's face order");
  }
  std::vector<float> fix;
  if (!j.fixations.empty()) {
    fix = read_face_values(j.fixations, faces);
    if (fix.size() != gt.size()) {
      throw InvalidInputError(j.fixations + ": " + std::to_string(fix.size()) +
                              " values but the ground truth " + j.gt + " has " +
                              std::to_string(gt.size()) + "; one line per face is needed");
    }
  }
  return evaluate_mesh(j.name, pred, gt, fix, areas, options);
}

void add_eval_command(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Metrics (CC, SIM, KLD, SE; NSS, AUC-Judd, AUC-Borji with fixations) of predicted "
      "per-face maps against ground truth");
  cmd->add_option("--pred", a->pred, "Predicted per-face CSV, or a folder of <name>.csv")
      ->required();
  cmd->add_option("--gt", a->gt, "Ground-truth CSV, or a folder of <name>.csv (as --pred)");
  cmd->add_option("--fixations", a->fixations, "Fixation map CSV (or folder): face fixated if > 0");
  cmd->add_option("--mesh", a->mesh, "The mesh (file mode): face areas and a line-count check");
  cmd->add_option("--meshes", a->meshes,
                  "Folder searched recursively for <name>.obj/.gltf/.glb (folder mode)");
  auto* dataset = cmd->add_option("--dataset", a->dataset,
                                  "Dataset root (published layout): ground truth, fixations and "
                                  "meshes from it; --pred is a folder of <name>.csv");
  cmd->add_option("--condition", a->condition, "Dataset: only this MeshFile/ condition")
      ->needs(dataset);
  cmd->add_option("--target-condition", a->target_condition,
                  "Dataset: the SaliencyMap/ folder (default: the mesh's condition)")
      ->needs(dataset);
  cmd->add_option("--split", a->split, "Dataset: split file (paths_dataset_tex.txt)")
      ->needs(dataset);
  cmd->add_option("--subset", a->subset, "Dataset: train, val, test or all")
      ->needs(dataset)
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "Print JSON instead of the table");
  cmd->add_flag("--markdown", a->markdown, "Also print the paper's table (one row: --label)");
  cmd->add_option("-o,--output", a->output, "Write the JSON report to this file");
  cmd->add_option("--label", a->label, "Row label of the run (default: the --pred name)");
  cmd->add_option("--seed", a->seed, "AUC seed (jitter and AUC-Borji samples)")
      ->capture_default_str();
  cmd->add_option("--borji-splits", a->borji_splits, "AUC-Borji random splits")
      ->capture_default_str();
  cmd->add_flag("--python-auc-judd", a->python_off_by_one,
                "AUC-Judd with the published Python's off-by-one (tp[i+1] = i / N_fix)");
  cmd->add_flag("--allow-unmatched", a->allow_unmatched,
                "A file without its counterpart is a warning (skipped), not an error");
  cmd->add_flag("-q,--quiet", a->quiet, "No warnings on stderr");
  cmd->callback([a]() {
    std::vector<Job> jobs;
    if (!a->dataset.empty()) {
      jobs = dataset_jobs(*a);
    } else {
      if (a->gt.empty()) throw InvalidInputError("eval: give --gt (or --dataset ROOT)");
      const bool pd = is_dir(a->pred), gd = is_dir(a->gt);
      if (pd != gd) {
        throw InvalidInputError(std::string("eval: --pred ") + a->pred + " is a " +
                                (pd ? "folder" : "file") + " but --gt " + a->gt + " is a " +
                                (gd ? "folder" : "file") + "; give two files or two folders");
      }
      jobs = pd ? folder_jobs(*a) : file_jobs(*a);
    }
    if (a->borji_splits < 1) throw InvalidInputError("eval: --borji-splits must be >= 1");
    EvaluationOptions options;
    options.seed = a->seed;
    options.borji_splits = a->borji_splits;
    options.python_off_by_one = a->python_off_by_one;
    std::vector<MeshEvaluation> results;
    results.reserve(jobs.size());
    for (const Job& j : jobs) results.push_back(run_job(j, options));
    std::string label = a->label;
    if (label.empty()) {
      label = fs::path(a->pred).lexically_normal().filename().string();
      if (label.empty())
        label = fs::path(a->pred).lexically_normal().parent_path().filename().string();
      if (!is_dir(a->pred)) label = fs::path(a->pred).stem().string();
    }
    const EvaluationSummary summary = summarize(std::move(results), label);
    nlohmann::json j = evaluation_json(summary);
    j["options"] = {{"seed", a->seed},
                    {"borji_splits", a->borji_splits},
                    {"python_auc_judd", a->python_off_by_one}};
    if (!a->output.empty()) {
      ensure_parent_directory(a->output);
      write_file_atomic(a->output, j.dump(2) + "\n");
    }
    for (const std::string& w : summary.warnings) warn(*a, w);
    if (a->json) {
      std::printf("%s\n", j.dump(2).c_str());
    } else {
      std::printf("%s", text_table(summary).c_str());
    }
    if (a->markdown) {
      std::printf("\n%s", markdown_table({summary}).c_str());
      if (summary.has_areas) {
        std::printf("\narea-weighted:\n%s", markdown_table({summary}, true).c_str());
      }
    }
    if (!a->output.empty() && !a->json) std::printf("wrote %s\n", a->output.c_str());
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(50, add_eval_command);

}  // namespace texsal::cli
