#include "texsal/gaze/simulator.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "texsal/gaze/ivt.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/raycast/scene.h"
#include "texsal/util/parallel.h"

namespace texsal {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Tangent basis of a unit direction.
void tangents(const Eigen::Vector3d& d, Eigen::Vector3d* t1, Eigen::Vector3d* t2) {
  const Eigen::Vector3d up =
      std::abs(d.y()) < 0.95 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  *t1 = d.cross(up).normalized();
  *t2 = t1->cross(d);
}

Eigen::Vector3d perturb(const Eigen::Vector3d& d, double ax_rad, double ay_rad) {
  Eigen::Vector3d t1, t2;
  tangents(d, &t1, &t2);
  return (d + std::tan(ax_rad) * t1 + std::tan(ay_rad) * t2).normalized();
}

Eigen::Vector3d slerp(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double s) {
  const double om = angle_between(a, b);
  if (om < 1e-9) return b;
  const double so = std::sin(om);
  return ((std::sin((1 - s) * om) / so) * a + (std::sin(s * om) / so) * b).normalized();
}

struct Context {
  const SimulatorOptions& opt;
  const Stimulus& stim;
  const RaycastScene& scene;
  const std::vector<float>& centers;
  const std::vector<float>& normals;
  const std::vector<float>& positions;  // normalised
  const std::vector<int32_t>& faces;
  const std::vector<double>& face_cdf;  // cumulative attention x area, last entry = total
};

struct Target {
  bool away = false;
  Eigen::Vector3d local = Eigen::Vector3d::Zero();       // point on the mesh, local frame
  Eigen::Vector3d world_dir = Eigen::Vector3d::UnitZ();  // for look-away targets
  double off_x = 0, off_y = 0;                           // accuracy offset, radians
};

Target choose_target(const Context& c, std::mt19937_64& rng, double t, const Eigen::Vector3d& eye) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> acc(0.0, c.opt.accuracy_deg * kDeg);
  Target tg;
  tg.off_x = acc(rng);
  tg.off_y = acc(rng);
  const Pose pose = pose_at(c.stim, t);
  if (uni(rng) < c.opt.look_away_probability) {
    tg.away = true;
    const Eigen::Vector3d to_c = (c.stim.center - eye).normalized();
    Eigen::Vector3d t1, t2;
    tangents(to_c, &t1, &t2);
    const double ang = (20.0 + 20.0 * uni(rng)) * kDeg, phi = 2 * kPi * uni(rng);
    tg.world_dir =
        (std::cos(ang) * to_c + std::sin(ang) * (std::cos(phi) * t1 + std::sin(phi) * t2))
            .normalized();
    return tg;
  }
  const Eigen::Vector3f e = pose.to_local(eye).cast<float>();
  for (int k = 0; k < c.opt.candidate_draws; ++k) {
    const double x = uni(rng) * c.face_cdf.back();
    const int32_t f = static_cast<int32_t>(std::min<size_t>(
        std::upper_bound(c.face_cdf.begin(), c.face_cdf.end(), x) - c.face_cdf.begin(),
        c.face_cdf.size() - 1));
    double r1 = std::sqrt(uni(rng)), r2 = uni(rng);
    const double w0 = 1 - r1, w1 = r1 * (1 - r2), w2 = r1 * r2;
    Eigen::Vector3f q = Eigen::Vector3f::Zero();
    const double w[3] = {w0, w1, w2};
    for (int k2 = 0; k2 < 3; ++k2) {
      const int32_t v = c.faces[3 * f + k2];
      q += static_cast<float>(w[k2]) *
           Eigen::Vector3f(c.positions[3 * v], c.positions[3 * v + 1], c.positions[3 * v + 2]);
    }
    const Eigen::Vector3f n(c.normals[3 * f], c.normals[3 * f + 1], c.normals[3 * f + 2]);
    if (!(n.dot(e - q) > 0.f)) continue;
    Ray r;
    r.origin = e;
    r.dir = q - e;
    r.tfar = 1.f - 1e-4f;
    if (c.scene.occluded(r)) continue;
    tg.local = q.cast<double>();
    return tg;
  }
  // Nothing drawn was visible: look at the visible point towards the mesh centre.
  Ray r;
  r.origin = e;
  r.dir = -e;
  const Hit h = c.scene.intersect(r);
  tg.local =
      h.face != kNone ? Eigen::Vector3d((e + h.t * r.dir).cast<double>()) : Eigen::Vector3d::Zero();
  return tg;
}

GazeLog simulate_one(const Context& c, int participant) {
  const SimulatorOptions& o = c.opt;
  std::seed_seq seq{static_cast<uint32_t>(o.seed), static_cast<uint32_t>(o.seed >> 32),
                    static_cast<uint32_t>(participant), 0x5a11u};
  std::mt19937_64 rng(seq);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, o.noise_deg * kDeg);
  const double half = 0.5 * o.area_m;
  const double cx = o.center.x(), cz = o.center.z();
  auto waypoint = [&]() {
    for (;;) {
      const double x = cx - half + o.area_m * uni(rng), z = cz - half + o.area_m * uni(rng);
      if (std::hypot(x - cx, z - cz) >= o.min_distance_m) return Eigen::Vector2d(x, z);
    }
  };
  const double height = o.eye_height_min_m + (o.eye_height_max_m - o.eye_height_min_m) * uni(rng);
  Eigen::Vector2d pos = waypoint(), goal = waypoint();
  double pause = o.max_pause_s * uni(rng);
  const int64_t n = static_cast<int64_t>(std::llround(o.duration_s * o.rate_hz));
  const double dt = 1.0 / o.rate_hz;
  std::exponential_distribution<double> blink_gap(std::max(1e-9, o.blink_rate_hz));
  double blink_start = o.blink_rate_hz > 0 ? blink_gap(rng) : 1e300;
  double blink_end = blink_start + o.blink_min_s + (o.blink_max_s - o.blink_min_s) * uni(rng);
  std::gamma_distribution<double> fix_dur(o.fixation_shape, o.fixation_mean_s / o.fixation_shape);

  auto target_dir = [&](const Target& tg, double t, const Eigen::Vector3d& eye) {
    const Eigen::Vector3d d =
        tg.away ? tg.world_dir : (pose_at(c.stim, t).to_world(tg.local) - eye).normalized();
    return perturb(d, tg.off_x, tg.off_y);
  };

  GazeLog log;
  log.path = "participant_" + std::to_string(participant + 1);
  log.samples.reserve(n);
  Eigen::Vector3d eye(pos.x(), height, pos.y());
  Target target = choose_target(c, rng, 0.0, eye);
  Eigen::Vector3d gaze = target_dir(target, 0.0, eye);
  Eigen::Vector3d head = gaze;
  bool saccade = false;
  double fix_end = std::max(0.1, fix_dur(rng));
  double sac_start = 0, sac_dur = 0;
  Eigen::Vector3d sac_from = gaze;
  for (int64_t i = 0; i < n; ++i) {
    const double t = i * dt;
    // Walk.
    if (pause > 0) {
      pause -= dt;
    } else {
      const Eigen::Vector2d d = goal - pos;
      const double step = o.walk_speed_m_s * dt;
      if (d.norm() <= step) {
        pos = goal;
        goal = waypoint();
        pause = o.max_pause_s * uni(rng);
      } else {
        pos += d.normalized() * step;
      }
    }
    eye = {pos.x(), height, pos.y()};
    // Events.
    if (!saccade && t >= fix_end) {
      sac_from = gaze;
      target = choose_target(c, rng, t, eye);
      const double amp = angle_between(sac_from, target_dir(target, t, eye)) / kDeg;
      sac_start = t;
      sac_dur = (2.2 * amp + 21.0) / 1000.0;
      saccade = true;
    }
    if (saccade && t >= sac_start + sac_dur) {
      saccade = false;
      fix_end = t + std::max(0.1, fix_dur(rng));
    }
    if (saccade) {
      const double tau = (t - sac_start) / sac_dur;
      const double s = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
      gaze = slerp(sac_from, target_dir(target, t, eye), s);
    } else {
      gaze = target_dir(target, t, eye);
    }
    // Blinks.
    while (t > blink_end) {
      blink_start = blink_end + blink_gap(rng);
      blink_end = blink_start + o.blink_min_s + (o.blink_max_s - o.blink_min_s) * uni(rng);
    }
    const bool blink = t >= blink_start && t <= blink_end;
    const double a = 1.0 - std::exp(-dt / 0.2);
    head = ((1 - a) * head + a * gaze).normalized();
    GazeSample smp;
    smp.time_s = t;
    smp.gaze_origin = eye;
    smp.head_pos = eye;
    smp.head_dir = head;
    smp.valid = !blink;
    smp.gaze_dir = blink ? Eigen::Vector3d::Zero() : perturb(gaze, noise(rng), noise(rng));
    log.samples.push_back(smp);
  }
  return log;
}

}  // namespace

SimulatedStudy simulate_observers(const TexturedMesh& mesh, const std::vector<float>& attention,
                                  const SimulatorOptions& opt) {
  const int32_t nf = mesh.num_faces();
  if (static_cast<int64_t>(attention.size()) != nf) {
    throw InvalidInputError("attention map has " + std::to_string(attention.size()) +
                            " values but the mesh has " + std::to_string(nf) +
                            " faces; give one value per face in the mesh's face order");
  }
  if (opt.participants < 1) throw InvalidInputError("--participants must be >= 1");
  if (!(opt.rate_hz > 0) || !(opt.duration_s > 0)) {
    throw InvalidInputError("the sampling rate and the duration must be > 0");
  }
  if (2 * opt.min_distance_m >= std::sqrt(2.0) * opt.area_m) {
    throw InvalidInputError("the walking area is too small for the minimum viewing distance");
  }
  const Normalization norm = network_normalization(mesh.positions);
  const std::vector<float> local = apply_normalization(mesh.positions, norm);
  const FaceGeometry geo = compute_face_geometry(local, mesh.faces);
  std::vector<double> w(nf);
  double total = 0;
  for (int32_t f = 0; f < nf; ++f) {
    if (!std::isfinite(attention[f]) || attention[f] < 0) {
      throw InvalidInputError("attention value of face " + std::to_string(f) +
                              " is negative or not finite; the map must be >= 0");
    }
    w[f] = static_cast<double>(attention[f]) * geo.areas[f];
    total += w[f];
  }
  if (!(total > 0)) {
    throw InvalidInputError("the attention map is zero on every face of non-zero area");
  }
  std::vector<double> cdf(nf);
  double run = 0;
  for (int32_t f = 0; f < nf; ++f) cdf[f] = (run += w[f]);
  RaycastDevice device;
  const RaycastScene scene(device, local, mesh.faces);
  SimulatedStudy study;
  Stimulus& s = study.stimulus;
  s.center = opt.center;
  s.radius_m = opt.radius_m;
  s.axis = Eigen::Vector3d::UnitY();
  s.deg_per_s = opt.deg_per_s;
  s.start_deg = 0;
  s.start_time_s = 0;
  const Context ctx{opt, s, scene, geo.centers, geo.normals, local, mesh.faces, cdf};
  study.logs.resize(opt.participants);
  parallel_chunks(opt.participants, resolve_threads(0), 1, [&](int64_t b, int64_t e, int) {
    for (int64_t p = b; p < e; ++p) study.logs[p] = simulate_one(ctx, static_cast<int>(p));
  });
  return study;
}

}  // namespace texsal
