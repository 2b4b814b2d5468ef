#include "texsal/nn/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <sstream>
#include <thread>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/nn/checkpoint.h"
#include "texsal/nn/model.h"
#include "texsal/nn/network.h"
#include "texsal/nn/training_data.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal::nn {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr double kPi = 3.14159265358979323846;
// The published KLD's eps: sys.float_info.epsilon, in float32 arithmetic.
constexpr double kKldEps = 2.220446049250313e-16;

// A seeded generator per (seed, purpose, epoch): the batches and rotations of an epoch do not
// depend on earlier epochs, so a resumed run draws exactly what the uninterrupted one drew.
std::mt19937_64 rng_for(uint64_t seed, uint64_t purpose, uint64_t epoch) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                    static_cast<uint32_t>(purpose), static_cast<uint32_t>(epoch)};
  return std::mt19937_64(seq);
}

// p <- p R (row vectors, pytorch3d's convention), R = Rz Ry Rx with uniform Euler angles.
std::array<float, 9> random_rotation(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 2 * kPi);
  const double x = u(rng), y = u(rng), z = u(rng);
  const double cx = std::cos(x), sx = std::sin(x), cy = std::cos(y), sy = std::sin(y),
               cz = std::cos(z), sz = std::sin(z);
  const double rx[9] = {1, 0, 0, 0, cx, -sx, 0, sx, cx};
  const double ry[9] = {cy, 0, sy, 0, 1, 0, -sy, 0, cy};
  const double rz[9] = {cz, -sz, 0, sz, cz, 0, 0, 0, 1};
  double ryx[9], r[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      ryx[i * 3 + j] = 0;
      for (int k = 0; k < 3; ++k) ryx[i * 3 + j] += ry[i * 3 + k] * rx[k * 3 + j];
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      r[i * 3 + j] = 0;
      for (int k = 0; k < 3; ++k) r[i * 3 + j] += rz[i * 3 + k] * ryx[k * 3 + j];
    }
  std::array<float, 9> out;
  for (int i = 0; i < 9; ++i) out[i] = static_cast<float>(r[i]);
  return out;
}

// Row vector v (3 floats) times R.
void rotate_row(const float* v, const std::array<float, 9>& r, float* out) {
  for (int j = 0; j < 3; ++j) out[j] = v[0] * r[j] + v[1] * r[3 + j] + v[2] * r[6 + j];
}

// The per-face geometry of the rotated mesh, renormalised as the published dataset does after its
// rotation (bounding-box centre to the origin, farthest vertex at radius 1). Rotating the
// normalised mesh and normalising again gives the same result as rotating the raw one.
FaceGeometry rotated_geometry(const NetworkInputs& in, const std::array<float, 9>& r) {
  const size_t f = static_cast<size_t>(in.num_faces), v = in.positions.size() / 3;
  std::vector<float> p(in.positions.size());
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < v; ++i) {
    rotate_row(&in.positions[3 * i], r, &p[3 * i]);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], static_cast<double>(p[3 * i + k]));
      hi[k] = std::max(hi[k], static_cast<double>(p[3 * i + k]));
    }
  }
  double c[3], r2 = 0;
  for (int k = 0; k < 3; ++k) c[k] = (lo[k] + hi[k]) / 2;
  for (size_t i = 0; i < v; ++i) {
    double d = 0;
    for (int k = 0; k < 3; ++k) d += (p[3 * i + k] - c[k]) * (p[3 * i + k] - c[k]);
    r2 = std::max(r2, d);
  }
  const double inv = r2 > 0 ? 1.0 / std::sqrt(r2) : 1.0;
  FaceGeometry g;
  g.centers.resize(3 * f);
  g.normals.resize(3 * f);
  g.corners.resize(9 * f);
  for (size_t i = 0; i < f; ++i) {
    float t[3];
    rotate_row(&in.centers[3 * i], r, t);
    for (int k = 0; k < 3; ++k) g.centers[3 * i + k] = static_cast<float>((t[k] - c[k]) * inv);
    rotate_row(&in.normals[3 * i], r, &g.normals[3 * i]);
    for (int q = 0; q < 3; ++q) {
      rotate_row(&in.corners[9 * i + 3 * q], r, t);
      for (int k = 0; k < 3; ++k) g.corners[9 * i + 3 * q + k] = static_cast<float>(t[k] * inv);
    }
  }
  return g;
}

// One packed batch (NetInputs::segments) of samples and their targets; rotations when `rng` is
// given.
using Preps = std::vector<std::shared_ptr<const ModelPrep>>;

ModelBatch make_batch(const std::vector<const TrainingSample*>& samples, const Preps& preps,
                      const NetworkConfig& net, bool normalize_texture, std::mt19937_64* rng,
                      torch::Tensor* target) {
  std::vector<const NetworkInputs*> inputs;
  std::vector<FaceGeometry> rotated;
  std::vector<torch::Tensor> targets;
  for (const TrainingSample* s : samples) {
    inputs.push_back(&s->inputs);
    if (rng) rotated.push_back(rotated_geometry(s->inputs, random_rotation(*rng)));
    if (target)
      targets.push_back(torch::from_blob(const_cast<float*>(s->target.data()),
                                         {s->inputs.num_faces}, torch::kFloat32)
                            .clone());
  }
  if (target) *target = torch::cat(targets).unsqueeze(0);
  return pack_model_batch(inputs, net, normalize_texture, preps, rng ? &rotated : nullptr);
}

struct Loss {
  torch::Tensor total, l1, kld;
};

// L1 over all faces of the batch (the published mean over B x F) + w x the batch mean of the
// per-mesh KLD (docs/reference-network.md section 5), float32 as the published code.
Loss compute_loss(const torch::Tensor& pred, const torch::Tensor& target,
                  const std::vector<int64_t>& segments, double kld_weight) {
  Loss l;
  l.l1 = (pred - target).abs().mean();
  const std::vector<torch::Tensor> ps = pred.split_with_sizes(segments, 1);
  const std::vector<torch::Tensor> gs = target.split_with_sizes(segments, 1);
  torch::Tensor kld = torch::zeros({}, pred.options());
  for (size_t i = 0; i < ps.size(); ++i) {
    // Comparison models' outputs are not bounded below: the KLD sees them clamped at 0 (the
    // published network's sigmoid output is unchanged by it).
    const torch::Tensor pc = ps[i].clamp_min(0);
    const torch::Tensor p = pc / pc.sum();
    const torch::Tensor g = gs[i] / gs[i].sum();
    kld = kld + (g * torch::log(kKldEps + g / (p + kKldEps))).sum();
  }
  l.kld = kld / static_cast<double>(ps.size());
  l.total = kld_weight != 0 ? l.l1 + kld_weight * l.kld : l.l1;
  return l;
}

// ---- samples --------------------------------------------------------------------------------

// The samples of a run. Kept in memory while they fit in `budget` bytes, reloaded from the
// preprocessing cache otherwise.
class SampleStore {
 public:
  SampleStore(const SampleCache* cache, size_t budget) : cache_(cache), budget_(budget) {}
  void add(const DatasetItem& item, TrainingSample sample,
           std::shared_ptr<const ModelPrep> prep = nullptr) {
    const size_t bytes = sample_bytes(sample);
    items_.push_back(item);
    preps_.push_back(std::move(prep));
    if (used_ + bytes <= budget_) {
      used_ += bytes;
      resident_.push_back(std::make_shared<TrainingSample>(std::move(sample)));
    } else {
      resident_.push_back(nullptr);
    }
  }
  std::shared_ptr<const TrainingSample> get(size_t i) const {
    if (resident_[i]) return resident_[i];
    return std::make_shared<TrainingSample>(cache_->load(items_[i]));
  }
  size_t size() const { return items_.size(); }
  const DatasetItem& item(size_t i) const { return items_[i]; }
  /// The model's preprocessing of sample i (always in memory; nullptr when it has none).
  const std::shared_ptr<const ModelPrep>& prep(size_t i) const { return preps_[i]; }

 private:
  static size_t sample_bytes(const TrainingSample& s) {
    const NetworkInputs& in = s.inputs;
    return 4 * (in.centers.size() + in.normals.size() + in.corners.size() + in.uv_grid.size() +
                in.texture.size() + in.colors.size() + in.positions.size() + in.areas.size() +
                s.target.size() + s.fixations.size()) +
           8 * (in.neighbors.size() + in.ring_1.size() + in.ring_2.size() + in.ring_3.size());
  }
  const SampleCache* cache_;
  size_t budget_, used_ = 0;
  std::vector<DatasetItem> items_;
  std::vector<std::shared_ptr<const ModelPrep>> preps_;
  std::vector<std::shared_ptr<TrainingSample>> resident_;
};

// ---- files ------------------------------------------------------------------------------------

std::string checkpoint_record(const TrainOptions& o, int epoch) {
  nlohmann::json j;
  j["format"] = "texsal-checkpoint";
  j["version"] = 1;
  j["model"] = o.network.model;
  j["stage"] = o.network.stage;
  j["network"] = nlohmann::json::parse(o.network.to_json());
  j["imagenet_normalize"] = o.texture_normalization == "imagenet";
  j["texture_normalization_at_training"] = o.texture_normalization != "none";
  j["texture_size"] = o.texture_size;
  j["epoch"] = epoch;
  return j.dump(2);
}

void save_model(const SaliencyModel& net, const TrainOptions& o, int epoch,
                const std::string& path) {
  // The published network's files keep DataParallel's "module." prefix (as the published
  // training script saves them); the comparison models' use their reference code's plain names.
  StateDict dict = state_dict_of(*net, o.network.model == "texmeshnet" ? "module." : "");
  dict.extra_records["texsal.json"] = checkpoint_record(o, epoch);
  ensure_parent_directory(path);
  write_torch_state_dict(path, dict);
}

// Everything that must be equal for --resume to continue the same run.
std::string fingerprint(const TrainOptions& o) {
  nlohmann::json j;
  j["network"] = nlohmann::json::parse(o.network.to_json());
  j["epochs"] = o.epochs;
  j["lr"] = o.lr;
  j["weight_decay"] = o.weight_decay;
  j["schedule"] = o.schedule;
  j["cosine_t_max"] = o.cosine_t_max;
  j["step_size"] = o.step_size;
  j["step_gamma"] = o.step_gamma;
  j["batch_size"] = o.batch_size;
  j["kld_weight"] = o.kld_weight;
  j["augment_rotation"] = o.augment_rotation;
  j["texture_normalization"] = o.texture_normalization;
  j["texture_size"] = o.texture_size;
  j["validation_fraction"] = o.validation_fraction;
  j["seed"] = o.seed;
  j["gpus"] = o.gpus;
  j["max_steps_per_epoch"] = o.max_steps_per_epoch;
  return j.dump();
}

nlohmann::json epoch_json(const EpochRecord& r) {
  nlohmann::json j = {{"epoch", r.epoch},
                      {"lr", r.lr},
                      {"train_loss", r.train_loss},
                      {"train_l1", r.train_l1},
                      {"train_kld", r.train_kld},
                      {"seconds", r.seconds},
                      {"best", r.best}};
  if (r.has_validation) {
    j["val_cc"] = r.val_cc;
    j["val_sim"] = r.val_sim;
    j["val_kld"] = r.val_kld;
    j["val_se"] = r.val_se;
  }
  return j;
}

EpochRecord epoch_from_json(const nlohmann::json& j) {
  EpochRecord r;
  r.epoch = j.at("epoch").get<int>();
  r.lr = j.at("lr").get<double>();
  r.train_loss = j.at("train_loss").get<double>();
  r.train_l1 = j.at("train_l1").get<double>();
  r.train_kld = j.at("train_kld").get<double>();
  r.seconds = j.at("seconds").get<double>();
  r.best = j.at("best").get<bool>();
  r.has_validation = j.contains("val_se");
  if (r.has_validation) {
    r.val_cc = j["val_cc"].get<double>();
    r.val_sim = j["val_sim"].get<double>();
    r.val_kld = j["val_kld"].get<double>();
    r.val_se = j["val_se"].get<double>();
  }
  return r;
}

void write_history(const std::string& path, const std::vector<EpochRecord>& history) {
  std::string text;
  for (const EpochRecord& r : history) text += epoch_json(r).dump() + "\n";
  write_file_atomic(path, text);
}

// ---- the run ----------------------------------------------------------------------------------

struct Run {
  Run(const TrainOptions& options, const TrainCallbacks& callbacks) : o(options), cb(callbacks) {}
  const TrainOptions& o;
  const TrainCallbacks& cb;
  torch::Device device{torch::kCPU};
  SaliencyModel net;
  std::unique_ptr<torch::optim::AdamW> optimizer;
  // Data parallelism over several CUDA devices (TrainOptions::gpus), as the published
  // nn.DataParallel: the batch's meshes split in order over the devices, each replica runs its
  // part with its own BatchNorm statistics, gradients summed on device 0, buffers (BatchNorm
  // running statistics) from device 0's replica. Written without torch/nn/parallel (which
  // Debian's CPU build cannot compile); on CPU builds it is never used.
  std::vector<SaliencyModel> replicas;  ///< devices 1..G-1
  std::vector<torch::Device> replica_devices;

  Loss data_parallel_step(const std::vector<const TrainingSample*>& samples, const Preps& preps,
                          bool normalize, std::mt19937_64* rng) {
    const size_t g = replicas.size() + 1;
    int64_t faces = 0;
    for (const TrainingSample* s : samples) faces += s->inputs.num_faces;
    const double meshes = static_cast<double>(samples.size());
    Loss total{torch::zeros({}), torch::zeros({}), torch::zeros({})};
    // Replicas start from the master's parameters and buffers.
    {
      torch::NoGradGuard no_grad;
      const auto mp = net->parameters(), mb = net->buffers();
      for (SaliencyModel& rep : replicas) {
        const auto rp = rep->parameters(), rb = rep->buffers();
        for (size_t i = 0; i < mp.size(); ++i) rp[i].copy_(mp[i]);
        for (size_t i = 0; i < mb.size(); ++i) rb[i].copy_(mb[i]);
        rep->zero_grad();
        rep->train();
      }
    }
    const size_t per = (samples.size() + g - 1) / g;
    for (size_t k = 0; k < g && k * per < samples.size(); ++k) {
      const std::vector<const TrainingSample*> part(
          samples.begin() + static_cast<std::ptrdiff_t>(k * per),
          samples.begin() + static_cast<std::ptrdiff_t>(std::min(samples.size(), (k + 1) * per)));
      const Preps part_preps(
          preps.begin() + static_cast<std::ptrdiff_t>(k * per),
          preps.begin() + static_cast<std::ptrdiff_t>(std::min(preps.size(), (k + 1) * per)));
      SaliencyModel& model = k == 0 ? net : replicas[k - 1];
      const torch::Device dev = k == 0 ? device : replica_devices[k - 1];
      torch::Tensor target;
      ModelBatch b = make_batch(part, part_preps, o.network, normalize, rng, &target);
      b.net = b.net.to(dev);
      const NetInputs& x = b.net;
      target = target.to(dev);
      const torch::Tensor pred = model->forward_batch(b);
      // This part's share of the batch loss: L1 over all faces of the batch, KLD over its meshes.
      const Loss l = compute_loss(pred, target, x.segments, o.kld_weight);
      const double part_faces = static_cast<double>(target.numel());
      torch::Tensor share = l.l1 * (part_faces / faces) +
                            o.kld_weight * l.kld * (static_cast<double>(part.size()) / meshes);
      const torch::Tensor reg = model->regularization_loss();
      if (reg.defined()) share = share + reg * (static_cast<double>(part.size()) / meshes);
      share.backward();
      total.total = total.total + share.detach().to(torch::kCPU);
      total.l1 = total.l1 + (l.l1 * (part_faces / faces)).detach().to(torch::kCPU);
      total.kld = total.kld +
                  (l.kld * (static_cast<double>(part.size()) / meshes)).detach().to(torch::kCPU);
    }
    torch::NoGradGuard no_grad;
    const auto mp = net->parameters();
    for (SaliencyModel& rep : replicas) {
      const auto rp = rep->parameters();
      for (size_t i = 0; i < mp.size(); ++i) {
        if (!rp[i].grad().defined()) continue;
        if (!mp[i].grad().defined()) mp[i].mutable_grad() = torch::zeros_like(mp[i]);
        mp[i].mutable_grad().add_(rp[i].grad().to(device));
      }
    }
    return total;
  }

  void warn(const std::string& m) const {
    if (cb.warn) cb.warn(m);
  }

  std::vector<float> predict(const TrainingSample& s,
                             const std::shared_ptr<const ModelPrep>& prep) {
    torch::NoGradGuard no_grad;
    net->eval();
    ModelBatch b = make_batch({&s}, {prep}, o.network, o.texture_normalization == "imagenet",
                              nullptr, nullptr);
    if (!device.is_cpu()) b.net = b.net.to(device);
    torch::Tensor out = net->forward_batch(b).reshape({-1}).to(torch::kCPU);
    // A saliency map is >= 0 (the metrics require it): the comparison models' unbounded outputs
    // are clamped at 0, as the predictor writes them.
    if (o.network.model != "texmeshnet") out = out.clamp_min(0);
    out = out.contiguous();
    return std::vector<float>(out.data_ptr<float>(), out.data_ptr<float>() + out.numel());
  }

  EvaluationSummary evaluate(const SampleStore& store, const std::vector<size_t>& ids,
                             const std::string& label, std::vector<std::vector<float>>* preds) {
    std::vector<MeshEvaluation> meshes;
    EvaluationOptions eo;
    eo.seed = o.seed;
    for (size_t i : ids) {
      const auto s = store.get(i);
      std::vector<float> p = predict(*s, store.prep(i));
      meshes.push_back(evaluate_mesh(s->name, p, s->target, s->fixations, s->inputs.areas, eo));
      if (preds) preds->push_back(std::move(p));
    }
    return summarize(std::move(meshes), label);
  }
};

// ---- the steps of a run -----------------------------------------------------------------------

// RUNDIR/state/trainer.json: the pointer to the last saved epoch's resume state.
fs::path state_file_of(const TrainOptions& o) {
  return fs::path(o.run_dir) / "state" / "trainer.json";
}

// Throws InvalidInputError for options no run can use, or for a run folder that holds a run
// already without resume; touches nothing.
void check_options(const TrainOptions& o) {
  o.network.validate();
  if (o.schedule != "cosine" && o.schedule != "step") {
    throw InvalidInputError("schedule '" + o.schedule + "': use cosine or step");
  }
  if (o.texture_normalization != "imagenet" && o.texture_normalization != "published" &&
      o.texture_normalization != "none") {
    throw InvalidInputError("texture normalisation '" + o.texture_normalization +
                            "': use imagenet, published or none");
  }
  if (o.epochs < 1 || o.batch_size < 1) {
    throw InvalidInputError("epochs and batch size must be at least 1");
  }
  if (o.run_dir.empty()) throw InvalidInputError("train: give an output folder (-o RUNDIR)");
  if (!o.resume && fs::exists(state_file_of(o))) {
    throw InvalidInputError(o.run_dir +
                            ": holds a training run already; continue it with --resume or choose "
                            "another -o folder");
  }
}

// The options' torch device (InvalidInputError / Error when unknown or not built in); sets
// LibTorch's thread count as a side effect.
torch::Device open_device(const TrainOptions& o) {
  torch::Device device{torch::kCPU};
  try {
    device = torch::Device(o.device);
  } catch (const c10::Error&) {
    throw InvalidInputError("--device '" + o.device + "': use cpu, cuda or cuda:N");
  }
  if (device.is_cuda() && !torch::cuda::is_available()) {
    throw Error("--device " + o.device +
                ": this LibTorch build has no CUDA (Debian's libtorch is CPU-only); build texsal "
                "against upstream LibTorch with CUDA (-DCMAKE_PREFIX_PATH=<libtorch>)");
  }
  torch::set_num_threads(o.threads > 0
                             ? o.threads
                             : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  return device;
}

// The preprocessing of the run's meshes (part of the cache key).
NetworkInputOptions input_options(const TrainOptions& o) {
  NetworkInputOptions iopt;
  iopt.texture_size = o.texture_size;
  iopt.imagenet_normalize = false;  // applied per batch (train-only in the published mode)
  iopt.reject_degenerate = !o.allow_degenerate;
  iopt.grid_expand = o.network.grid_expand;
  return iopt;
}

// The meshes of a run by part, as indices into its SampleStore.
struct Splits {
  std::vector<size_t> train, val, test;
};

// Says once for all what the published network assumes and the stored meshes do not have:
// closed 2-manifolds, and (outside the geometry stage) one texture per mesh.
void warn_unsupported(const Run& r, const SampleStore& store) {
  std::string open, textures;
  int n_open = 0, n_textures = 0;
  for (size_t i = 0; i < store.size(); ++i) {
    const auto s = store.get(i);
    if (s->inputs.boundary_edges + s->inputs.nonmanifold_edges > 0 && n_open++ < 5) {
      open += (open.empty() ? "" : ", ") + s->name;
    }
    if (r.o.network.stage != "geometry" && s->inputs.textured_materials > 1 && n_textures++ < 5) {
      textures += (textures.empty() ? "" : ", ") + s->name;
    }
  }
  if (n_open > 0) {
    r.warn(std::to_string(n_open) +
           (n_open == 1 ? " mesh is not a closed 2-manifold ("
                        : " meshes are not closed 2-manifolds (") +
           open + (n_open > 5 ? ", ..." : "") +
           "): the published network assumes closed ones; across an open or non-manifold "
           "edge the neighbour is the face itself and rings stop there (mesh/topology.h)");
  }
  if (n_textures > 0) {
    r.warn(std::to_string(n_textures) +
           (n_textures == 1 ? " mesh has several textures (" : " meshes have several textures (") +
           textures + (n_textures > 5 ? ", ..." : "") +
           "): the network reads one, that of the material covering the most faces");
  }
}

// The meshes that failed to load (`errors`, one per name in `bad_names`): stops the run naming
// the first (InvalidInputError), or with skip_bad warns and lists them in result->skipped.
void skip_or_stop(const Run& r, const std::vector<std::string>& errors,
                  const std::vector<std::string>& bad_names, TrainResult* result) {
  if (!r.o.skip_bad) {
    std::string msg = errors.front();
    if (errors.size() > 1) {
      msg += " (and " + std::to_string(errors.size() - 1) + " more bad meshes:";
      for (size_t k = 1; k < bad_names.size(); ++k) msg += " " + bad_names[k];
      msg += ")";
    }
    throw InvalidInputError(msg + "; nothing was trained (--skip-bad trains on the rest)");
  }
  for (const std::string& e : errors) r.warn("skipped: " + e);
  result->skipped = errors;
}

// Loads and checks every mesh of the dataset into `store` (through the cache), before the first
// step; bad meshes go to skip_or_stop. Throws InvalidInputError when no training mesh is left.
Splits load_samples(const Run& r, const Dataset& dataset, const SampleCache& cache,
                    SampleStore* store, TrainResult* result) {
  Splits splits;
  struct Part {
    const std::vector<DatasetItem>* items;
    std::vector<size_t>* ids;
  };
  const Part parts[3] = {{&dataset.train, &splits.train},
                         {&dataset.validation, &splits.val},
                         {&dataset.test, &splits.test}};
  const int total =
      static_cast<int>(dataset.train.size() + dataset.validation.size() + dataset.test.size());
  int done = 0;
  std::vector<std::string> errors, bad_names;
  for (const Part& part : parts) {
    for (const DatasetItem& item : *part.items) {
      bool cached = false;
      try {
        TrainingSample s = cache.load(item, &cached);
        if (r.o.network.stage == "texture" && s.inputs.texture_material == kNone) {
          throw InvalidInputError(item.mesh_path +
                                  ": has no base-colour texture; the texture stage needs one "
                                  "(train the geometry stage, or leave the mesh out)");
        }
        std::shared_ptr<const ModelPrep> prep;
        try {
          prep = prepare_model_inputs(s.inputs, r.o.network);
        } catch (const InvalidInputError& e) {
          throw InvalidInputError(item.mesh_path + ": " + e.what());
        }
        part.ids->push_back(store->size());
        store->add(item, std::move(s), std::move(prep));
      } catch (const Error& e) {
        errors.push_back(e.what());
        bad_names.push_back(item.name);
      }
      if (r.cb.preprocess) r.cb.preprocess(++done, total, item.name, cached);
    }
  }
  warn_unsupported(r, *store);
  if (!errors.empty()) skip_or_stop(r, errors, bad_names, result);
  if (splits.train.empty()) {
    throw InvalidInputError(r.o.dataset_root + ": no usable training meshes");
  }
  return splits;
}

// Without a validation part in the split file: moves a seeded validation_fraction of the
// training meshes (at least 1, never all) to it. The test split is never touched.
void hold_out_validation(const TrainOptions& o, Splits* s) {
  if (!(s->val.empty() && o.validation_fraction > 0 && s->train.size() >= 2)) return;
  std::vector<size_t> order(s->train.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng = rng_for(o.seed, 1, 0);
  std::shuffle(order.begin(), order.end(), rng);
  const size_t n =
      std::clamp<size_t>(static_cast<size_t>(std::lround(o.validation_fraction * s->train.size())),
                         1, s->train.size() - 1);
  std::vector<bool> is_val(s->train.size(), false);
  for (size_t k = 0; k < n; ++k) is_val[order[k]] = true;
  std::vector<size_t> keep;
  for (size_t k = 0; k < s->train.size(); ++k) {
    (is_val[k] ? s->val : keep).push_back(s->train[k]);
  }
  s->train = keep;
}

// r.net seeded and initialised as published on r.device, the replicas of data parallelism
// (InvalidInputError when the devices are not there), and AdamW over r.net's parameters.
void build_model(Run& r) {
  const TrainOptions& o = r.o;
  torch::manual_seed(o.seed);
  r.net = make_model(o.network);
  if (auto published = std::dynamic_pointer_cast<TexMeshSaliencyNetImpl>(r.net)) {
    TexMeshSaliencyNet holder(published);
    init_published(holder);
  }
  r.net->to(r.device);
  if (o.gpus > 1) {
    if (!r.device.is_cuda()) {
      throw InvalidInputError("--gpus " + std::to_string(o.gpus) +
                              ": data parallelism needs --device cuda");
    }
    const int available = static_cast<int>(torch::cuda::device_count());
    if (o.gpus > available) {
      throw InvalidInputError("--gpus " + std::to_string(o.gpus) + ": only " +
                              std::to_string(available) + " CUDA devices are visible");
    }
    for (int k = 1; k < o.gpus; ++k) {
      const torch::Device dev(torch::kCUDA, static_cast<c10::DeviceIndex>(k));
      SaliencyModel rep = make_model(o.network);
      rep->to(dev);
      r.replicas.push_back(rep);
      r.replica_devices.push_back(dev);
    }
  }
  r.optimizer = std::make_unique<torch::optim::AdamW>(
      r.net->parameters(),
      torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay).betas({0.9, 0.999}).eps(1e-8));
}

// What a run carries from epoch to epoch (and over a resume): the model selection so far and the
// log of the finished epochs.
struct RunState {
  int first_epoch = 1;  ///< of this process
  int best_epoch = 0;
  double best_se = std::numeric_limits<double>::infinity();
  std::vector<EpochRecord> history;
};

// With resume and a saved state: loads its epoch's model and optimiser into r and returns its
// selection and log (first_epoch the next one); else a fresh state. InvalidInputError for an
// unreadable state or one of other options.
RunState read_resume_state(Run& r) {
  const TrainOptions& o = r.o;
  const fs::path run(o.run_dir), state_file = state_file_of(o);
  RunState state;
  if (!o.resume || !fs::exists(state_file)) return state;
  nlohmann::json st;
  try {
    st = nlohmann::json::parse(
        std::string(reinterpret_cast<const char*>(read_file_bytes(state_file.string()).data()),
                    fs::file_size(state_file)));
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(state_file.string() + ": unreadable (" + e.what() +
                            "); start a new run in another folder");
  }
  if (st.value("fingerprint", std::string()) != fingerprint(o)) {
    throw InvalidInputError(o.run_dir +
                            ": was trained with other options (network, schedule, batch, seed, "
                            "...); resume with the same options or start a new run");
  }
  const int epoch = st.at("epoch").get<int>();
  const fs::path dir = run / "state" / st.at("dir").get<std::string>();
  load_state_dict(*r.net, read_torch_state_dict((dir / "model.pt").string()),
                  (dir / "model.pt").string(), model_title(o.network));
  torch::serialize::InputArchive archive;
  archive.load_from((dir / "optimizer.pt").string(), r.device);
  r.optimizer->load(archive);
  state.best_epoch = st.at("best_epoch").get<int>();
  state.best_se = st.at("best_se").get<double>();
  std::ifstream log(run / "metrics.jsonl");
  std::string line;
  while (std::getline(log, line)) {
    if (line.empty()) continue;
    EpochRecord rec = epoch_from_json(nlohmann::json::parse(line));
    if (rec.epoch <= epoch) state.history.push_back(rec);
  }
  state.first_epoch = epoch + 1;
  return state;
}

// One optimisation step on the samples (rotated with `rotation_rng` unless null): the batch's
// loss, its gradients applied to r.net by AdamW.
Loss train_step(Run& r, const std::vector<const TrainingSample*>& samples, const Preps& preps,
                std::mt19937_64* rotation_rng) {
  const bool normalize_train = r.o.texture_normalization != "none";
  torch::Tensor target;
  ModelBatch b;
  if (r.replicas.empty()) {
    b = make_batch(samples, preps, r.o.network, normalize_train, rotation_rng, &target);
    if (!r.device.is_cpu()) {
      b.net = b.net.to(r.device);
      target = target.to(r.device);
    }
  }
  r.optimizer->zero_grad();
  Loss loss;
  if (r.replicas.empty()) {
    const torch::Tensor pred = r.net->forward_batch(b);
    loss = compute_loss(pred, target, b.net.segments, r.o.kld_weight);
    const torch::Tensor reg = r.net->regularization_loss();
    if (reg.defined()) loss.total = loss.total + reg;
    loss.total.backward();
  } else {
    loss = r.data_parallel_step(samples, preps, normalize_train, rotation_rng);
  }
  r.optimizer->step();
  return loss;
}

// Epoch `epoch` of training at its scheduled learning rate, over the epoch's seeded shuffle of
// the training meshes: a record of its epoch, lr and train means (no validation, no seconds).
// Throws Error on a loss that is not finite.
EpochRecord train_epoch(Run& r, const SampleStore& store, const std::vector<size_t>& train_ids,
                        int epoch) {
  const TrainOptions& o = r.o;
  const size_t batch = static_cast<size_t>(o.batch_size);
  const double lr = learning_rate(o, epoch);
  for (auto& group : r.optimizer->param_groups()) {
    static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
  }
  std::vector<size_t> order = train_ids;
  std::mt19937_64 shuffle_rng = rng_for(o.seed, 2, static_cast<uint64_t>(epoch));
  std::shuffle(order.begin(), order.end(), shuffle_rng);
  std::mt19937_64 rotation_rng = rng_for(o.seed, 3, static_cast<uint64_t>(epoch));
  int steps = static_cast<int>((order.size() + batch - 1) / batch);
  if (o.max_steps_per_epoch > 0) steps = std::min(steps, o.max_steps_per_epoch);
  double sum_loss = 0, sum_l1 = 0, sum_kld = 0;
  r.net->train();
  for (int step = 0; step < steps; ++step) {
    std::vector<std::shared_ptr<const TrainingSample>> held;
    std::vector<const TrainingSample*> samples;
    Preps preps;
    for (size_t k = step * batch; k < std::min(order.size(), (step + 1) * batch); ++k) {
      held.push_back(store.get(order[k]));
      samples.push_back(held.back().get());
      preps.push_back(store.prep(order[k]));
    }
    const Loss loss = train_step(r, samples, preps, o.augment_rotation ? &rotation_rng : nullptr);
    const double lv = loss.total.item<double>();
    if (!std::isfinite(lv)) {
      throw Error("epoch " + std::to_string(epoch) + " step " + std::to_string(step + 1) +
                  ": the loss is not finite; lower the learning rate (--lr)");
    }
    sum_loss += lv;
    sum_l1 += loss.l1.item<double>();
    sum_kld += loss.kld.item<double>();
    if (r.cb.step) r.cb.step(epoch, step + 1, steps, lv);
  }
  EpochRecord rec;
  rec.epoch = epoch;
  rec.lr = lr;
  rec.train_loss = sum_loss / steps;
  rec.train_l1 = sum_l1 / steps;
  rec.train_kld = sum_kld / steps;
  return rec;
}

// Validates the epoch's model on val_ids into *rec (when meshes are held out) and, when its
// pooled SE is the best so far (every epoch without validation), marks it best in *rec and
// *state and writes RUNDIR/best.pt.
void select_model(Run& r, const SampleStore& store, const std::vector<size_t>& val_ids,
                  EpochRecord* rec, RunState* state) {
  bool improved = val_ids.empty();
  if (!val_ids.empty()) {
    const EvaluationSummary v = r.evaluate(store, val_ids, "validation", nullptr);
    rec->has_validation = true;
    rec->val_cc = v.mean.cc.value;
    rec->val_sim = v.mean.sim.value;
    rec->val_kld = v.mean.kld.value;
    rec->val_se = v.mean.se_pooled;
    improved = rec->val_se < state->best_se;
  }
  if (improved) {
    state->best_se = rec->has_validation ? rec->val_se : state->best_se;
    state->best_epoch = rec->epoch;
    rec->best = true;
    save_model(r.net, r.o, rec->epoch, (fs::path(r.o.run_dir) / "best.pt").string());
  }
}

// RUNDIR/last.pt and, every checkpoint_every epochs, RUNDIR/checkpoints/epoch_NNNN.pt.
void save_checkpoints(const Run& r, int epoch) {
  const fs::path run(r.o.run_dir);
  save_model(r.net, r.o, epoch, (run / "last.pt").string());
  if (r.o.checkpoint_every > 0 && epoch % r.o.checkpoint_every == 0) {
    char name[32];
    std::snprintf(name, sizeof name, "epoch_%04d.pt", epoch);
    save_model(r.net, r.o, epoch, (run / "checkpoints" / name).string());
  }
}

// The resume state after a finished epoch: RUNDIR/state/epoch_N/{model,optimizer}.pt, the
// metrics log of state.history, then the pointer RUNDIR/state/trainer.json (atomic), then the
// older folders go. A kill at any point leaves a consistent state.
void save_resume_state(Run& r, int epoch, const RunState& state) {
  const fs::path run(r.o.run_dir);
  const std::string dir_name = "epoch_" + std::to_string(epoch);
  const fs::path dir = run / "state" / dir_name;
  ensure_directory(dir.string());
  save_model(r.net, r.o, epoch, (dir / "model.pt").string());
  torch::serialize::OutputArchive archive;
  r.optimizer->save(archive);
  const std::string tmp = (dir / "optimizer.pt.tmp").string();
  archive.save_to(tmp);
  fs::rename(tmp, dir / "optimizer.pt");
  write_history((run / "metrics.jsonl").string(), state.history);
  nlohmann::json st = {{"epoch", epoch},
                       {"dir", dir_name},
                       {"best_epoch", state.best_epoch},
                       {"best_se", state.best_se},
                       {"fingerprint", fingerprint(r.o)}};
  write_file_atomic(state_file_of(r.o).string(), st.dump(2));
  for (const auto& e : fs::directory_iterator(run / "state")) {
    if (e.is_directory() && e.path().filename() != dir_name) fs::remove_all(e.path());
  }
}

// Loads result->best_checkpoint into r.net and evaluates it on test_ids into result->test;
// writes RUNDIR/test_predictions/<name>.csv, RUNDIR/results.md (with a test split) and
// RUNDIR/results.json.
void test_best_model(Run& r, const SampleStore& store, const std::vector<size_t>& test_ids,
                     TrainResult* result) {
  const TrainOptions& o = r.o;
  const fs::path run(o.run_dir);
  load_state_dict(*r.net, read_torch_state_dict(result->best_checkpoint), result->best_checkpoint,
                  model_title(o.network));
  const std::string label = o.label.empty() ? o.network.describe() : o.label;
  nlohmann::json results;
  results["label"] = label;
  results["model"] = o.network.model;
  results["stage"] = o.network.stage;
  results["network"] = nlohmann::json::parse(o.network.to_json());
  results["dataset_root"] = fs::absolute(o.dataset_root).string();
  nlohmann::json items = nlohmann::json::array();
  for (size_t id : test_ids) {
    const DatasetItem& item = store.item(id);
    items.push_back({{"name", item.name},
                     {"mesh", fs::absolute(item.mesh_path).string()},
                     {"target", fs::absolute(item.saliency_csv).string()}});
  }
  results["test_items"] = items;
  results["best_epoch"] = result->best_epoch;
  results["train_meshes"] = result->train_meshes;
  results["validation_meshes"] = result->validation_meshes;
  results["test_meshes"] = result->test_meshes;
  results["skipped"] = result->skipped;
  if (!test_ids.empty()) {
    std::vector<std::vector<float>> preds;
    result->test = r.evaluate(store, test_ids, label, &preds);
    ensure_directory((run / "test_predictions").string());
    for (size_t k = 0; k < test_ids.size(); ++k) {
      write_face_values(
          (run / "test_predictions" / (store.item(test_ids[k]).name + ".csv")).string(), preds[k]);
    }
    results["test"] = evaluation_json(result->test);
    write_file_atomic((run / "results.md").string(), markdown_table({result->test}) + "\n");
  } else {
    r.warn("no test meshes: nothing to evaluate");
  }
  write_file_atomic((run / "results.json").string(), results.dump(2) + "\n");
}

}  // namespace

double learning_rate(const TrainOptions& o, int epoch) {
  if (o.schedule == "step") {
    return o.lr * std::pow(o.step_gamma, (epoch - 1) / std::max(1, o.step_size));
  }
  return 0.5 * o.lr * (1 + std::cos(kPi * (epoch - 1) / o.cosine_t_max));
}

TrainResult train(const TrainOptions& o, const TrainCallbacks& cb) {
  check_options(o);
  Run r(o, cb);
  r.device = open_device(o);

  // Dataset: every mesh loaded and checked before the first step.
  const Dataset dataset = read_dataset(o.dataset_root, o.dataset);
  const SampleCache cache(
      o.cache_dir.empty() ? (fs::path(o.run_dir) / "cache").string() : o.cache_dir,
      input_options(o));
  SampleStore store(&cache, size_t{6} << 30);
  TrainResult result;
  Splits splits = load_samples(r, dataset, cache, &store, &result);
  hold_out_validation(o, &splits);
  if (splits.val.empty()) {
    r.warn("no validation meshes: the last epoch's model is kept as the best");
  }
  result.train_meshes = static_cast<int>(splits.train.size());
  result.validation_meshes = static_cast<int>(splits.val.size());
  result.test_meshes = static_cast<int>(splits.test.size());

  build_model(r);
  RunState state = read_resume_state(r);
  result.first_epoch = state.first_epoch;
  ensure_directory(o.run_dir);
  for (int epoch = state.first_epoch; epoch <= o.epochs; ++epoch) {
    const auto start = Clock::now();
    EpochRecord rec = train_epoch(r, store, splits.train, epoch);
    select_model(r, store, splits.val, &rec, &state);
    rec.seconds = seconds_since(start);
    state.history.push_back(rec);
    save_checkpoints(r, epoch);
    save_resume_state(r, epoch, state);
    if (cb.epoch) cb.epoch(rec);
  }
  result.history = state.history;
  result.epochs = o.epochs;
  result.best_epoch = state.best_epoch;
  result.best_checkpoint = (fs::path(o.run_dir) / "best.pt").string();
  test_best_model(r, store, splits.test, &result);
  return result;
}

StepTimings time_training_step(const NetworkInputs& inputs, const std::vector<float>& target,
                               const NetworkConfig& network, int repeats, int threads) {
  torch::set_num_threads(
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  torch::manual_seed(0);
  SaliencyModel net = make_model(network);
  if (auto published = std::dynamic_pointer_cast<TexMeshSaliencyNetImpl>(net)) {
    TexMeshSaliencyNet holder(published);
    init_published(holder);
  }
  const std::shared_ptr<const ModelPrep> prep = prepare_model_inputs(inputs, network);
  net->train();
  torch::optim::AdamW opt(net->parameters(), torch::optim::AdamWOptions(1e-3).weight_decay(5e-4));
  TrainingSample s;
  s.inputs = inputs;
  s.target = target;
  StepTimings t;
  for (int k = 0; k <= repeats; ++k) {
    std::mt19937_64 rng(k);
    auto start = Clock::now();
    torch::Tensor tgt;
    const ModelBatch x = make_batch({&s}, {prep}, network, true, &rng, &tgt);
    opt.zero_grad();
    const torch::Tensor pred = net->forward_batch(x);
    const Loss loss =
        compute_loss(pred, tgt, x.net.segments, network.model == "texmeshnet" ? 0.2 : 0);
    t.forward = seconds_since(start);
    auto b = Clock::now();
    loss.total.backward();
    t.backward = seconds_since(b);
    b = Clock::now();
    opt.step();
    t.optimizer = seconds_since(b);
    if (k > 0) t.steps.push_back(seconds_since(start));
  }
  return t;
}

ModelTimings time_model(const NetworkInputs& inputs, const std::vector<float>& target,
                        const NetworkConfig& network, int repeats, int threads) {
  torch::set_num_threads(
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  torch::manual_seed(0);
  ModelTimings t;
  SaliencyModel net = make_model(network);
  t.parameters = count_trainable_parameters(*net);
  std::shared_ptr<const ModelPrep> prep;
  for (int k = 0; k <= repeats; ++k) {
    const auto start = Clock::now();
    prep = prepare_model_inputs(inputs, network);
    if (k > 0) t.prepare.push_back(seconds_since(start));
  }
  TrainingSample s;
  s.inputs = inputs;
  s.target = target;
  torch::Tensor tgt;
  const ModelBatch x = make_batch({&s}, {prep}, network, true, nullptr, &tgt);
  net->eval();
  for (int k = 0; k <= repeats; ++k) {
    const auto start = Clock::now();
    c10::InferenceMode guard;
    const torch::Tensor out = net->forward_batch(x);
    (void)out.sum().item<float>();
    if (k > 0) t.inference.push_back(seconds_since(start));
  }
  net->train();
  torch::optim::AdamW opt(net->parameters(), torch::optim::AdamWOptions(1e-3).weight_decay(5e-4));
  for (int k = 0; k <= repeats; ++k) {
    const auto start = Clock::now();
    opt.zero_grad();
    const Loss loss = compute_loss(net->forward_batch(x), tgt, x.net.segments, 0);
    loss.total.backward();
    opt.step();
    if (k > 0) t.step.push_back(seconds_since(start));
  }
  return t;
}

}  // namespace texsal::nn
