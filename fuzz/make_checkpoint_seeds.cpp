// Writes the checkpoint fuzzer's seed corpus (fuzz/seeds/checkpoint/) with texsal's own writer:
//   make_checkpoint_seeds <folder>
// Small valid state dicts as torch.save writes them: an OrderedDict with DataParallel's "module."
// prefix, every storage dtype, a non-contiguous (transposed) view and an extra record.
#include <cstdio>
#include <cstring>
#include <string>

#include "texsal/mesh/atomic_file.h"
#include "texsal/nn/torch_archive.h"

namespace {

using texsal::ArchiveTensor;
using texsal::StateDict;
using texsal::TensorDType;

ArchiveTensor tensor(const std::string& name, TensorDType dtype, std::vector<int64_t> shape) {
  ArchiveTensor t;
  t.name = name;
  t.dtype = dtype;
  t.shape = std::move(shape);
  t.strides.resize(t.shape.size());
  int64_t s = 1;
  for (size_t d = t.shape.size(); d-- > 0;) {
    t.strides[d] = s;
    s *= t.shape[d];
  }
  auto bytes = std::make_shared<std::vector<uint8_t>>(s * texsal::dtype_size(dtype));
  for (size_t i = 0; i < bytes->size(); ++i) (*bytes)[i] = static_cast<uint8_t>(i * 37 + 11);
  if (dtype == TensorDType::kFloat32) {
    for (int64_t i = 0; i < s; ++i) {
      const float v = 0.25f * static_cast<float>(i) - 1.f;
      std::memcpy(bytes->data() + 4 * i, &v, 4);
    }
  }
  if (dtype == TensorDType::kFloat64) {
    for (int64_t i = 0; i < s; ++i) {
      const double v = 0.5 * static_cast<double>(i) - 2.0;
      std::memcpy(bytes->data() + 8 * i, &v, 8);
    }
  }
  if (dtype == TensorDType::kBool)
    for (auto& b : *bytes) b &= 1;
  t.storage = std::move(bytes);
  return t;
}

uint32_t crc32(const std::string& s) {
  uint32_t c = 0xffffffffu;
  for (unsigned char ch : s) {
    c ^= ch;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xffffffffu;
}

// Replaces `from` by `to` (same length) in the archive's first record (data.pkl, as the writer
// puts it) and fixes that record's CRC in its local header and the central directory.
void patch_pickle(std::string& zip, const std::string& from, const std::string& to) {
  auto rd = [&](size_t at, int n) {
    uint32_t v = 0;
    for (int k = n; k-- > 0;) v = (v << 8) | static_cast<unsigned char>(zip[at + k]);
    return v;
  };
  const size_t data = 30 + rd(26, 2) + rd(28, 2), size = rd(22, 4);
  const size_t at = zip.find(from, data);
  if (at == std::string::npos || at + from.size() > data + size || from.size() != to.size()) {
    std::fprintf(stderr, "make_checkpoint_seeds: patch not found\n");
    std::exit(1);
  }
  zip.replace(at, from.size(), to);
  const uint32_t crc = crc32(zip.substr(data, size));
  const size_t cd = rd(zip.size() - 22 + 16, 4);
  for (size_t off : {size_t{14}, cd + 16})
    for (int k = 0; k < 4; ++k) zip[off + k] = static_cast<char>((crc >> (8 * k)) & 0xff);
}

std::string j(int32_t v) {
  std::string s = "J";
  for (int k = 0; k < 4; ++k)
    s.push_back(static_cast<char>((static_cast<uint32_t>(v) >> (8 * k)) & 0xff));
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_checkpoint_seeds <folder>\n");
    return 2;
  }
  const std::string dir = argv[1];
  {  // A module's state dict as DataParallel saves it.
    StateDict d;
    d.tensors.push_back(tensor("module.conv.weight", TensorDType::kFloat32, {4, 3, 1}));
    d.tensors.push_back(tensor("module.conv.bias", TensorDType::kFloat32, {4}));
    d.tensors.push_back(tensor("module.bn.num_batches_tracked", TensorDType::kInt64, {}));
    texsal::write_torch_state_dict(dir + "/module_prefix.pt", d);
  }
  {  // Every storage type.
    StateDict d;
    const std::pair<const char*, TensorDType> all[] = {
        {"f64", TensorDType::kFloat64}, {"f16", TensorDType::kFloat16},
        {"i64", TensorDType::kInt64},   {"i32", TensorDType::kInt32},
        {"i16", TensorDType::kInt16},   {"i8", TensorDType::kInt8},
        {"u8", TensorDType::kUInt8},    {"b", TensorDType::kBool}};
    for (const auto& [name, dtype] : all) d.tensors.push_back(tensor(name, dtype, {2, 2}));
    texsal::write_torch_state_dict(dir + "/dtypes.pt", d);
  }
  {  // A transposed view: sizes (2,3) strides (3,1) in the file become sizes (3,2) strides (1,3).
    StateDict d;
    d.tensors.push_back(tensor("weight_t", TensorDType::kFloat64, {2, 3}));
    const std::string path = dir + "/transposed.pt";
    texsal::write_torch_state_dict(path, d);
    const std::vector<uint8_t> b = texsal::read_file_bytes(path);
    std::string zip(b.begin(), b.end());
    patch_pickle(zip, "(" + j(2) + j(3) + "t(" + j(3) + j(1) + "t",
                 "(" + j(3) + j(2) + "t(" + j(1) + j(3) + "t");
    texsal::write_file_atomic(path, zip.data(), zip.size());
  }
  {  // texsal's own metadata record beside the tensors.
    StateDict d;
    d.tensors.push_back(tensor("module.fc.weight", TensorDType::kFloat32, {2, 2}));
    d.extra_records["texsal.json"] = R"({"stage": "texture", "imagenet_normalize": false})";
    texsal::write_torch_state_dict(dir + "/extra_record.pt", d);
  }
  return 0;
}
