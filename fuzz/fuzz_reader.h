// Shared body of the reader fuzzers: the input is written to a file with the given extension and
// loaded; texsal::Error is the expected outcome of bad input, anything else (a crash, a sanitizer
// report, another exception escaping) is a bug.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"

inline int fuzz_load(const uint8_t* data, size_t size, const char* ext) {
  static const std::string path = "/tmp/texsal-fuzz-" + std::to_string(::getpid()) + ext;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  texsal::LoadOptions options;
  options.require_images = false;
  try {
    const texsal::TexturedMesh mesh = texsal::load_mesh(path, options);
    const texsal::Topology topo = texsal::build_topology(mesh);
    (void)texsal::compute_rings(topo);
  } catch (const texsal::Error&) {
  }
  return 0;
}
