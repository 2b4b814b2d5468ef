// Synthetic observers: gaze logs of a simulated 6-DoF VR study, for tests and demos.
//
// The model (one independent observer per participant, seeded by seed and participant index):
// - Scene: the paper's setting. The normalised mesh sits at `center` with radius `radius_m` and
// turns
//   at deg_per_s about +y (clockwise seen from above); samples at rate_hz for duration_s. At the
//   defaults (-15 deg/s, 24 s) the mesh makes exactly one turn.
// - Walk: the head moves in a square of area_m x area_m around the stimulus (eye height drawn
//   uniformly in [eye_height_min_m, eye_height_max_m] per participant), between random waypoints at
//   least min_distance_m from the stimulus axis, at walk_speed_m_s, pausing U(0, max_pause_s) at
//   each. gaze_origin = head_pos; head_dir follows the gaze with a 0.2 s lag.
// - Targets: at each fixation onset a surface point is drawn with probability proportional to
//   attention x area (the attention map is a density on the surface) among the points the eye sees
//   (front-facing, unoccluded), by rejection sampling up to candidate_draws tries; a point uniform
//   inside the drawn face. With probability look_away_probability the observer looks 20-40 deg off
//   the stimulus instead (gaze that misses the mesh).
// - Fixations: duration Gamma(shape fixation_shape, mean fixation_mean_s), at least 0.1 s. During a
//   fixation the gaze follows the target point as it turns (smooth pursuit) from the moving eye,
//   with a fixed per-fixation accuracy offset (Gaussian, accuracy_deg per axis) and per-sample
//   precision noise (Gaussian, noise_deg per axis).
// - Saccades: from the current gaze direction to the next target, amplitude A degrees, duration
//   2.2 A + 21 ms (Carpenter's main sequence), minimum-jerk profile (peak velocity 1.875 A / D,
//   e.g. ~430 deg/s for 10 deg).
// - Blinks: a Poisson process of blink_rate_hz, each U(blink_min_s, blink_max_s) long; blink
// samples
//   are written valid = 0 with zero gaze direction. Fixation plans continue underneath.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "texsal/gaze/gaze_log.h"
#include "texsal/gaze/stimulus.h"
#include "texsal/mesh/textured_mesh.h"

namespace texsal {

struct SimulatorOptions {
  int participants = 30;  ///< --participants
  uint64_t seed = 1;      ///< --seed
  double duration_s = 24.0;
  double rate_hz = 120.0;
  Eigen::Vector3d center{0.0, 1.3, 0.0};
  double radius_m = 0.35;
  double deg_per_s = -15.0;
  double area_m = 3.0;
  double min_distance_m = 0.9;
  double eye_height_min_m = 1.55;
  double eye_height_max_m = 1.80;
  double walk_speed_m_s = 0.3;
  double max_pause_s = 3.0;
  double fixation_mean_s = 0.30;
  double fixation_shape = 4.0;
  double accuracy_deg = 0.3;
  double noise_deg = 0.05;
  double blink_rate_hz = 0.25;
  double blink_min_s = 0.10;
  double blink_max_s = 0.25;
  double look_away_probability = 0.03;
  int candidate_draws = 400;
};

struct SimulatedStudy {
  Stimulus stimulus;          ///< mesh left empty; the caller sets the path it writes
  std::vector<GazeLog> logs;  ///< one per participant
};

/// `attention` #F non-negative values, not all zero (InvalidInputError otherwise).
SimulatedStudy simulate_observers(const TexturedMesh& mesh, const std::vector<float>& attention,
                                  const SimulatorOptions& options = {});

}  // namespace texsal
