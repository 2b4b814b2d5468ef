// Training samples of a dataset (saliency/dataset.h): the network inputs of each mesh, computed
// once and kept in a preprocessing cache keyed by the content hash of the mesh file (with its
// MTL files and textures) and the preprocessing options, so epochs after the first, and later
// runs, do no geometry work. Torch-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "texsal/saliency/dataset.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::nn {

struct TrainingSample {
  std::string name;
  NetworkInputs inputs;
  std::vector<float> target;     ///< [F] the saliency map
  std::vector<float> fixations;  ///< [F] the fixation map, empty if the dataset has none
};

/// 64-bit FNV-1a over the bytes of the mesh file, the files it references (OBJ: its mtllib files
/// and their map_* textures; glTF: buffer and image URIs; GLB: embedded) and `salt`.
uint64_t mesh_content_hash(const std::string& mesh_path, const std::string& salt = {});

class SampleCache {
 public:
  /// dir "": no cache on disk (every load preprocesses).
  SampleCache(std::string dir, NetworkInputOptions options);

  /// The item's inputs (from the cache, or computed and then written to it atomically), target
  /// and fixations. Throws IOError / InvalidInputError naming the file: a mesh that fails to load
  /// or that the network cannot take (no faces, zero-area faces unless allowed), a missing CSV, a
  /// CSV whose line count is not the mesh's face count. A corrupt cache file is recomputed.
  TrainingSample load(const DatasetItem& item, bool* cache_hit = nullptr) const;

  /// The cache file an item uses (exists or not).
  std::string cache_path(const DatasetItem& item) const;

 private:
  std::string dir_;
  NetworkInputOptions options_;
  std::string salt_;
};

/// Binary serialisation of NetworkInputs (the cache's file format, little-endian, versioned).
std::vector<uint8_t> serialize_inputs(const NetworkInputs& inputs);
/// Returns false for a file of another version or a truncated one.
bool deserialize_inputs(const std::vector<uint8_t>& bytes, NetworkInputs* inputs);

}  // namespace texsal::nn
