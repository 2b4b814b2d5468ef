#include "fuzz_reader.h"

// Inputs starting with "glTF" are binary glTF, others are parsed as .gltf JSON.
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool glb =
      size >= 4 && data[0] == 'g' && data[1] == 'l' && data[2] == 'T' && data[3] == 'F';
  return fuzz_load(data, size, glb ? ".glb" : ".gltf");
}
