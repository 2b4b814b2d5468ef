// Small helpers shared by the bench programs: timing (median of runs), generated meshes.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "support/lat_long_sphere.h"
#include "texsal/mesh/textured_mesh.h"

namespace texsal::bench {

/// The repository's test corpus (tests/data): meshes/, reference/ and MANIFEST.txt.
inline std::string corpus_dir() {
  return TEXSAL_CORPUS_DIR;
}

/// The folder the mesh benchmarks read, laid out as tests/data/meshes (e.g. a copy of a larger
/// collection with the same sub-folders). Default: the corpus's meshes/; `--assets DIR` on a
/// bench's command line (see take_assets_flag) or the environment variable TEXSAL_BENCH_ASSETS
/// overrides.
inline std::string& assets_dir() {
  static std::string dir = [] {
    const char* env = std::getenv("TEXSAL_BENCH_ASSETS");
    return env && *env ? std::string(env) : corpus_dir() + "/meshes";
  }();
  return dir;
}

/// Removes `--assets DIR` from argv (so the positional arguments keep their places) and sets
/// assets_dir(). Returns false (after printing why) if DIR is missing.
inline bool take_assets_flag(int& argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) != "--assets") continue;
    if (i + 1 >= argc) {
      std::fprintf(stderr, "--assets needs a folder (laid out as tests/data/meshes)\n");
      return false;
    }
    assets_dir() = argv[i + 1];
    for (int j = i; j + 2 <= argc; ++j) argv[j] = argv[j + 2];
    argc -= 2;
    break;
  }
  return true;
}

/// assets_dir() + "/" + rel, or "" (after printing that it is left out) if that file is missing.
inline std::string asset(const std::string& rel) {
  const std::string path = assets_dir() + "/" + rel;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
    return path;
  }
  std::printf("(%s: not in %s, left out; --assets DIR reads another folder)\n", rel.c_str(),
              assets_dir().c_str());
  return "";
}

/// Runs fn `runs` times and returns the median wall time in seconds.
inline double median_seconds(int runs, const std::function<void()>& fn) {
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const auto a = std::chrono::steady_clock::now();
    fn();
    const auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double>(b - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

/// The median of v (the mean of the middle two for an even count); 0 for none.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// "a,b,,c" -> {"a", "b", "c"}.
inline std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

using test::lat_long_sphere;

}  // namespace texsal::bench
