// PyTorch checkpoint files (torch.save's zip format) read and written without LibTorch.
//
// The published training script saves `torch.save(model.state_dict())` of an nn.DataParallel model:
// a zip archive `<name>/data.pkl` (pickle protocol 2 of a collections.OrderedDict with a
// `_metadata` attribute, keys prefixed `module.`), one `<name>/data/<key>` record per storage, and
// `<name>/version`. LibTorch 1.13's torch::pickle_load rejects that OrderedDict, so texsal reads
// the archive itself: a small zip reader (stored entries, as torch writes them) and an unpickler
// for the opcodes torch.save emits. Writing produces the same layout (an OrderedDict, so Python's
// torch.load + load_state_dict take it as is) plus optional extra records (texsal metadata), which
// torch.load ignores.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace texsal {

enum class TensorDType {
  kFloat32,
  kFloat64,
  kFloat16,
  kInt64,
  kInt32,
  kInt16,
  kInt8,
  kUInt8,
  kBool
};

size_t dtype_size(TensorDType dtype);
const char* dtype_name(TensorDType dtype);

/// One tensor of a state dict: a strided view into a storage.
struct ArchiveTensor {
  std::string name;
  TensorDType dtype = TensorDType::kFloat32;
  std::vector<int64_t> shape;
  std::vector<int64_t> strides;                         ///< in elements
  int64_t storage_offset = 0;                           ///< in elements
  std::shared_ptr<const std::vector<uint8_t>> storage;  ///< raw little-endian bytes

  /// Throws InvalidInputError if the sizes are negative or their product overflows int64.
  int64_t numel() const;
  bool is_contiguous() const;
  /// "" when the view is well formed: as many strides as sizes, no negative size, stride or
  /// offset, and every element inside the storage (checked without overflow); else what is wrong.
  std::string view_problem() const;
  /// The values in C order as float (any floating or integer dtype), and as int64. Throw
  /// InvalidInputError naming the tensor when view_problem() is not "".
  std::vector<float> to_float() const;
  std::vector<int64_t> to_int64() const;
};

struct StateDict {
  std::vector<ArchiveTensor> tensors;  ///< in the file's order
  /// Records of the archive other than data.pkl, data/* and version (e.g. "texsal.json").
  std::map<std::string, std::string> extra_records;

  const ArchiveTensor* find(const std::string& name) const;
};

/// Reads a torch.save zip archive holding a dict or OrderedDict of tensors (a state_dict).
/// Throws InvalidInputError naming the file and what is wrong: not a zip (e.g. the legacy pre-1.6
/// format, or a TorchScript/pickled-model file), truncated, compressed records, an unsupported
/// pickle opcode or object, a value that is not a tensor, a tensor outside its storage. The file
/// is untrusted: every size, offset and count in it is checked before use.
StateDict read_torch_state_dict(const std::string& path);
/// The same from `size` bytes in memory (a fuzzer, a download); `name` stands for the file in
/// error messages. The bytes are copied where the result needs them (storages, extra records).
StateDict read_torch_state_dict(const uint8_t* data, size_t size, const std::string& name);

/// Writes `dict` as torch.save(OrderedDict) would (archive folder "archive", storages one per
/// tensor, contiguous), with the extra records added. Atomic.
void write_torch_state_dict(const std::string& path, const StateDict& dict);

}  // namespace texsal
