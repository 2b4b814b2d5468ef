// Training the network in C++ (issue 4): the published set-up by default (AdamW lr 1e-3, weight
// decay 5e-4, cosine schedule T_max 150 over the published 149 epochs, batch 4, L1 + 0.2 KLD,
// random Euler rotations), the paper's stated schedule as an option, model selection on a
// validation part of the training split (never on the test split), atomic checkpoints in the
// published format, exact resume, and the test evaluation in the paper's layout at the end.
// Torch-free interface; the implementation is the only part that includes LibTorch.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "texsal/nn/network_config.h"
#include "texsal/saliency/dataset.h"
#include "texsal/saliency/evaluation.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::nn {

struct TrainOptions {
  std::string dataset_root;
  DatasetOptions dataset;
  std::string run_dir;
  NetworkConfig network;

  int epochs = 149;  ///< the published range(1, 150)
  double lr = 1e-3;
  double weight_decay = 5e-4;
  /// "cosine": lr_e = lr/2 (1 + cos(pi (e-1) / cosine_t_max)) (the published config);
  /// "step": lr x step_gamma every step_size epochs (the paper's text).
  std::string schedule = "cosine";
  int cosine_t_max = 150;
  int step_size = 50;
  double step_gamma = 0.1;
  int batch_size = 4;
  double kld_weight = 0.2;  ///< the paper's text: 0 (L1 only)
  bool augment_rotation = true;
  /// "imagenet": ImageNet mean/std at training and inference (recorded in the checkpoint);
  /// "published": at training only, as the published code (its train/test mismatch);
  /// "none": never.
  std::string texture_normalization = "imagenet";
  int texture_size = 1024;
  /// Fraction of the training split held out for model selection (unless the split file has a
  /// [val] section). 0: no validation, the last epoch is kept.
  double validation_fraction = 0.1;
  int checkpoint_every = 50;  ///< epochs between RUNDIR/checkpoints/epoch_N.pt (0: none)
  bool resume = false;
  uint64_t seed = 0;
  int threads = 0;  ///< 0: hardware threads
  std::string device = "cpu";
  /// CUDA devices to split each batch over (data parallelism as the published nn.DataParallel;
  /// --device cuda selects device 0). 1: none.
  int gpus = 1;
  bool skip_bad = false;          ///< leave out meshes that fail to load or have a bad CSV
  bool allow_degenerate = false;  ///< zero-area faces get zero normals instead of an error
  std::string cache_dir;          ///< "" = RUNDIR/cache
  std::string label;              ///< the results table's row; "" = the network's stage
  /// Training steps per epoch limit (0: all batches); for smoke runs.
  int max_steps_per_epoch = 0;
};

struct EpochRecord {
  int epoch = 0;
  double lr = 0;
  double train_loss = 0, train_l1 = 0, train_kld = 0;
  /// Validation means (CC, SIM, KLD, pooled SE); `has_validation` false: none held out.
  bool has_validation = false;
  double val_cc = 0, val_sim = 0, val_kld = 0, val_se = 0;
  double seconds = 0;
  bool best = false;
};

struct TrainCallbacks {
  std::function<void(const std::string&)> warn;
  /// Preprocessing: `done` of `total` meshes, and whether it came from the cache.
  std::function<void(int done, int total, const std::string& name, bool cached)> preprocess;
  /// One optimisation step of an epoch.
  std::function<void(int epoch, int step, int steps, double loss)> step;
  /// A finished epoch, called once its checkpoints, RUNDIR/metrics.jsonl and resume state are on
  /// disk: a process that ends inside it (killed, or `texsal train --stop-after-epoch`) resumes
  /// at the next epoch.
  std::function<void(const EpochRecord&)> epoch;
};

struct TrainResult {
  int first_epoch = 1;  ///< > 1 after --resume
  int epochs = 0;
  int best_epoch = 0;
  std::vector<EpochRecord> history;  ///< every epoch of the run, resumed ones included
  std::vector<std::string> skipped;  ///< "<file>: <reason>" for meshes left out (--skip-bad)
  int train_meshes = 0, validation_meshes = 0, test_meshes = 0;
  EvaluationSummary test;  ///< the best model on the test split (empty without a test split)
  std::string best_checkpoint;
};

/// Trains. Writes RUNDIR/metrics.jsonl (one JSON object per epoch), RUNDIR/best.pt,
/// RUNDIR/last.pt (+ RUNDIR/state/ for --resume), RUNDIR/checkpoints/epoch_N.pt,
/// RUNDIR/test_predictions/<name>.csv, RUNDIR/results.json and RUNDIR/results.md; every file
/// atomically. Every mesh is loaded and checked before the first step: a mesh that fails to load,
/// a missing CSV or one of the wrong length stops the run naming the file, or with skip_bad is
/// left out with a warning. Throws InvalidInputError / IOError.
TrainResult train(const TrainOptions& options, const TrainCallbacks& callbacks = {});

/// The learning rate of epoch e (1-based) under the options' schedule.
double learning_rate(const TrainOptions& options, int epoch);

/// Timing of one training step (forward + backward + AdamW) at batch 1 on the given inputs, for
/// the benchmark: seconds of each of `repeats` steps after one warm-up step.
struct StepTimings {
  std::vector<double> steps;
  double forward = 0, backward = 0, optimizer = 0;  ///< of the last step
};
StepTimings time_training_step(const NetworkInputs& inputs, const std::vector<float>& target,
                               const NetworkConfig& network, int repeats, int threads = 0);

/// Any model's costs on one mesh, for bench/models_bench: its per-mesh preprocessing, an
/// inference forward (eval mode, no gradients) and a training step (forward + backward + AdamW,
/// train mode, L1 loss), seconds of each of `repeats` runs after one warm-up; and its trainable
/// parameter count.
struct ModelTimings {
  std::vector<double> prepare, inference, step;
  int64_t parameters = 0;
};
ModelTimings time_model(const NetworkInputs& inputs, const std::vector<float>& target,
                        const NetworkConfig& network, int repeats, int threads = 0);

}  // namespace texsal::nn
