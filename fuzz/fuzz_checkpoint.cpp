// libFuzzer target for the checkpoint reader (torch_archive.h): the input is a torch.save zip
// archive read from memory, and every tensor of the state dict is converted. texsal::Error is the
// expected outcome of bad input; anything else (a crash, a sanitizer report, another exception
// escaping, a message of more than one line) is a bug.
#include <cstdint>
#include <cstring>
#include <string>

#include "texsal/mesh/error.h"
#include "texsal/nn/torch_archive.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const texsal::StateDict dict = texsal::read_torch_state_dict(data, size, "fuzz.pt");
    // Views are checked when read; converting many large (overlapping) ones is merely slow.
    int64_t budget = int64_t{1} << 18;
    for (const texsal::ArchiveTensor& t : dict.tensors) {
      if (t.numel() > budget) continue;
      budget -= t.numel();
      const std::vector<float> f = t.to_float();
      const std::vector<int64_t> i = t.to_int64();
      if (f.size() != i.size() || static_cast<int64_t>(f.size()) != t.numel()) __builtin_trap();
    }
  } catch (const texsal::Error& e) {
    if (std::strchr(e.what(), '\n')) __builtin_trap();  // the CLI prints it as one line
  }
  return 0;
}
