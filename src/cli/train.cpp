// texsal train --dataset ROOT [--split FILE] -o RUNDIR [--config cfg.json] [--resume] ...
// Trains the network (nn/trainer.h) with a progress bar per epoch, a metrics log, a PNG of the
// training curves, checkpoints, and the test evaluation in the paper's layout at the end.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/canvas.h"
#include "cli/commands.h"
#include "cli/figure.h"
#include "cli/progress.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/face_values.h"
#ifdef TEXSAL_WITH_TORCH
#include "texsal/nn/trainer.h"
#endif

namespace texsal::cli {

namespace {

#ifdef TEXSAL_WITH_TORCH

struct TrainArgs {
  nn::TrainOptions o;
  std::string config;
  std::vector<std::string> without;
  bool nearest = false;
  bool no_rotation = false;
  bool paper_schedule = false;
  std::string recipe;  ///< "" = published for texmeshnet, paper for the comparison models
  bool quiet = false;
  int stop_after_epoch = 0;  ///< hidden test hook: end like a kill once epoch K is saved (0: never)
};

// The end of a process killed right after an epoch (the resume test's kill, made exact): SIGKILL
// on itself rather than exit() or _Exit(), so that as under a real kill no destructor, atexit
// handler or stdio flush runs, nothing can catch it, and the parent sees a SIGKILL status.
[[noreturn]] void die_as_if_killed() {
  std::raise(SIGKILL);
  std::_Exit(128 + SIGKILL);  // not reached: SIGKILL cannot be caught or ignored
}

// --config cfg.json: the long option names with '_' or '-' as keys; the command line wins.
void apply_config(const std::string& path, TrainArgs* a, const CLI::App& cmd) {
  nlohmann::json j;
  try {
    std::ifstream in(path);
    if (!in) throw IOError(path + ": cannot read the config file");
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(path + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw InvalidInputError(path + ": the config must be a JSON object");
  nn::TrainOptions& o = a->o;
  for (auto& [raw_key, v] : j.items()) {
    std::string key = raw_key;
    for (char& c : key)
      if (c == '_') c = '-';
    if (cmd.count("--" + key) > 0) continue;  // given on the command line
    try {
      if (key == "epochs")
        o.epochs = v.get<int>();
      else if (key == "lr")
        o.lr = v.get<double>();
      else if (key == "weight-decay")
        o.weight_decay = v.get<double>();
      else if (key == "schedule")
        o.schedule = v.get<std::string>();
      else if (key == "cosine-t-max")
        o.cosine_t_max = v.get<int>();
      else if (key == "step-size")
        o.step_size = v.get<int>();
      else if (key == "step-gamma")
        o.step_gamma = v.get<double>();
      else if (key == "batch")
        o.batch_size = v.get<int>();
      else if (key == "kld-weight")
        o.kld_weight = v.get<double>();
      else if (key == "no-rotation")
        a->no_rotation = v.get<bool>();
      else if (key == "paper-schedule")
        a->paper_schedule = v.get<bool>();
      else if (key == "texture-norm")
        o.texture_normalization = v.get<std::string>();
      else if (key == "texture-size")
        o.texture_size = v.get<int>();
      else if (key == "validation-fraction")
        o.validation_fraction = v.get<double>();
      else if (key == "checkpoint-every")
        o.checkpoint_every = v.get<int>();
      else if (key == "seed")
        o.seed = v.get<uint64_t>();
      else if (key == "stage")
        o.network.stage = v.get<std::string>();
      else if (key == "model")
        o.network.model = v.get<std::string>();
      else if (key == "point-features")
        o.network.point_features = v.get<std::string>();
      else if (key == "recipe")
        ;  // read before the other settings (apply_recipe)
      else if (key == "without")
        a->without = v.get<std::vector<std::string>>();
      else if (key == "nearest")
        a->nearest = v.get<bool>();
      else if (key == "width")
        o.network.width = v.get<double>();
      else if (key == "depth")
        o.network.depth = v.get<int>();
      else if (key == "split")
        o.dataset.split_file = v.get<std::string>();
      else if (key == "condition")
        o.dataset.condition = v.get<std::string>();
      else if (key == "target-condition")
        o.dataset.target_condition = v.get<std::string>();
      else if (key == "label")
        o.label = v.get<std::string>();
      else if (key == "max-steps")
        o.max_steps_per_epoch = v.get<int>();
      else
        throw InvalidInputError(path + ": unknown setting '" + raw_key + "'");
    } catch (const nlohmann::json::exception& e) {
      throw InvalidInputError(path + ": setting '" + raw_key + "' has the wrong type (" + e.what() +
                              ")");
    }
  }
}

void apply_ablations(TrainArgs* a) {
  nn::NetworkConfig& n = a->o.network;
  for (const std::string& w : a->without) {
    if (w == "texture")
      n.stage = "geometry";
    else if (w == "spatial")
      n.spatial = false;
    else if (w == "shape")
      n.shape = false;
    else if (w == "structural")
      n.structural = false;
    else if (w == "aggregation")
      n.aggregation = false;
    else if (w == "latent-code" || w == "latent_code")
      n.latent_code = false;
    else if (w == "grid-expand" || w == "grid_expand")
      n.grid_expand = false;
    else
      throw InvalidInputError("--without " + w +
                              ": use texture, spatial, shape, structural, aggregation, "
                              "latent-code or grid-expand");
  }
  if (a->nearest) n.bilinear = false;
  if (a->no_rotation) a->o.augment_rotation = false;
  if (a->paper_schedule) {
    a->o.schedule = "step";
    a->o.epochs = 250;
    a->o.kld_weight = 0;
  }
}

// Training curves: train loss (blue) and validation SE (orange) on a log scale, validation CC
// (green) on a linear [0,1] scale at the right; the best epoch marked.
std::vector<uint8_t> render_curves(const std::vector<nn::EpochRecord>& h) {
  const int W = 900, H = 500, left = 90, right = 70, top = 50, bottom = 60;
  Canvas cv(W, H);
  const Rgb black{0, 0, 0}, grid{225, 225, 225}, blue{31, 119, 180}, orange{255, 127, 14},
      green{44, 160, 44}, grey{120, 120, 120};
  double lo = 1e300, hi = -1e300;
  for (const auto& r : h) {
    for (double v : {r.train_loss, r.has_validation ? r.val_se : r.train_loss}) {
      if (v > 0) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  if (!(lo < hi)) {
    lo = lo > 0 && lo < 1e300 ? lo / 2 : 1e-3;
    hi = lo * 4;
  }
  const double llo = std::floor(std::log10(lo)), lhi = std::ceil(std::log10(hi));
  const int first = h.empty() ? 1 : h.front().epoch, last = h.empty() ? 1 : h.back().epoch;
  auto xpix = [&](int e) {
    return left + (last > first ? (e - first) * (W - left - right) / (last - first) : 0);
  };
  auto ylog = [&](double v) {
    const double t = (std::log10(std::max(v, 1e-300)) - llo) / std::max(1.0, lhi - llo);
    return top + static_cast<int>(std::lround((1 - t) * (H - top - bottom)));
  };
  auto ylin = [&](double v) {
    return top + static_cast<int>(std::lround((1 - std::clamp(v, 0.0, 1.0)) * (H - top - bottom)));
  };
  for (double d = llo; d <= lhi; ++d) {
    cv.rect(left, ylog(std::pow(10, d)), W - right, ylog(std::pow(10, d)), grid);
    char label[16];
    std::snprintf(label, sizeof label, "1E%d", static_cast<int>(d));
    cv.text(left - Canvas::text_width(label, 2) - 8, ylog(std::pow(10, d)) - 5, label, 2, black);
  }
  cv.rect(left, top, left + 1, H - bottom, black);
  cv.rect(W - right, top, W - right + 1, H - bottom, green);
  cv.rect(left, H - bottom, W - right, H - bottom + 1, black);
  cv.text(W - right + 8, ylin(1) - 5, "1", 2, green);
  cv.text(W - right + 8, ylin(0.5) - 5, "0.5", 2, green);
  cv.text(W - right + 8, ylin(0) - 5, "0", 2, green);
  cv.text(left, H - bottom + 12, std::to_string(first), 2, black);
  const std::string last_s = std::to_string(last);
  cv.text(W - right - Canvas::text_width(last_s, 2), H - bottom + 12, last_s, 2, black);
  cv.text(W / 2 - 30, H - bottom + 30, "EPOCH", 3, black);
  cv.text(left, 12, "TRAIN LOSS", 3, blue);
  cv.text(left + 200, 12, "VAL SE", 3, orange);
  cv.text(left + 340, 12, "VAL CC", 3, green);
  for (size_t i = 0; i < h.size(); ++i) {
    if (h[i].best) {
      for (int y = top; y < H - bottom; y += 8)
        cv.rect(xpix(h[i].epoch), y, xpix(h[i].epoch), y + 3, grey);
    }
  }
  for (size_t i = 0; i + 1 < h.size() || (h.size() == 1 && i == 0); ++i) {
    const auto& a = h[i];
    const auto& b = h.size() == 1 ? h[0] : h[i + 1];
    cv.line(xpix(a.epoch), ylog(a.train_loss), xpix(b.epoch), ylog(b.train_loss), blue);
    if (a.has_validation && b.has_validation) {
      cv.line(xpix(a.epoch), ylog(a.val_se), xpix(b.epoch), ylog(b.val_se), orange);
      cv.line(xpix(a.epoch), ylin(a.val_cc), xpix(b.epoch), ylin(b.val_cc), green);
    }
    if (h.size() == 1) break;
  }
  return cv.encode_png();
}

// The recipe's settings for every option that the command line does not give; --config and
// --paper-schedule are applied after it. "published": the published training configuration
// (TrainOptions' defaults). "paper": the paper's "Implementation Details" for the comparison
// models: L1 loss, AdamW lr 1e-3, x0.1 every 50 epochs, 250 epochs.
void apply_recipe(TrainArgs* a, const CLI::App& cmd) {
  std::string recipe = a->recipe;
  if (recipe.empty() && !a->config.empty()) {
    std::ifstream in(a->config);
    try {
      const nlohmann::json j = nlohmann::json::parse(in);
      if (j.is_object() && j.contains("recipe")) recipe = j["recipe"].get<std::string>();
      if (cmd.count("--model") == 0 && j.is_object() && j.contains("model"))
        a->o.network.model = j["model"].get<std::string>();
    } catch (const nlohmann::json::exception&) {
      // apply_config reports it
    }
  }
  if (recipe.empty()) recipe = a->o.network.model == "texmeshnet" ? "published" : "paper";
  if (recipe != "published" && recipe != "paper") {
    throw InvalidInputError("--recipe " + recipe + ": use published or paper");
  }
  if (recipe == "published") return;
  nn::TrainOptions& o = a->o;
  auto unset = [&](const char* flag) { return cmd.count(flag) == 0; };
  if (unset("--epochs")) o.epochs = 250;
  if (unset("--lr")) o.lr = 1e-3;
  if (unset("--schedule")) o.schedule = "step";
  if (unset("--step-size")) o.step_size = 50;
  if (unset("--step-gamma")) o.step_gamma = 0.1;
  if (unset("--kld-weight")) o.kld_weight = 0;
}

// RUNDIR/test_figure.png: the best model's prediction under the ground truth, for the first
// kFigureMeshes meshes of the test split (results.json's test_items), two opposite views each.
void write_test_figure(const std::string& run) {
  constexpr size_t kFigureMeshes = 4;
  const nlohmann::json results =
      nlohmann::json::parse(std::ifstream(std::filesystem::path(run) / "results.json"));
  std::vector<Image> parts;
  for (const nlohmann::json& item : results["test_items"]) {
    if (parts.size() == kFigureMeshes) break;
    const std::string name = item["name"];
    const TexturedMesh mesh = load_mesh(item["mesh"].get<std::string>());
    const std::vector<float> gt = read_face_values(item["target"], mesh.num_faces());
    const std::vector<float> pred = read_face_values(
        (std::filesystem::path(run) / "test_predictions" / (name + ".csv")).string(),
        mesh.num_faces());
    FigureOptions fo;
    fo.render.width = fo.render.height = 240;
    fo.render.mode = render::Shading::kHeat;
    fo.views = 2;
    const render::Renderer renderer(mesh);
    parts.push_back(compose_figure(
        renderer, {{name + " ground truth", &gt}, {name + " prediction", &pred}}, fo));
  }
  const std::vector<uint8_t> png = encode_png(stack_vertically(parts, {255, 255, 255}));
  write_file_atomic((std::filesystem::path(run) / "test_figure.png").string(), png.data(),
                    png.size());
}

void run_train(TrainArgs& a, const CLI::App& cmd) {
  apply_recipe(&a, cmd);
  if (!a.config.empty()) apply_config(a.config, &a, cmd);
  apply_ablations(&a);
  nn::TrainOptions& o = a.o;
  const std::string run = o.run_dir;
  const std::string curves = (std::filesystem::path(run) / "curves.png").string();
  std::unique_ptr<Progress> pre, bar;
  nn::TrainCallbacks cb;
  cb.warn = [&](const std::string& m) { std::fprintf(stderr, "texsal: warning: %s\n", m.c_str()); };
  cb.preprocess = [&](int done, int total, const std::string& name, bool cached) {
    if (a.quiet) return;
    if (!pre) pre = std::make_unique<Progress>("preprocess", total, true);
    pre->step(name + (cached ? " (cached)" : ""));
    if (done == total) pre->finish();
  };
  std::vector<nn::EpochRecord> history;
  cb.step = [&](int epoch, int step, int steps, double loss) {
    if (a.quiet) return;
    if (step == 1) {
      bar = std::make_unique<Progress>(
          "epoch " + std::to_string(epoch) + "/" + std::to_string(o.epochs), steps, !a.quiet);
    }
    char what[64];
    std::snprintf(what, sizeof what, "loss %.4f", loss);
    bar->step(what);
    if (step == steps) bar->finish();
  };
  cb.epoch = [&](const nn::EpochRecord& r) {
    // nn::train calls this once the epoch's checkpoints, log and resume state are on disk.
    if (a.stop_after_epoch > 0 && r.epoch == a.stop_after_epoch) die_as_if_killed();
    history.push_back(r);
    char line[256];
    int n = std::snprintf(line, sizeof line, "epoch %d/%d  lr %.3g  loss %.4f (L1 %.4f, KLD %.4f)",
                          r.epoch, o.epochs, r.lr, r.train_loss, r.train_l1, r.train_kld);
    if (r.has_validation) {
      n += std::snprintf(line + n, sizeof line - n, "  val CC %.3f SIM %.3f KLD %.3f SE %.5f",
                         r.val_cc, r.val_sim, r.val_kld, r.val_se);
    }
    std::snprintf(line + n, sizeof line - n, "  %s%s", format_seconds(r.seconds).c_str(),
                  r.best ? "  best" : "");
    if (!a.quiet) std::fprintf(stderr, "%s\n", line);
    const std::vector<uint8_t> png = render_curves(history);
    write_file_atomic(curves, png.data(), png.size());
  };
  const nn::TrainResult result = nn::train(o, cb);
  if (!result.history.empty() && result.first_epoch > 1) {
    const std::vector<uint8_t> png = render_curves(result.history);
    write_file_atomic(curves, png.data(), png.size());
  }
  std::printf("trained %s on %d meshes (%d validation, %d test), epochs %d-%d, best epoch %d\n",
              o.network.describe().c_str(), result.train_meshes, result.validation_meshes,
              result.test_meshes, result.first_epoch, result.epochs, result.best_epoch);
  if (!result.skipped.empty()) std::printf("skipped %zu bad meshes\n", result.skipped.size());
  if (!result.test.meshes.empty()) {
    std::printf("\ntest split (%zu meshes), best model:\n\n%s\n", result.test.meshes.size(),
                markdown_table({result.test}).c_str());
  }
  if (!result.test.meshes.empty()) write_test_figure(run);
  std::printf("wrote %s/{best.pt,last.pt,metrics.jsonl,curves.png,results.json%s}\n", run.c_str(),
              result.test.meshes.empty() ? "" : ",results.md,test_predictions/,test_figure.png");
}

void add_train_command(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* cmd = app.add_subcommand(
      "train", "Train the saliency network on a dataset (published layout), then test it");
  nn::TrainOptions& o = a->o;
  cmd->add_option("--dataset", o.dataset_root, "Dataset root (MeshFile/, SaliencyMap/, ...)")
      ->required();
  cmd->add_option("--split", o.dataset.split_file,
                  "Split list of mesh paths (first 80 % train, rest test; or [train]/[val]/[test] "
                  "sections)");
  cmd->add_option("--condition", o.dataset.condition, "Only meshes of MeshFile/<condition>");
  cmd->add_option("--target-condition", o.dataset.target_condition,
                  "SaliencyMap/<folder> of the targets (the published code: non_texture)");
  cmd->add_option("-o,--output", o.run_dir, "Run folder (checkpoints, logs, results)")->required();
  cmd->add_option("--config", a->config, "JSON file of settings (keys: the long option names)");
  cmd->add_flag("--resume", o.resume, "Continue the run in -o at its last completed epoch");
  cmd->add_option("--seed", o.seed, "Seed of initialisation, batches, rotations, validation split")
      ->capture_default_str();
  cmd->add_option("--epochs", o.epochs, "Epochs (published: 149)")->capture_default_str();
  cmd->add_option("--lr", o.lr, "AdamW learning rate")->capture_default_str();
  cmd->add_option("--weight-decay", o.weight_decay, "AdamW weight decay")->capture_default_str();
  cmd->add_option("--schedule", o.schedule, "cosine (published code) or step (paper)")
      ->capture_default_str();
  cmd->add_option("--cosine-t-max", o.cosine_t_max, "Cosine period in epochs")
      ->capture_default_str();
  cmd->add_option("--step-size", o.step_size, "Step schedule: epochs per decay")
      ->capture_default_str();
  cmd->add_option("--step-gamma", o.step_gamma, "Step schedule: factor per decay")
      ->capture_default_str();
  cmd->add_flag("--paper-schedule", a->paper_schedule,
                "The paper's text: x0.1 every 50 epochs, 250 epochs, L1 loss only");
  cmd->add_option("--batch", o.batch_size, "Meshes per step (any face counts)")
      ->capture_default_str();
  cmd->add_option("--kld-weight", o.kld_weight, "Loss = L1 + w KLD")->capture_default_str();
  cmd->add_flag("--no-rotation", a->no_rotation, "No random rotation augmentation");
  cmd->add_option("--texture-norm", o.texture_normalization,
                  "imagenet (train and inference), published (train only), none")
      ->capture_default_str();
  cmd->add_option("--texture-size", o.texture_size, "Texture's shorter side (published 1024)")
      ->capture_default_str();
  cmd->add_option("--model", o.network.model,
                  "texmeshnet (the published network), pointnet, pointnet2-ssg, pointnet2-msg, "
                  "sal3d, meshnet or meshnet++ (docs/models.md)")
      ->capture_default_str();
  cmd->add_option("--recipe", a->recipe,
                  "published (texmeshnet's default: the published configuration) or paper (the "
                  "comparison models' default: L1, AdamW 1e-3, x0.1 every 50 of 250 epochs); "
                  "flags given override it");
  cmd->add_option("--point-features", o.network.point_features,
                  "Point models' inputs: normal (xyz + normal) or xyz")
      ->capture_default_str();
  cmd->add_option("--stage", o.network.stage, "Input stage: geometry, color or texture")
      ->capture_default_str();
  cmd->add_option("--without", a->without,
                  "Ablations: texture, spatial, shape, structural, aggregation, latent-code, "
                  "grid-expand")
      ->delimiter(',');
  cmd->add_flag("--nearest", a->nearest, "Nearest instead of bilinear texture sampling");
  cmd->add_option("--width", o.network.width, "Channel width multiplier")->capture_default_str();
  cmd->add_option("--depth", o.network.depth, "Mesh convolution blocks")->capture_default_str();
  cmd->add_option("--validation-fraction", o.validation_fraction,
                  "Training meshes held out for model selection")
      ->capture_default_str();
  cmd->add_option("--checkpoint-every", o.checkpoint_every, "Epochs between checkpoints")
      ->capture_default_str();
  cmd->add_option("--cache", o.cache_dir, "Preprocessing cache folder (default RUNDIR/cache)");
  cmd->add_option("--label", o.label, "Row label of the results table");
  cmd->add_option("--device", o.device, "cpu, cuda or cuda:N")->capture_default_str();
  cmd->add_option("--threads", o.threads, "Threads (0 = all cores)");
  cmd->add_option("--gpus", o.gpus, "CUDA devices for data parallelism (with --device cuda)")
      ->check(CLI::Range(1, 64));
  cmd->add_flag("--skip-bad", o.skip_bad, "Leave out meshes that fail to load or lack a map");
  cmd->add_flag("--allow-degenerate", o.allow_degenerate, "Accept zero-area faces");
  cmd->add_option("--max-steps", o.max_steps_per_epoch, "Steps per epoch at most (smoke runs)");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress output");
  cmd->add_option("--stop-after-epoch", a->stop_after_epoch,
                  "Tests: end as if killed (SIGKILL) once epoch K is saved")
      ->group("");  // hidden from --help
  cmd->callback([a, cmd]() { run_train(*a, *cmd); });
}

#else

void add_train_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("train", "Train the saliency network (needs LibTorch)");
  cmd->allow_extras();
  cmd->callback([]() { run_network_binary("train"); });
}

#endif

}  // namespace

TEXSAL_REGISTER_COMMAND(55, add_train_command);

}  // namespace texsal::cli
