#include "texsal/nn/predictor.h"

#include <chrono>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "texsal/mesh/error.h"
#include "texsal/nn/fast_inference.h"
#include "texsal/nn/network.h"
#include "texsal/nn/torch_archive.h"

namespace texsal::nn {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

torch::Tensor to_tensor(const ArchiveTensor& t) {
  std::vector<int64_t> shape(t.shape.begin(), t.shape.end());
  if (t.dtype == TensorDType::kInt64 || t.dtype == TensorDType::kInt32) {
    std::vector<int64_t> v = t.to_int64();
    return torch::from_blob(v.data(), shape, torch::kInt64).clone();
  }
  std::vector<float> v = t.to_float();
  return torch::from_blob(v.data(), shape, torch::kFloat32).clone();
}

std::string shape_str(c10::IntArrayRef s) {
  std::ostringstream o;
  o << "[";
  for (size_t i = 0; i < s.size(); ++i) o << (i ? "," : "") << s[i];
  o << "]";
  return o.str();
}

std::string name_list(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < 4; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > 4) out += ", ... (" + std::to_string(names.size()) + " in all)";
  return out;
}

// Copies a state dict into the network; throws naming missing, unexpected and mis-shaped keys.
void load_state_dict(TexMeshSaliencyNet& net, const StateDict& dict, const std::string& path,
                     CheckpointInfo* info) {
  bool all_prefixed = !dict.tensors.empty();
  for (const ArchiveTensor& t : dict.tensors) all_prefixed &= t.name.rfind("module.", 0) == 0;
  info->published_format = all_prefixed;
  std::unordered_map<std::string, const ArchiveTensor*> by_name;
  for (const ArchiveTensor& t : dict.tensors)
    by_name[all_prefixed ? t.name.substr(7) : t.name] = &t;

  std::vector<std::string> missing, misshaped;
  std::unordered_map<std::string, bool> used;
  torch::NoGradGuard no_grad;
  auto assign = [&](const std::string& name, torch::Tensor& target) {
    auto it = by_name.find(name);
    if (it == by_name.end()) {
      missing.push_back(name);
      return;
    }
    used[name] = true;
    const ArchiveTensor& t = *it->second;
    if (std::vector<int64_t>(target.sizes().begin(), target.sizes().end()) != t.shape) {
      misshaped.push_back(name + " " + shape_str(t.shape) + " in the file, " +
                          shape_str(target.sizes()) + " in the network");
      return;
    }
    target.copy_(to_tensor(t).to(target.dtype()));
  };
  for (auto& p : net->named_parameters(true)) assign(p.key(), p.value());
  for (auto& b : net->named_buffers(true)) assign(b.key(), b.value());
  std::vector<std::string> unexpected;
  for (const auto& [name, t] : by_name)
    if (!used.count(name)) unexpected.push_back(name);
  std::sort(unexpected.begin(), unexpected.end());
  if (!missing.empty() || !misshaped.empty() || !unexpected.empty()) {
    std::string msg = path + ": not a checkpoint of the published TexMeshSaliency network";
    if (!missing.empty()) msg += "; missing " + name_list(missing);
    if (!unexpected.empty()) msg += "; unexpected " + name_list(unexpected);
    if (!misshaped.empty()) msg += "; mis-shaped " + name_list(misshaped);
    throw InvalidInputError(msg);
  }
  int64_t n = 0;
  for (const auto& p : net->parameters()) n += p.numel();
  info->num_parameters = n;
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
  TexMeshSaliencyNet net{nullptr};
  std::unique_ptr<FastNet> fast;
};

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
  auto meta = dict.extra_records.find("texsal.json");
  if (meta != dict.extra_records.end()) {
    try {
      const nlohmann::json j = nlohmann::json::parse(meta->second);
      impl_->info.imagenet_normalize = j.value("imagenet_normalize", false);
      impl_->info.stage = j.value("stage", std::string("texture"));
      impl_->info.texture_size = j.value("texture_size", 1024);
    } catch (const nlohmann::json::exception& e) {
      throw InvalidInputError(weights + ": bad texsal.json record (" + e.what() + ")");
    }
  }
  impl_->net = TexMeshSaliencyNet();
  load_state_dict(impl_->net, dict, weights, &impl_->info);
  impl_->net->eval();
  impl_->net->to(impl_->device);
  // The fast path's patch sampler is a CPU kernel: on CUDA the module graph runs (cuDNN).
  if (options.fast && impl_->device.is_cpu()) impl_->fast = std::make_unique<FastNet>(impl_->net);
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
  return o;
}

std::vector<float> SaliencyPredictor::predict(const NetworkInputs& in) {
  const auto start = Clock::now();
  c10::InferenceMode guard;
  const int64_t f = in.num_faces;
  if (f < 1) throw InvalidInputError("predict: the mesh has no faces");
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
