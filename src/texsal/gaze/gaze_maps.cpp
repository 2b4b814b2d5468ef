#include "texsal/gaze/gaze_maps.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "texsal/mesh/error.h"
#include "texsal/util/parallel.h"

namespace texsal {

GazeProcessor::GazeProcessor(const TexturedMesh& mesh, const Stimulus& stimulus,
                             const GazeOptions& options)
    : stimulus_(stimulus), options_(options) {
  norm_ = network_normalization(mesh.positions);
  const std::vector<float> local = apply_normalization(mesh.positions, norm_);
  num_faces_ = mesh.num_faces();
  const int threads = resolve_threads(options.threads);
  device_ = std::make_unique<RaycastDevice>("threads=" + std::to_string(threads));
  scene_ = std::make_unique<RaycastScene>(*device_, local, mesh.faces, mesh.face_uvs, mesh.uvs);
  FaceGeometry geo = compute_face_geometry(local, mesh.faces);
  kernel_ = std::make_unique<ConeKernel>(*scene_, std::move(geo.centers), std::move(geo.normals),
                                         options.kernel, stimulus.radius_m);
}

Ray GazeProcessor::local_ray(const GazeSample& s) const {
  const Pose pose = pose_at(stimulus_, s.time_s);
  Ray r;
  r.origin = pose.to_local(s.gaze_origin).cast<float>();
  r.dir = pose.dir_to_local(s.gaze_dir).normalized().cast<float>();
  return r;
}

ParticipantMaps GazeProcessor::process(const GazeLog& log, const std::string& name) const {
  return process(log, name, options_.threads);
}

ParticipantMaps GazeProcessor::process(const GazeLog& log, const std::string& name,
                                       int threads_in) const {
  const int64_t n = static_cast<int64_t>(log.samples.size());
  const int threads = resolve_threads(threads_in);
  ParticipantMaps m;
  m.name = name;
  m.kernel.assign(num_faces_, 0.0);
  m.dwell.assign(num_faces_, 0.0);
  ParticipantStats& st = m.stats;
  st.samples = n;
  if (n == 0) return m;
  st.duration_s = log.samples.back().time_s - log.samples.front().time_s;

  // Local rays and hits of the valid samples.
  std::vector<Ray> rays(n);
  std::vector<Hit> hits(n);
  parallel_chunks(n, threads, 2048, [&](int64_t b, int64_t e, int) {
    for (int64_t i = b; i < e; ++i) {
      if (!log.samples[i].valid) continue;
      rays[i] = local_ray(log.samples[i]);
      hits[i] = scene_->intersect(rays[i]);
    }
  });
  std::vector<double> time(n);
  std::vector<Eigen::Vector3d> dirs(n);
  std::vector<uint8_t> valid(n);
  for (int64_t i = 0; i < n; ++i) {
    const GazeSample& s = log.samples[i];
    time[i] = s.time_s;
    dirs[i] = s.valid ? s.gaze_dir : Eigen::Vector3d::UnitZ();
    valid[i] = s.valid ? 1 : 0;
    if (s.valid) {
      ++st.valid;
      if (hits[i].face != kNone) ++st.hits;
    }
  }
  st.missed = st.valid - st.hits;

  const IvtResult ivt = classify_ivt(time, dirs, valid, options_.ivt);
  st.gap_filled = ivt.num_gap_filled;
  st.merged = ivt.num_merged;
  st.discarded = ivt.num_discarded;
  st.fixations = static_cast<int64_t>(ivt.fixations.size());

  std::vector<int64_t> counted;
  std::vector<int64_t> fixation_begin;  // per fixation: offset into counted (+ end)
  for (const IvtFixation& f : ivt.fixations) {
    st.fixation_time_s += f.duration_s();
    fixation_begin.push_back(static_cast<int64_t>(counted.size()));
    for (int64_t i = f.first; i <= f.last; ++i)
      if (valid[i]) counted.push_back(i);
    FixationRecord rec;
    rec.ivt = f;
    const double mid = 0.5 * (f.start_s + f.end_s);
    double best = 1e300;
    for (int64_t i = f.first; i <= f.last; ++i) {
      if (!valid[i] || hits[i].face == kNone) continue;
      const double d = std::abs(time[i] - mid);
      if (d < best) {
        best = d;
        const Hit& h = hits[i];
        rec.face = h.face;
        rec.barycentric = {1.f - h.u - h.v, h.u, h.v};
        const Eigen::Vector3d p = (rays[i].origin + h.t * rays[i].dir).cast<double>();
        rec.local = p / norm_.scale + norm_.center;
        rec.uv = h.uv;
      }
    }
    m.fixations.push_back(rec);
  }
  st.kernel_samples = static_cast<int64_t>(counted.size());
  for (int64_t i : counted)
    if (hits[i].face != kNone) m.dwell[hits[i].face] += ivt.sample_dt[i];

  // Kernel, one fixation at a time (ConeKernel::accumulate_fixation carries nothing from one to
  // the next). One thread: in order into the map itself. Several: fixations handed out to
  // per-thread accumulators, so only the rounding of the final sum depends on the threads.
  fixation_begin.push_back(static_cast<int64_t>(counted.size()));
  const int64_t nfix = static_cast<int64_t>(fixation_begin.size()) - 1;
  std::vector<KernelSample> ks(counted.size());
  for (size_t k = 0; k < counted.size(); ++k) {
    const int64_t i = counted[k];
    ks[k] = {rays[i].origin, rays[i].dir, ivt.sample_dt[i], static_cast<uint64_t>(i)};
  }
  auto run = [&](int64_t f, double* out, ConeScratch& scratch) {
    kernel_->accumulate_fixation(ks.data() + fixation_begin[f],
                                 fixation_begin[f + 1] - fixation_begin[f], out, scratch);
  };
  if (threads == 1 || nfix <= 1) {
    ConeScratch scratch;
    for (int64_t f = 0; f < nfix; ++f) run(f, m.kernel.data(), scratch);
    st.occlusion_rays = scratch.rays_cast;
    return m;
  }
  std::vector<std::vector<double>> acc(threads);
  std::vector<ConeScratch> scratch(threads);
  parallel_chunks(nfix, threads, 1, [&](int64_t b, int64_t e, int t) {
    if (acc[t].empty()) acc[t].assign(num_faces_, 0.0);
    for (int64_t f = b; f < e; ++f) run(f, acc[t].data(), scratch[t]);
  });
  for (const auto& a : acc)
    if (!a.empty())
      for (int32_t f = 0; f < num_faces_; ++f) m.kernel[f] += a[f];
  for (const ConeScratch& sc : scratch) st.occlusion_rays += sc.rays_cast;
  return m;
}

GazeStudy process_gaze(const TexturedMesh& mesh, const Stimulus& stimulus,
                       const std::vector<GazeLog>& logs, const std::vector<std::string>& names,
                       const GazeOptions& options,
                       const std::function<void(size_t, const ParticipantMaps&)>& progress) {
  if (names.size() != logs.size()) throw InvalidInputError("process_gaze: one name per log");
  GazeProcessor proc(mesh, stimulus, options);
  GazeStudy study;
  const int32_t nf = mesh.num_faces();
  const int threads = resolve_threads(options.threads);
  const int64_t nl = static_cast<int64_t>(logs.size());
  study.participants.resize(logs.size());
  if (threads > 1 && nl >= threads) {
    // One log per thread at a time; progress in log order as soon as the earlier logs are done.
    std::mutex mutex;
    std::vector<uint8_t> done(logs.size(), 0);
    size_t reported = 0;
    parallel_chunks(nl, threads, 1, [&](int64_t b, int64_t e, int) {
      for (int64_t i = b; i < e; ++i) {
        study.participants[i] = proc.process(logs[i], names[i], 1);
        std::lock_guard<std::mutex> lock(mutex);
        done[i] = 1;
        for (; reported < logs.size() && done[reported]; ++reported)
          if (progress) progress(reported, study.participants[reported]);
      }
    });
  } else {
    for (size_t i = 0; i < logs.size(); ++i) {
      study.participants[i] = proc.process(logs[i], names[i]);
      if (progress) progress(i, study.participants[i]);
    }
  }
  std::vector<double> sum(nf, 0.0), dwell(nf, 0.0);
  for (const ParticipantMaps& m : study.participants) {
    for (int32_t f = 0; f < nf; ++f) {
      sum[f] += m.kernel[f];
      dwell[f] += m.dwell[f];
    }
  }
  const double mx = sum.empty() ? 0.0 : *std::max_element(sum.begin(), sum.end());
  if (!(mx > 0)) {
    throw InvalidInputError(stimulus.source_path +
                            ": no fixation sample of any log sees the mesh; check \"center\", "
                            "\"radius_m\" and \"rotation\" against the logs' world frame");
  }
  study.saliency.resize(nf);
  study.fixation_map.resize(nf);
  for (int32_t f = 0; f < nf; ++f) {
    study.saliency[f] = static_cast<float>(sum[f] / mx);
    study.fixation_map[f] = static_cast<float>(dwell[f]);
  }
  return study;
}

double pearson_cc(const std::vector<float>& a, const std::vector<float>& b) {
  const size_t n = std::min(a.size(), b.size());
  if (n == 0) return 0.0;
  double ma = 0, mb = 0;
  for (size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= n;
  mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < n; ++i) {
    const double x = a[i] - ma, y = b[i] - mb;
    sab += x * y;
    saa += x * x;
    sbb += y * y;
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

}  // namespace texsal
