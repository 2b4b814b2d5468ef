#include "texsal/nn/predictor.h"

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "texsal/mesh/error.h"
#include "texsal/nn/checkpoint.h"
#include "texsal/nn/fast_inference.h"
#include "texsal/nn/model.h"
#include "texsal/nn/network.h"
#include "texsal/nn/torch_archive.h"

namespace texsal::nn {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

torch::Tensor blob(const void* data, c10::IntArrayRef shape, torch::Dtype dtype) {
  return torch::from_blob(const_cast<void*>(data), shape, dtype);
}

}  // namespace

bool cuda_available() {
  return torch::cuda::is_available();
}

struct SaliencyPredictor::Impl {
  PredictorOptions options;
  CheckpointInfo info;
  PredictTimings timings;
  torch::Device device{torch::kCPU};
  SaliencyModel model;              ///< every model
  TexMeshSaliencyNet net{nullptr};  ///< the same object when it is texmeshnet
  std::unique_ptr<FastNet> fast;
};

namespace {

// For a reference checkpoint whose keys do not fit the asked model: the registered model (at
// width 1, either point feature set) whose parameter and buffer names and shapes are exactly
// the file's, or "".
std::string model_with_keys(const StateDict& dict, const std::string& except) {
  std::map<std::string, std::vector<int64_t>> file;
  for (const ArchiveTensor& t : dict.tensors) {
    const bool prefixed = t.name.rfind("module.", 0) == 0;
    file[prefixed ? t.name.substr(7) : t.name] = t.shape;
  }
  for (const std::string& name : model_names()) {
    if (name == except) continue;
    for (const char* features : {"normal", "xyz"}) {
      NetworkConfig c;
      c.model = name;
      c.stage = "geometry";
      c.point_features = features;
      std::map<std::string, std::vector<int64_t>> keys;
      try {
        torch::NoGradGuard no_grad;
        const SaliencyModel m = make_model(c);
        for (const auto& p : m->named_parameters(true))
          keys[p.key()] = std::vector<int64_t>(p.value().sizes().begin(), p.value().sizes().end());
        for (const auto& b : m->named_buffers(true))
          keys[b.key()] = std::vector<int64_t>(b.value().sizes().begin(), b.value().sizes().end());
      } catch (const Error&) {
        continue;
      }
      if (keys == file) return name;
    }
  }
  return "";
}

}  // namespace

SaliencyPredictor::SaliencyPredictor(const std::string& weights, const PredictorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->info.path = weights;
  try {
    impl_->device = torch::Device(options.device);
  } catch (const c10::Error&) {
    throw InvalidInputError("--device '" + options.device + "': use cpu, cuda or cuda:N");
  }
  if (impl_->device.is_cuda() && !torch::cuda::is_available()) {
    throw Error(
        "--device " + options.device +
        ": this LibTorch build has no CUDA (Debian's libtorch is CPU-only); build texsal "
        "against upstream LibTorch with CUDA (-DCMAKE_PREFIX_PATH=<libtorch>) or use --device cpu");
  }
  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(threads);

  const StateDict dict = read_torch_state_dict(weights);
  const auto meta = dict.extra_records.find("texsal.json");
  const bool has_record = meta != dict.extra_records.end();
  if (meta != dict.extra_records.end()) {
    try {
      const nlohmann::json j = nlohmann::json::parse(meta->second);
      impl_->info.imagenet_normalize = j.value("imagenet_normalize", false);
      impl_->info.stage = j.value("stage", std::string("texture"));
      impl_->info.texture_size = j.value("texture_size", 1024);
      if (j.contains("network")) {
        impl_->info.network = NetworkConfig::from_json(j["network"].dump(), weights);
      }
      impl_->info.stage = impl_->info.network.stage;
    } catch (const nlohmann::json::exception& e) {
      throw InvalidInputError(weights + ": bad texsal.json record (" + e.what() + ")");
    }
  }
  NetworkConfig& network = impl_->info.network;
  if (has_record) {
    if (!options.model.empty() && options.model != network.model) {
      throw InvalidInputError(weights + ": a checkpoint of the " + network.model +
                              " model, asked to load as " + options.model +
                              "; drop --model (texsal checkpoints record their model)");
    }
  } else {
    if (!options.model.empty()) network.model = options.model;
    if (!options.point_features.empty()) network.point_features = options.point_features;
    network.stage = network.model == "texmeshnet" ? network.stage : "geometry";
    impl_->info.stage = network.stage;
    network.validate();
  }
  impl_->model = make_model(network);
  impl_->net = TexMeshSaliencyNet(std::dynamic_pointer_cast<TexMeshSaliencyNetImpl>(impl_->model));
  try {
    impl_->info.published_format =
        load_state_dict(*impl_->model, dict, weights, model_title(network));
  } catch (const InvalidInputError& e) {
    const std::string other = has_record ? "" : model_with_keys(dict, network.model);
    if (other.empty()) throw;
    throw InvalidInputError(weights + ": holds a " + other + " checkpoint, not one of the " +
                            network.model + " model; use --model " + other);
  }
  int64_t n = 0;
  for (const auto& p : impl_->model->parameters()) n += p.numel();
  impl_->info.num_parameters = n;
  impl_->model->eval();
  impl_->model->to(impl_->device);
  // The fast path's patch sampler is a CPU kernel: on CUDA the module graph runs (cuDNN).
  if (options.fast && impl_->net && impl_->device.is_cpu() && impl_->info.network.is_published())
    impl_->fast = std::make_unique<FastNet>(impl_->net);
}

SaliencyPredictor::~SaliencyPredictor() = default;
SaliencyPredictor::SaliencyPredictor(SaliencyPredictor&&) noexcept = default;
SaliencyPredictor& SaliencyPredictor::operator=(SaliencyPredictor&&) noexcept = default;

const CheckpointInfo& SaliencyPredictor::info() const {
  return impl_->info;
}
const PredictTimings& SaliencyPredictor::last_timings() const {
  return impl_->timings;
}

NetworkInputOptions SaliencyPredictor::input_options() const {
  NetworkInputOptions o;
  o.imagenet_normalize = impl_->info.imagenet_normalize;
  o.texture_size = impl_->info.texture_size;
  o.grid_expand = impl_->info.network.grid_expand;
  return o;
}

std::vector<float> SaliencyPredictor::predict(const NetworkInputs& in) {
  const auto start = Clock::now();
  c10::InferenceMode guard;
  const int64_t f = in.num_faces;
  if (f < 1) throw InvalidInputError("predict: the mesh has no faces");
  if (!impl_->net) {
    // A comparison model: its preprocessing, then one packed batch of this mesh.
    const NetworkConfig& network = impl_->info.network;
    ModelBatch b = single_mesh_batch(in, network, false, prepare_model_inputs(in, network));
    if (!impl_->device.is_cpu()) b.net = b.net.to(impl_->device);
    PredictTimings& t = impl_->timings;
    t = PredictTimings{};
    t.to_tensors = seconds_since(start);
    // A saliency map is >= 0: the comparison models' unbounded outputs are clamped at 0 (the
    // trainer evaluates and writes them the same way).
    const torch::Tensor out =
        impl_->model->forward_batch(b).reshape({f}).clamp_min(0).to(torch::kCPU).contiguous();
    std::vector<float> values(out.data_ptr<float>(), out.data_ptr<float>() + f);
    t.total = seconds_since(start);
    return values;
  }
  NetInputs x;
  x.centers = blob(in.centers.data(), {1, f, 3}, torch::kFloat32).permute({0, 2, 1}).contiguous();
  x.normals = blob(in.normals.data(), {1, f, 3}, torch::kFloat32).permute({0, 2, 1}).contiguous();
  x.corners = blob(in.corners.data(), {1, f, 9}, torch::kFloat32).permute({0, 2, 1}).contiguous();
  x.neighbors = blob(in.neighbors.data(), {1, f, 3}, torch::kInt64);
  x.ring_1 = blob(in.ring_1.data(), {1, f, 3}, torch::kInt64);
  x.ring_2 = blob(in.ring_2.data(), {1, f, 6}, torch::kInt64);
  x.ring_3 = blob(in.ring_3.data(), {1, f, 12}, torch::kInt64);
  x.texture = blob(in.texture.data(), {1, 3, in.texture_height, in.texture_width}, torch::kFloat32);
  x.uv_grid = blob(in.uv_grid.data(), {1, f, 9, 9, 3}, torch::kFloat32);
  if (impl_->info.network.stage == "color") {
    if (static_cast<int64_t>(in.colors.size()) != 3 * f)
      throw InvalidInputError("predict: the colour stage needs per-face colours");
    x.colors = blob(in.colors.data(), {1, f, 3}, torch::kFloat32).permute({0, 2, 1}).contiguous();
  }
  if (!impl_->device.is_cpu()) x = x.to(impl_->device);
  PredictTimings& t = impl_->timings;
  t = PredictTimings{};
  t.to_tensors = seconds_since(start);
  torch::Tensor out;
  if (impl_->fast) {
    out = impl_->fast->forward(x, &t);
  } else {
    out = impl_->net->forward(x);
  }
  out = out.reshape({f}).to(torch::kCPU).contiguous();
  std::vector<float> values(out.data_ptr<float>(), out.data_ptr<float>() + f);
  t.total = seconds_since(start);
  return values;
}

}  // namespace texsal::nn
