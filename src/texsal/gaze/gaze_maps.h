// Gaze logs to per-face maps: every sample's ray taken into the mesh's local frame at its own time
// (stimulus.h), cast with Embree (raycast/scene.h), I-VT on the world-space directions (ivt.h),
// and the cone kernel (cone_kernel.h) over the fixation samples.
//
// Which samples count: the kernel and the dwell map use the samples inside a fixation's range
// (after merge and discard) that were valid in the log; gap-filled samples only keep a fixation
// from splitting (the eye was shut), they add no weight. Each counted sample weighs its dt (ivt.h
// time convention).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "texsal/gaze/cone_kernel.h"
#include "texsal/gaze/gaze_log.h"
#include "texsal/gaze/ivt.h"
#include "texsal/gaze/stimulus.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/textured_mesh.h"
#include "texsal/raycast/scene.h"

namespace texsal {

struct GazeOptions {
  IvtOptions ivt;
  ConeKernelOptions kernel;
  int threads = 0;  ///< --threads; 0 = hardware concurrency
};

/// One fixation with the surface point it landed on: the hit of the fixation's valid sample
/// nearest its temporal midpoint that hit the mesh (face == kNone if none did).
struct FixationRecord {
  IvtFixation ivt;
  int32_t face = kNone;
  Eigen::Vector3f barycentric = Eigen::Vector3f::Zero();  ///< weights of corners 0, 1, 2
  Eigen::Vector3d local = Eigen::Vector3d::Zero();        ///< in the mesh file's own coordinates
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
};

struct ParticipantStats {
  int64_t samples = 0;
  int64_t valid = 0;       ///< valid in the log
  int64_t hits = 0;        ///< valid samples whose gaze ray hits the mesh
  int64_t missed = 0;      ///< valid samples whose gaze ray misses it
  int64_t gap_filled = 0;  ///< invalid samples interpolated by the gap fill
  int64_t fixations = 0;
  int64_t merged = 0;
  int64_t discarded = 0;
  int64_t kernel_samples = 0;  ///< samples that went through the kernel
  int64_t occlusion_rays = 0;  ///< occlusion rays the cone kernel cast (statistics)
  double duration_s = 0;       ///< last minus first timestamp
  double fixation_time_s = 0;  ///< sum of fixation durations
};

struct ParticipantMaps {
  std::string name;
  ParticipantStats stats;
  std::vector<double> kernel;  ///< #F, sum of dt * kernel (seconds-weighted, unscaled)
  std::vector<double> dwell;   ///< #F, seconds of fixation samples whose gaze ray hit the face
  std::vector<FixationRecord> fixations;
};

/// Holds the normalised scene and the kernel for one mesh and stimulus. Thread-safe after
/// construction; each process() call is itself parallel.
class GazeProcessor {
 public:
  GazeProcessor(const TexturedMesh& mesh, const Stimulus& stimulus, const GazeOptions& options);
  /// On options.threads threads.
  ParticipantMaps process(const GazeLog& log, const std::string& name) const;
  /// On `threads` threads (0 = hardware concurrency). The kernel runs one fixation at a time
  /// (ConeKernel::accumulate_fixation); with several threads the fixations are shared out to
  /// per-thread sums, so the map depends on the thread count only by the rounding of that sum.
  ParticipantMaps process(const GazeLog& log, const std::string& name, int threads) const;
  const RaycastScene& scene() const { return *scene_; }
  const Normalization& normalization() const { return norm_; }
  int32_t num_faces() const { return num_faces_; }
  /// The local-frame ray of sample s (origin at the gaze origin).
  Ray local_ray(const GazeSample& s) const;

 private:
  Stimulus stimulus_;
  GazeOptions options_;
  Normalization norm_;
  int32_t num_faces_ = 0;
  std::unique_ptr<RaycastDevice> device_;
  std::unique_ptr<RaycastScene> scene_;
  std::unique_ptr<ConeKernel> kernel_;
};

struct GazeStudy {
  std::vector<ParticipantMaps> participants;
  std::vector<float> saliency;      ///< #F, kernel summed over participants, scaled to max 1
  std::vector<float> fixation_map;  ///< #F, dwell seconds summed over participants
};

/// Runs every log (names[i] for logs[i]); progress(i, maps) after each, may be empty. Throws
/// InvalidInputError if no fixation sample of any log sees the mesh (the stimulus frame is
/// probably wrong). With at least as many logs as threads, the logs run in parallel, each on one
/// thread (GazeProcessor::process(log, name, 1)): the result is then the same for any thread
/// count. progress is called in log order, never concurrently, possibly from a worker thread.
GazeStudy process_gaze(const TexturedMesh& mesh, const Stimulus& stimulus,
                       const std::vector<GazeLog>& logs, const std::vector<std::string>& names,
                       const GazeOptions& options,
                       const std::function<void(size_t, const ParticipantMaps&)>& progress = {});

/// Pearson correlation of two equally long vectors (0 if either is constant).
double pearson_cc(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace texsal
