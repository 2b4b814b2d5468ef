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

std::string le(uint64_t v, int bytes) {
  std::string s;
  for (int k = 0; k < bytes; ++k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
  return s;
}

// The writer's archive in zip64 form, as a writer of archives over 4 GB puts it: every
// directory entry's sizes and offset 0xffffffff with the values in a zip64 extra field, and a
// zip64 end of directory record and locator before the end of directory record.
std::string to_zip64(const std::string& zip) {
  auto rd = [&](size_t at, int n) {
    uint64_t v = 0;
    for (int k = n; k-- > 0;) v = (v << 8) | static_cast<unsigned char>(zip[at + k]);
    return v;
  };
  const size_t eocd = zip.size() - 22, count = rd(eocd + 10, 2), cd = rd(eocd + 16, 4);
  std::string out = zip.substr(0, cd), dir;
  for (size_t e = 0, p = cd; e < count; ++e) {
    const size_t name_len = rd(p + 28, 2), extra_len = rd(p + 30, 2), comment_len = rd(p + 32, 2);
    std::string entry = zip.substr(p, 46 + name_len);
    const uint64_t csize = rd(p + 20, 4), usize = rd(p + 24, 4), local = rd(p + 42, 4);
    entry.replace(20, 4, le(0xffffffffu, 4));
    entry.replace(24, 4, le(0xffffffffu, 4));
    entry.replace(42, 4, le(0xffffffffu, 4));
    entry.replace(30, 2, le(28, 2));
    entry += le(1, 2) + le(24, 2) + le(usize, 8) + le(csize, 8) + le(local, 8);
    dir += entry;
    p += 46 + name_len + extra_len + comment_len;
  }
  const size_t cd64 = out.size();
  out += dir;
  const size_t z64 = out.size();
  out += le(0x06064b50, 4) + le(44, 8) + le(45, 2) + le(45, 2) + le(0, 4) + le(0, 4) +
         le(count, 8) + le(count, 8) + le(dir.size(), 8) + le(cd64, 8);
  out += le(0x07064b50, 4) + le(0, 4) + le(z64, 8) + le(1, 4);
  out += le(0x06054b50, 4) + le(0, 4) + le(0xffff, 2) + le(0xffff, 2) + le(0xffffffffu, 4) +
         le(0xffffffffu, 4) + le(0, 2);
  return out;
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
  {  // The same module in zip64 form.
    StateDict d;
    d.tensors.push_back(tensor("module.conv.weight", TensorDType::kFloat32, {2, 3}));
    const std::string path = dir + "/zip64.pt";
    texsal::write_torch_state_dict(path, d);
    const std::vector<uint8_t> b = texsal::read_file_bytes(path);
    const std::string zip = to_zip64(std::string(b.begin(), b.end()));
    texsal::write_file_atomic(path, zip.data(), zip.size());
  }
  return 0;
}
