// The pipeline on hand-made logs: rays taken into the turning mesh's frame at their own time,
// counts of invalid and missed samples, dwell and kernel maps.
#include "texsal/gaze/gaze_maps.h"

#include <gtest/gtest.h>

#include <set>

#include "gaze_test_util.h"
#include "support/test_helpers.h"
#include "texsal/gaze/simulator.h"
#include "texsal/mesh/error.h"

namespace texsal {
namespace {

Stimulus turntable() {
  Stimulus s;
  s.center = {0, 1.3, 0};
  s.radius_m = 0.35;
  s.axis = {0, 1, 0};
  s.deg_per_s = -15.0;
  s.source_path = "test-stimulus.json";
  return s;
}

GazeLog fixed_gaze_log(int n, double rate, const Eigen::Vector3d& eye, const Eigen::Vector3d& dir) {
  GazeLog log;
  log.path = "fixed.csv";
  for (int i = 0; i < n; ++i) {
    GazeSample s;
    s.time_s = i / rate;
    s.gaze_origin = eye;
    s.gaze_dir = dir.normalized();
    s.valid = true;
    log.samples.push_back(s);
  }
  return log;
}

TEST(GazeMaps, FixedWorldGazeAtATurningMeshMovesAcrossItsLocalFrame) {
  const TexturedMesh sphere = test::icosphere(4);  // normalisation is the identity
  GazeOptions opt;
  opt.threads = 2;
  const GazeProcessor proc(sphere, turntable(), opt);
  const Eigen::Vector3d eye(0, 1.3, 2.0), dir(0, 0, -1);
  // The world hit point stays at the front of the sphere while the local one moves: +z at 0 s;
  // after 6 s at -15 deg/s, R(-90 deg about +y) has brought local +x to world +z; after 12 s, -z.
  for (double t : {0.0, 6.0, 12.0}) {
    GazeSample s;
    s.time_s = t;
    s.gaze_origin = eye;
    s.gaze_dir = dir;
    s.valid = true;
    const Ray r = proc.local_ray(s);
    const Hit h = proc.scene().intersect(r);
    ASSERT_NE(h.face, kNone) << t;
    const Eigen::Vector3d local = (r.origin + h.t * r.dir).cast<double>();
    const Eigen::Vector3d world = pose_at(turntable(), t).to_world(local);
    // The world hit point is fixed: the front of the sphere towards the eye.
    EXPECT_NEAR((world - Eigen::Vector3d(0, 1.3, 0.35)).norm(), 0.0, 0.35 * 0.01) << t;
    const Eigen::Vector3d expected_local = t == 0.0   ? Eigen::Vector3d(0, 0, 1)
                                           : t == 6.0 ? Eigen::Vector3d(1, 0, 0)
                                                      : Eigen::Vector3d(0, 0, -1);
    EXPECT_NEAR((local - expected_local).norm(), 0.0, 0.01) << t;
  }
  // The whole 24 s log: one fixation (the world direction never moves) whose dwell sweeps the
  // equator of the local frame.
  const ParticipantMaps m = proc.process(fixed_gaze_log(24 * 120, 120.0, eye, dir), "fixed");
  EXPECT_EQ(m.stats.fixations, 1);
  EXPECT_EQ(m.stats.hits, 24 * 120);
  std::set<int32_t> faces;
  double dwell = 0;
  for (int32_t f = 0; f < proc.num_faces(); ++f) {
    if (m.dwell[f] > 0) faces.insert(f);
    dwell += m.dwell[f];
  }
  EXPECT_GT(faces.size(), 40u);  // a static mesh would collect everything on one face
  EXPECT_NEAR(dwell, 24.0, 1e-6);
}

TEST(GazeMaps, InvalidSamplesAndGazeMissingTheMeshAreCounted) {
  const TexturedMesh sphere = test::icosphere(3);
  GazeOptions opt;
  opt.threads = 2;
  opt.kernel.occlusion = true;
  Stimulus still = turntable();
  still.deg_per_s = 0;
  const GazeProcessor proc(sphere, still, opt);
  const Eigen::Vector3d eye(0, 1.3, 2.0);
  GazeLog log;
  log.path = "counts.csv";
  for (int i = 0; i < 240; ++i) {
    GazeSample s;
    s.time_s = i / 120.0;
    s.gaze_origin = eye;
    // Samples 0..119 look at the mesh, 120..179 20 degrees beside it, 180..239 at it again.
    s.gaze_dir = i >= 120 && i < 180 ? test::dir_deg(20.0) : test::dir_deg(0.0);
    // 15 invalid samples: three blinks of 5 (41 ms, gap-filled) at 30, 90 and 200.
    s.valid = !((i >= 30 && i < 35) || (i >= 90 && i < 95) || (i >= 200 && i < 205));
    log.samples.push_back(s);
  }
  const ParticipantMaps m = proc.process(log, "counts");
  EXPECT_EQ(m.stats.samples, 240);
  EXPECT_EQ(m.stats.valid, 225);
  EXPECT_EQ(m.stats.missed, 60);
  EXPECT_EQ(m.stats.hits, 165);
  EXPECT_EQ(m.stats.gap_filled, 15);
  EXPECT_EQ(m.stats.fixations, 3);  // on, beside, on again
  // Kernel samples are the valid ones inside fixations: gap-filled samples add nothing.
  EXPECT_LE(m.stats.kernel_samples, 225);
  double dwell = 0;
  for (double d : m.dwell) dwell += d;
  // Dwell counts only fixation samples that hit the mesh; the looking-away fixation adds none.
  EXPECT_GT(dwell, 1.0);
  EXPECT_LT(dwell, 165 / 120.0 + 1e-9);
}

TEST(GazeMaps, StudyIsScaledToMaxOneAndANeverSeenMeshIsAnError) {
  const TexturedMesh sphere = test::icosphere(3);
  GazeOptions opt;
  opt.threads = 2;
  Stimulus still = turntable();
  still.deg_per_s = 0;
  const GazeLog a = fixed_gaze_log(120, 120.0, {0, 1.3, 2}, {0, 0, -1});
  const GazeStudy study = process_gaze(sphere, still, {a, a}, {"a", "b"}, opt);
  ASSERT_EQ(study.saliency.size(), static_cast<size_t>(sphere.num_faces()));
  EXPECT_FLOAT_EQ(*std::max_element(study.saliency.begin(), study.saliency.end()), 1.f);
  double dwell = 0;
  for (float d : study.fixation_map) dwell += d;
  EXPECT_NEAR(dwell, 2.0, 1e-5);  // two participants, 1 s each
  const GazeLog away = fixed_gaze_log(120, 120.0, {0, 1.3, 2}, {0, 0, 1});
  try {
    process_gaze(sphere, still, {away}, {"away"}, opt);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("test-stimulus.json: no fixation sample"),
              std::string::npos)
        << e.what();
  }
}

TEST(GazeMaps, StudyDoesNotDependOnTheThreadCountAndReportsProgressInOrder) {
  // Logs run in parallel, each on one thread, fixation after fixation: bit-for-bit the
  // single-thread result for any thread count.
  TexturedMesh sphere = test::icosphere(4);
  std::vector<float> attention(sphere.num_faces(), 1.f);
  SimulatorOptions sim;
  sim.participants = 4;
  sim.duration_s = 4.0;
  sim.seed = 3;
  const SimulatedStudy study = simulate_observers(sphere, attention, sim);
  const std::vector<std::string> names = {"p0", "p1", "p2", "p3"};
  std::vector<GazeStudy> results;
  for (int threads : {1, 2, 3}) {
    GazeOptions opt;
    opt.threads = threads;
    std::vector<size_t> order;
    results.push_back(process_gaze(sphere, study.stimulus, study.logs, names, opt,
                                   [&](size_t i, const ParticipantMaps& m) {
                                     EXPECT_EQ(m.name, names[i]);
                                     order.push_back(i);
                                   }));
    EXPECT_EQ(order, (std::vector<size_t>{0, 1, 2, 3})) << threads << " threads";
  }
  for (size_t r = 1; r < results.size(); ++r) {
    EXPECT_EQ(results[r].saliency, results[0].saliency) << r;
    EXPECT_EQ(results[r].fixation_map, results[0].fixation_map) << r;
    for (size_t p = 0; p < names.size(); ++p)
      EXPECT_EQ(results[r].participants[p].kernel, results[0].participants[p].kernel) << r;
  }
  double total = 0;
  for (float v : results[0].saliency) total += v;
  EXPECT_GT(total, 10.0);

  // One log split over threads: the fixations are shared out, and each is processed on its own
  // (nothing carried from one to the next), so only the rounding of the per-thread sums differs
  // from the single-thread map.
  GazeOptions opt;
  const GazeProcessor proc(sphere, study.stimulus, opt);
  const ParticipantMaps one = proc.process(study.logs[0], "p0", 1);
  const ParticipantMaps two = proc.process(study.logs[0], "p0", 2);
  const ParticipantMaps again = proc.process(study.logs[0], "p0", 2);
  double diff = 0, sum = 0, diff_again = 0;
  for (size_t f = 0; f < one.kernel.size(); ++f) {
    diff += std::abs(one.kernel[f] - two.kernel[f]);
    diff_again += std::abs(two.kernel[f] - again.kernel[f]);
    sum += one.kernel[f];
  }
  EXPECT_GT(sum, 0.1);
  EXPECT_LT(diff / sum, 1e-12);
  EXPECT_LT(diff_again / sum, 1e-12);
  EXPECT_EQ(one.stats.occlusion_rays, two.stats.occlusion_rays);
  EXPECT_GT(one.stats.occlusion_rays, 0);
  EXPECT_EQ(one.dwell, two.dwell);
}

}  // namespace
}  // namespace texsal
