// texsal gaze --stimulus S.json LOG.csv... -o OUTDIR
// texsal gaze --stimulus S.json LOG.csv... --dataset ROOT --condition NAME
// Eye-tracking ground truth: rays into the turning mesh's local frame, I-VT fixations, the cone
// kernel, per-face maps (texsal/gaze/gaze_maps.h). Every input is read and checked before anything
// is written; OUTDIR is filled in a staging folder and moved into place.
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/figure.h"
#include "texsal/gaze/gaze_maps.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/viewer.h"
#include "texsal/saliency/face_values.h"
#include "texsal/util/parallel.h"

namespace texsal::cli {

namespace {

namespace fs = std::filesystem;

struct GazeArgs {
  std::string stimulus;
  std::vector<std::string> logs;
  std::string output;
  std::string dataset;
  std::string condition;
  std::string kernel = "cone";
  bool quiet = false;
  GazeOptions options;
};

// The text write_face_values writes ("%.6f\n" per value), formatted with std::to_chars, which
// gives printf's digits (correctly rounded, C locale) several times faster.
std::string face_values_text(const std::vector<float>& values) {
  std::string text;
  text.reserve(values.size() * 10);
  char buf[64];
  for (float v : values) {
    const auto r = std::to_chars(buf, buf + sizeof buf - 1, static_cast<double>(v),
                                 std::chars_format::fixed, 6);
    *r.ptr = '\n';
    text.append(buf, r.ptr + 1);
  }
  return text;
}

std::vector<float> scaled_to_max1(const std::vector<double>& v) {
  double mx = 0;
  for (double x : v) mx = std::max(mx, x);
  std::vector<float> out(v.size(), 0.f);
  if (mx > 0)
    for (size_t i = 0; i < v.size(); ++i) out[i] = static_cast<float>(v[i] / mx);
  return out;
}

std::string fixations_csv(const GazeStudy& study) {
  std::string s = "participant,start_s,end_s,duration_s,face,b0,b1,b2,x,y,z,u,v\n";
  char buf[512];
  for (const ParticipantMaps& p : study.participants) {
    for (const FixationRecord& f : p.fixations) {
      std::snprintf(buf, sizeof(buf),
                    "%s,%.6f,%.6f,%.6f,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n",
                    p.name.c_str(), f.ivt.start_s, f.ivt.end_s, f.ivt.duration_s(), f.face,
                    f.barycentric[0], f.barycentric[1], f.barycentric[2], f.local.x(), f.local.y(),
                    f.local.z(), f.uv.x(), f.uv.y());
      s += buf;
    }
  }
  return s;
}

// DIR/view.html (saliency and dwell, the fixations, the stimulus's turntable) and DIR/saliency.png
// (the saliency from three turntable views with the fixations as dots), for a study written with
// -o. A build without the web viewer leaves view.html out with a note.
void write_gaze_pictures(const fs::path& dir, const TexturedMesh& mesh, const Stimulus& stimulus,
                         const GazeStudy& study) {
  render::ViewerOptions vo;
  vo.title = fs::path(stimulus.mesh_path).filename().string();
  vo.summary = std::to_string(mesh.num_faces()) + " faces, " +
               std::to_string(study.participants.size()) + " participants";
  vo.turntable_axis = {stimulus.axis.x(), stimulus.axis.y(), stimulus.axis.z()};
  vo.turntable_deg_per_s = stimulus.deg_per_s;
  for (const ParticipantMaps& p : study.participants)
    for (const FixationRecord& f : p.fixations) {
      if (f.face < 0) continue;  // its sample did not hit the mesh
      vo.fixations.push_back({f.face,
                              {f.barycentric[0], f.barycentric[1], f.barycentric[2]},
                              static_cast<float>(f.ivt.duration_s())});
    }
  if (render::viewer_available()) {
    render::write_viewer((dir / "view.html").string(), mesh,
                         {{"saliency", study.saliency}, {"dwell (s)", study.fixation_map}}, vo);
  } else {
    std::fprintf(stderr,
                 "texsal gaze: view.html left out: this build has no web viewer (run "
                 "scripts/setup, then rebuild)\n");
  }
  FigureOptions fo;
  fo.fixations = vo.fixations;
  fo.render.width = fo.render.height = 360;
  fo.render.mode = render::Shading::kHeat;
  fo.views = 3;
  const render::Renderer renderer(mesh);
  const Image figure = compose_figure(renderer, {{"saliency", &study.saliency}}, fo);
  const std::vector<uint8_t> png = encode_png(figure);
  write_file_atomic((dir / "saliency.png").string(), png.data(), png.size());
}

nlohmann::json participant_json(const ParticipantMaps& p) {
  const ParticipantStats& s = p.stats;
  nlohmann::json j;
  j["name"] = p.name;
  j["samples"] = s.samples;
  j["valid"] = s.valid;
  j["valid_ratio"] = s.samples ? static_cast<double>(s.valid) / s.samples : 0.0;
  j["hits"] = s.hits;
  j["missed"] = s.missed;
  j["hit_ratio"] = s.valid ? static_cast<double>(s.hits) / s.valid : 0.0;
  j["gap_filled"] = s.gap_filled;
  j["fixations"] = s.fixations;
  j["fixations_merged"] = s.merged;
  j["fixations_discarded"] = s.discarded;
  j["fixation_samples"] = s.kernel_samples;
  j["fixation_time_s"] = s.fixation_time_s;
  j["mean_fixation_s"] = s.fixations ? s.fixation_time_s / s.fixations : 0.0;
  j["duration_s"] = s.duration_s;
  return j;
}

nlohmann::json report_json(const GazeArgs& a, const std::string& mesh_path, int32_t faces,
                           const GazeStudy& study) {
  nlohmann::json j;
  j["stimulus"] = a.stimulus;
  j["mesh"] = mesh_path;
  j["faces"] = faces;
  ParticipantMaps total;
  std::vector<double> durations;
  for (const ParticipantMaps& p : study.participants) {
    j["participants"].push_back(participant_json(p));
    const ParticipantStats& s = p.stats;
    ParticipantStats& t = total.stats;
    t.samples += s.samples;
    t.valid += s.valid;
    t.hits += s.hits;
    t.missed += s.missed;
    t.gap_filled += s.gap_filled;
    t.fixations += s.fixations;
    t.merged += s.merged;
    t.discarded += s.discarded;
    t.kernel_samples += s.kernel_samples;
    t.fixation_time_s += s.fixation_time_s;
    t.duration_s += s.duration_s;
    for (const FixationRecord& f : p.fixations) durations.push_back(f.ivt.duration_s());
  }
  total.name = "all";
  nlohmann::json t = participant_json(total);
  std::sort(durations.begin(), durations.end());
  t["median_fixation_s"] = durations.empty() ? 0.0 : durations[durations.size() / 2];
  t["min_fixation_s"] = durations.empty() ? 0.0 : durations.front();
  t["max_fixation_s"] = durations.empty() ? 0.0 : durations.back();
  j["totals"] = t;
  const IvtOptions& iv = a.options.ivt;
  const ConeKernelOptions& k = a.options.kernel;
  j["settings"] = {{"velocity_window_s", iv.velocity_window_s},
                   {"velocity_threshold_deg_s", iv.velocity_threshold_deg_s},
                   {"gap_fill_s", iv.gap_fill_max_s},
                   {"merge_gap_s", iv.merge_max_gap_s},
                   {"merge_angle_deg", iv.merge_max_angle_deg},
                   {"min_fixation_s", iv.min_fixation_s},
                   {"kernel", a.kernel},
                   {"sigma_deg", k.sigma_deg},
                   {"cutoff_sigmas", k.cutoff_sigmas},
                   {"rays_per_sample", k.rays_per_sample},
                   {"occlusion", k.occlusion},
                   {"visibility_reuse_m", k.visibility_reuse_m}};
  return j;
}

// Moves every file of `staging` (recursively) into `target`, file by file (each a rename), then
// removes `staging`. If `target` does not exist the folder itself is renamed.
void move_into_place(const fs::path& staging, const fs::path& target) {
  std::error_code ec;
  if (!fs::exists(target)) {
    ensure_parent_directory(target.string());
    fs::rename(staging, target, ec);
    if (!ec) return;
  }
  for (const auto& e : fs::recursive_directory_iterator(staging)) {
    if (!e.is_regular_file()) continue;
    const fs::path dst = target / fs::relative(e.path(), staging);
    ensure_parent_directory(dst.string());
    fs::rename(e.path(), dst, ec);
    if (ec)
      throw IOError(dst.string() + ": cannot move the result into place (" + ec.message() + ")");
  }
  fs::remove_all(staging, ec);
}

void run_gaze(const GazeArgs& a) {
  if (a.output.empty() == a.dataset.empty()) {
    throw InvalidInputError("give either -o OUTDIR or --dataset ROOT --condition NAME");
  }
  if (!a.dataset.empty() && a.condition.empty()) {
    throw InvalidInputError("--dataset needs --condition NAME (the SaliencyMap/<NAME>/ folder)");
  }
  GazeOptions options = a.options;
  if (a.kernel == "cone") {
    options.kernel.type = KernelType::kCone;
  } else if (a.kernel == "rays") {
    options.kernel.type = KernelType::kRays;
  } else {
    throw InvalidInputError("--kernel '" + a.kernel + "': use cone or rays");
  }
  // Read and check everything first.
  const Stimulus stimulus = read_stimulus(a.stimulus);
  // Logs are parsed in parallel over the files; errors are reported as a sequential read would
  // (the first failing file in argument order, a repeated name at its position).
  std::vector<std::string> names;
  std::map<std::string, std::string> seen;
  size_t repeated = a.logs.size();
  for (size_t i = 0; i < a.logs.size() && repeated == a.logs.size(); ++i) {
    const std::string name = fs::path(a.logs[i]).stem().string();
    if (seen.count(name)) repeated = i;
    seen.emplace(name, a.logs[i]);
    names.push_back(name);
  }
  std::vector<GazeLog> logs(repeated);
  std::vector<std::exception_ptr> errors(repeated);
  parallel_chunks(static_cast<int64_t>(repeated), resolve_threads(options.threads), 1,
                  [&](int64_t b, int64_t e, int) {
                    for (int64_t i = b; i < e; ++i) {
                      try {
                        logs[i] = read_gaze_log(a.logs[i]);
                      } catch (...) {
                        errors[i] = std::current_exception();
                      }
                    }
                  });
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  if (repeated < a.logs.size()) {
    const std::string& path = a.logs[repeated];
    throw InvalidInputError(path + ": participant name '" + names[repeated] +
                            "' (the file stem) repeats " + seen[names[repeated]] +
                            "; give each log a distinct file name");
  }
  const std::string mesh_name = fs::path(stimulus.mesh_path).stem().string();
  fs::path dataset_mesh_dir;
  bool copy_mesh = false;
  if (!a.dataset.empty()) {
    const fs::path cond_dir = fs::path(a.dataset) / "MeshFile" / a.condition;
    std::error_code ec;
    bool found = false;
    if (fs::is_directory(cond_dir, ec)) {
      for (const auto& e : fs::recursive_directory_iterator(cond_dir, ec))
        if (e.path().filename() == mesh_name + ".obj") found = true;
    }
    copy_mesh = !found;
    dataset_mesh_dir = cond_dir / mesh_name;
  }
  LoadOptions load;
  load.load_images = copy_mesh || a.dataset.empty();  // the pictures of -o show the texture
  const TexturedMesh mesh = load_mesh(stimulus.mesh_path, load);

  const size_t total = logs.size();
  const GazeStudy study =
      process_gaze(mesh, stimulus, logs, names, options, [&](size_t i, const ParticipantMaps& m) {
        if (a.quiet) return;
        const ParticipantStats& s = m.stats;
        std::fprintf(stderr,
                     "texsal gaze: [%zu/%zu] %s: %lld samples, %.1f%% valid, %.1f%% of valid hit "
                     "the mesh, %lld fixations\n",
                     i + 1, total, m.name.c_str(), static_cast<long long>(s.samples),
                     s.samples ? 100.0 * s.valid / s.samples : 0.0,
                     s.valid ? 100.0 * s.hits / s.valid : 0.0, static_cast<long long>(s.fixations));
      });
  const nlohmann::json report = report_json(a, stimulus.mesh_path, mesh.num_faces(), study);

  // Write into a staging folder, then move into place.
  const fs::path target = a.dataset.empty() ? fs::path(a.output) : fs::path(a.dataset);
  const fs::path abs_target = fs::absolute(target).lexically_normal();
  const fs::path staging = abs_target.parent_path() / ("." + abs_target.filename().string() +
                                                       ".tmp-gaze-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(staging, ec);
  try {
    ensure_directory(staging.string());
    if (a.dataset.empty()) {
      write_face_values((staging / "saliency.csv").string(), study.saliency);
      write_face_values((staging / "fixation_map.csv").string(), study.fixation_map);
      ensure_directory((staging / "participants").string());
      const std::vector<ParticipantMaps>& ps = study.participants;
      parallel_chunks(static_cast<int64_t>(ps.size()), resolve_threads(options.threads), 1,
                      [&](int64_t b, int64_t e, int) {
                        for (int64_t i = b; i < e; ++i) {
                          write_file_atomic(
                              (staging / "participants" / (ps[i].name + ".csv")).string(),
                              face_values_text(scaled_to_max1(ps[i].kernel)));
                        }
                      });
      write_file_atomic((staging / "fixations.csv").string(), fixations_csv(study));
      write_file_atomic((staging / "report.json").string(), report.dump(2) + "\n");
      write_gaze_pictures(staging, mesh, stimulus, study);
    } else {
      const fs::path sal = staging / "SaliencyMap" / a.condition;
      const fs::path fix = staging / "FixationMap";
      const fs::path rep = staging / "GazeReport" / a.condition;
      ensure_directory(sal.string());
      ensure_directory(fix.string());
      ensure_directory(rep.string());
      write_face_values((sal / (mesh_name + ".csv")).string(), study.saliency);
      write_face_values((fix / (mesh_name + ".csv")).string(), study.fixation_map);
      write_file_atomic((rep / (mesh_name + ".fixations.csv")).string(), fixations_csv(study));
      write_file_atomic((rep / (mesh_name + ".json")).string(), report.dump(2) + "\n");
      if (copy_mesh) {
        const fs::path rel = fs::relative(dataset_mesh_dir, target);
        save_mesh(mesh, (staging / rel / (mesh_name + ".obj")).string());
      }
    }
    move_into_place(staging, abs_target);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  const ParticipantStats t = [&] {
    ParticipantStats s;
    for (const ParticipantMaps& p : study.participants) {
      s.samples += p.stats.samples;
      s.valid += p.stats.valid;
      s.hits += p.stats.hits;
      s.fixations += p.stats.fixations;
    }
    return s;
  }();
  std::printf(
      "wrote %s: %d faces, %zu participants, %lld samples (%.1f%% valid, %.1f%% hit), "
      "%lld fixations\n",
      target.string().c_str(), mesh.num_faces(), study.participants.size(),
      static_cast<long long>(t.samples), t.samples ? 100.0 * t.valid / t.samples : 0.0,
      t.valid ? 100.0 * t.hits / t.valid : 0.0, static_cast<long long>(t.fixations));
}

void add_gaze_command(CLI::App& app) {
  auto a = std::make_shared<GazeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "gaze", "Eye-tracking ground truth: gaze logs -> fixations -> per-face saliency");
  cmd->add_option("logs", a->logs, "Gaze logs (CSV, one per participant)")->required();
  cmd->add_option("--stimulus", a->stimulus, "Stimulus JSON (mesh, centre, radius, rotation)")
      ->required();
  cmd->add_option("-o,--output", a->output,
                  "Output folder: saliency.csv, fixation_map.csv, participants/, fixations.csv, "
                  "report.json, view.html, saliency.png");
  cmd->add_option("--dataset", a->dataset,
                  "Write into the published dataset layout under ROOT instead of -o");
  cmd->add_option("--condition", a->condition, "Dataset condition (SaliencyMap/<NAME>/)");
  IvtOptions& iv = a->options.ivt;
  cmd->add_option("--velocity-window", iv.velocity_window_s, "I-VT velocity window, seconds")
      ->capture_default_str();
  cmd->add_option("--velocity-threshold", iv.velocity_threshold_deg_s,
                  "I-VT threshold, degrees per second")
      ->capture_default_str();
  cmd->add_option("--gap-fill", iv.gap_fill_max_s, "Longest invalid gap to interpolate, seconds")
      ->capture_default_str();
  cmd->add_option("--merge-gap", iv.merge_max_gap_s,
                  "Merge fixations at most this far apart, seconds (negative: never)")
      ->capture_default_str();
  cmd->add_option("--merge-angle", iv.merge_max_angle_deg,
                  "... and at most this many degrees apart")
      ->capture_default_str();
  cmd->add_option("--min-fixation", iv.min_fixation_s, "Discard shorter fixations, seconds")
      ->capture_default_str();
  ConeKernelOptions& k = a->options.kernel;
  cmd->add_option("--kernel", a->kernel, "cone (face centres, occlusion tested) or rays")
      ->capture_default_str();
  cmd->add_option("--sigma", k.sigma_deg, "Kernel sigma, degrees")->capture_default_str();
  cmd->add_option("--cutoff", k.cutoff_sigmas, "Kernel cut-off, in sigmas")->capture_default_str();
  cmd->add_option("--rays-per-sample", k.rays_per_sample, "Rays per sample for --kernel rays")
      ->capture_default_str();
  cmd->add_option("--visibility-reuse", k.visibility_reuse_m,
                  "Within a fixation, test occlusion exactly at samples this many metres of eye "
                  "motion apart; samples between take a face's visibility from those two tests "
                  "where they agree and test it themselves where not (0: test every sample)")
      ->capture_default_str();
  cmd->add_option("--threads", a->options.threads, "Threads (0 = all cores)")
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", a->quiet, "No progress on stderr");
  cmd->callback([a]() { run_gaze(*a); });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(80, add_gaze_command);

}  // namespace texsal::cli
