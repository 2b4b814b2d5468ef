// Ray casting on a triangle mesh with Embree 3: RAII device and scene, batched closest-hit and
// occlusion queries on several threads.
//
// Lifetimes follow Embree's C API: a Scene keeps its Device alive (Embree reference counts), owns
// padded copies of the vertex and index arrays that Embree shares (rtcSetSharedGeometryBuffer, no
// second copy inside Embree), and is immutable after construction, so queries are thread-safe.
// Non-copyable, movable.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// RAII RTCDevice. `config` is Embree's device configuration string (e.g. "threads=2", used only
/// for BVH builds; queries run on the caller's threads). Throws Error if Embree cannot start.
class RaycastDevice {
 public:
  explicit RaycastDevice(const std::string& config = "");
  ~RaycastDevice();
  RaycastDevice(const RaycastDevice&) = delete;
  RaycastDevice& operator=(const RaycastDevice&) = delete;
  RaycastDevice(RaycastDevice&& other) noexcept;
  RaycastDevice& operator=(RaycastDevice&& other) noexcept;
  RTCDevice get() const { return device_; }

 private:
  RTCDevice device_ = nullptr;
};

/// A ray: origin, direction (any length > 0; distances are in units of |dir|), interval.
struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f dir = Eigen::Vector3f::UnitZ();
  float tnear = 0.f;
  float tfar = std::numeric_limits<float>::infinity();
};

/// Closest hit. face == kNone on a miss (then the other fields are unspecified).
/// Barycentrics follow Embree: the point is (1-u-v) p0 + u p1 + v p2 of the face's corners.
struct Hit {
  int32_t face = kNone;
  float u = 0.f, v = 0.f;  ///< barycentrics of corners 1 and 2
  float t = 0.f;           ///< ray parameter: origin + t * dir is the hit point
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();  ///< interpolated corner UV, (0,0) without UVs
  bool front = false;                            ///< the ray hit the counter-clockwise (front) side
};

struct RaycastOptions {
  int threads = 0;        ///< query threads; 0 = hardware concurrency
  int64_t grain = 4096;   ///< rays per task
  bool coherent = false;  ///< hint to Embree that rays in a batch are coherent
};

class RaycastScene {
 public:
  /// Builds a BVH (high quality, robust mode: no misses through shared edges) over `positions`
  /// (#V x 3) and `faces` (#F x 3); `face_uvs`/`uvs` as in TexturedMesh (may be empty). O(#F log
  /// #F). Throws InvalidInputError on out-of-range indices.
  RaycastScene(const RaycastDevice& device, const std::vector<float>& positions,
               const std::vector<int32_t>& faces, const std::vector<int32_t>& face_uvs = {},
               const std::vector<float>& uvs = {});
  /// The mesh's own frame (model units).
  RaycastScene(const RaycastDevice& device, const TexturedMesh& mesh);
  ~RaycastScene();
  RaycastScene(const RaycastScene&) = delete;
  RaycastScene& operator=(const RaycastScene&) = delete;
  RaycastScene(RaycastScene&& other) noexcept;
  RaycastScene& operator=(RaycastScene&& other) noexcept;

  int32_t num_faces() const { return num_faces_; }
  RTCScene get() const { return scene_; }

  /// One closest-hit query (thread-safe).
  Hit intersect(const Ray& ray) const;
  /// True if anything is hit in [tnear, tfar] (thread-safe).
  bool occluded(const Ray& ray) const;
  /// Batched closest hits, hits[i] for rays[i]; parallel over chunks of options.grain rays.
  std::vector<Hit> intersect(const std::vector<Ray>& rays,
                             const RaycastOptions& options = {}) const;
  /// Batched occlusion, 1 = occluded. Packets of 16 within each chunk (see occluded_packets).
  std::vector<uint8_t> occluded(const std::vector<Ray>& rays,
                                const RaycastOptions& options = {}) const;
  /// Corner c (0..2) of face f, in the scene's frame.
  Eigen::Vector3f corner(int32_t f, int c) const {
    const float* p =
        vertices_.data() + 3 * static_cast<size_t>(indices_[3 * static_cast<size_t>(f) + c]);
    return {p[0], p[1], p[2]};
  }
  /// Occlusion of rays[0..n) in packets of 16 on the calling thread; out[i] = 1 if occluded. A
  /// tail of 2-4 or 5-8 rays goes into a packet of 4 or 8 (a packet costs about its width), a
  /// single ray to rtcOccluded1. `coherent` sets Embree's hint; for rays from one eye to nearby
  /// surface points, false measured faster (ConeKernel).
  void occluded_packets(const Ray* rays, int64_t n, uint8_t* out, bool coherent) const;

 private:
  void build(const RaycastDevice& device);
  void release();
  RTCScene scene_ = nullptr;
  std::vector<float> vertices_;    ///< #V x 3 plus padding (Embree reads 16 bytes per vertex)
  std::vector<uint32_t> indices_;  ///< #F x 3 plus padding
  std::vector<float> corner_uvs_;  ///< #F x 6, empty without UVs
  int32_t num_faces_ = 0;
};

}  // namespace texsal
