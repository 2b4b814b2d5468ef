#include "texsal/nn/checkpoint.h"

#include <algorithm>
#include <cstring>
#include <sstream>
#include <unordered_map>

#include "texsal/mesh/error.h"

namespace texsal::nn {

torch::Tensor to_tensor(const ArchiveTensor& t) {
  std::vector<int64_t> shape(t.shape.begin(), t.shape.end());
  if (t.dtype == TensorDType::kInt64 || t.dtype == TensorDType::kInt32) {
    std::vector<int64_t> v = t.to_int64();
    return torch::from_blob(v.data(), shape, torch::kInt64).clone();
  }
  std::vector<float> v = t.to_float();
  return torch::from_blob(v.data(), shape, torch::kFloat32).clone();
}

namespace {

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
}  // namespace

bool load_state_dict(TexMeshSaliencyNet& net, const StateDict& dict, const std::string& path) {
  return load_state_dict(*net, dict, path,
                         net->options.is_published()
                             ? std::string("published TexMeshSaliency network")
                             : "TexMeshSaliency network (" + net->options.describe() + ")");
}

bool load_state_dict(torch::nn::Module& net, const StateDict& dict, const std::string& path,
                     const std::string& what) {
  bool all_prefixed = !dict.tensors.empty();
  for (const ArchiveTensor& t : dict.tensors) all_prefixed &= t.name.rfind("module.", 0) == 0;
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
  for (auto& p : net.named_parameters(true)) assign(p.key(), p.value());
  for (auto& b : net.named_buffers(true)) assign(b.key(), b.value());
  std::vector<std::string> unexpected;
  for (const auto& [name, t] : by_name)
    if (!used.count(name)) unexpected.push_back(name);
  std::sort(unexpected.begin(), unexpected.end());
  if (!missing.empty() || !misshaped.empty() || !unexpected.empty()) {
    std::string msg = path + ": not a checkpoint of the " + what;
    if (!missing.empty()) msg += "; missing " + name_list(missing);
    if (!unexpected.empty()) msg += "; unexpected " + name_list(unexpected);
    if (!misshaped.empty()) msg += "; mis-shaped " + name_list(misshaped);
    throw InvalidInputError(msg);
  }
  return all_prefixed;
}

StateDict state_dict_of(const torch::nn::Module& net, const std::string& prefix) {
  StateDict dict;
  auto add = [&](const std::string& name, const torch::Tensor& value) {
    const torch::Tensor t = value.detach().to(torch::kCPU).contiguous();
    ArchiveTensor a;
    a.name = prefix + name;
    if (t.scalar_type() == torch::kFloat32) {
      a.dtype = TensorDType::kFloat32;
    } else if (t.scalar_type() == torch::kInt64) {
      a.dtype = TensorDType::kInt64;
    } else {
      throw Error("state_dict_of: " + name + " has an unsupported dtype");
    }
    a.shape.assign(t.sizes().begin(), t.sizes().end());
    a.strides.assign(t.strides().begin(), t.strides().end());
    const size_t bytes = static_cast<size_t>(t.numel()) * t.element_size();
    auto storage = std::make_shared<std::vector<uint8_t>>(bytes);
    if (bytes) std::memcpy(storage->data(), t.data_ptr(), bytes);
    a.storage = std::move(storage);
    dict.tensors.push_back(std::move(a));
  };
  for (const auto& p : net.named_parameters(true)) add(p.key(), p.value());
  for (const auto& b : net.named_buffers(true)) add(b.key(), b.value());
  return dict;
}

}  // namespace texsal::nn
