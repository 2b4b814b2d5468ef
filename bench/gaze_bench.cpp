// Gaze pipeline throughput on the dataset-sized mesh (32,868 faces, bench_util.h lat_long_sphere)
// on simulated observers, extrapolated to the paper's study (30 participants x 100 meshes x 24 s
// x 120 Hz = 8.64 M samples):
//   1. ray casting alone: each valid sample's ray into the turning mesh's frame, closest hit
//      (the first stage of GazeProcessor::process), samples/s; plus random incoherent rays;
//   2. log parsing, one thread and in parallel over the files;
//   3. the stages of process() one by one (rays, I-VT, kernel) with their share of the time;
//   4. end to end: logs read from disk (in parallel over files) + process_gaze (scene build,
//      rays, I-VT, cone kernel with occlusion), samples/s and the study time it gives; and the
//      `texsal gaze` command itself on the same logs (OBJ load, parsing, processing, every output
//      file written);
//   5. variants of the kernel (process_gaze only).
// Every figure is the median of `runs` runs. The machine is shared: the load average is printed
// with each section, and the per-CPU-second rate (user + system time of this process) tells what
// `threads` dedicated cores would give.
//
//   build/bench/gaze_bench [participants=30] [threads=2] [runs=5] [all|e2e|cone]
//   ("e2e" stops after section 4, "cone" runs only the default cone kernel, for profiling)
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <thread>

#include <sys/resource.h>

#include "bench_util.h"
#include "texsal/gaze/gaze_log.h"
#include "texsal/gaze/gaze_maps.h"
#include "texsal/gaze/simulator.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/raycast/scene.h"
#include "texsal/util/parallel.h"

using namespace texsal;

namespace {

// CPU seconds (user + system) of this process, or of its finished children.
double cpu_seconds(int who = RUSAGE_SELF) {
  rusage u;
  getrusage(who, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string load() {
  double l[3] = {0, 0, 0};
  if (getloadavg(l, 3) < 0) return "load n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "load %.2f %.2f %.2f", l[0], l[1], l[2]);
  return buf;
}

struct Timing {
  double wall = 0;  ///< median wall seconds
  double cpu = 0;   ///< median CPU seconds
};

// Median wall and CPU time of `runs` runs of fn.
template <typename Fn>
Timing measure(int runs, Fn&& fn) {
  std::vector<double> w, c;
  for (int i = 0; i < runs; ++i) {
    const double c0 = cpu_seconds();
    w.push_back(bench::median_seconds(1, fn));
    c.push_back(cpu_seconds() - c0);
  }
  std::sort(w.begin(), w.end());
  std::sort(c.begin(), c.end());
  return {w[w.size() / 2], c[c.size() / 2]};
}

std::vector<GazeLog> read_logs(const std::vector<std::string>& paths, int threads) {
  std::vector<GazeLog> logs(paths.size());
  parallel_chunks(static_cast<int64_t>(paths.size()), threads, 1, [&](int64_t b, int64_t e, int) {
    for (int64_t i = b; i < e; ++i) logs[i] = read_gaze_log(paths[i]);
  });
  return logs;
}

}  // namespace

int main(int argc, char** argv) {
  const int participants = argc > 1 ? std::atoi(argv[1]) : 30;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const int runs = argc > 3 ? std::max(1, std::atoi(argv[3])) : 5;
  const std::string only = argc > 4 ? argv[4] : "all";
  const double kStudySamples = 30.0 * 100 * 24 * 120;
  const TexturedMesh mesh = bench::lat_long_sphere();
  std::printf("mesh: %d faces; %d threads; %u hardware threads; median of %d runs; %s\n",
              mesh.num_faces(), threads, std::thread::hardware_concurrency(), runs, load().c_str());

  // Simulated study on the mesh, attention = a smooth band.
  std::vector<float> attention(mesh.num_faces());
  {
    const FaceGeometry g = compute_face_geometry(mesh.positions, mesh.faces);
    for (int32_t f = 0; f < mesh.num_faces(); ++f)
      attention[f] = 0.1f + std::exp(-std::pow(g.centers[3 * f + 1] - 0.3f, 2.f) / 0.08f);
  }
  SimulatorOptions sim;
  sim.participants = participants;
  const SimulatedStudy study = simulate_observers(mesh, attention, sim);
  int64_t samples = 0, valid = 0;
  for (const GazeLog& l : study.logs) {
    samples += static_cast<int64_t>(l.samples.size());
    valid += l.num_valid();
  }
  Stimulus stimulus = study.stimulus;
  stimulus.source_path = "bench";
  std::vector<std::string> names;
  for (size_t p = 0; p < study.logs.size(); ++p) names.push_back("p" + std::to_string(p));
  std::printf("simulated %d observers: %lld samples, %lld valid\n", participants,
              static_cast<long long>(samples), static_cast<long long>(valid));
  GazeOptions defaults;
  defaults.threads = threads;

  // 1. Ray casting alone.
  double rays_cpu_per_sample = 0;
  if (only != "cone") {
    const GazeProcessor proc(mesh, stimulus, defaults);
    std::atomic<int64_t> n_hit{0};
    const Timing t = measure(runs, [&] {
      n_hit = 0;
      for (const GazeLog& log : study.logs) {
        const int64_t n = static_cast<int64_t>(log.samples.size());
        std::vector<Hit> hits(n);
        parallel_chunks(n, threads, 2048, [&](int64_t b, int64_t e, int) {
          int64_t h = 0;
          for (int64_t i = b; i < e; ++i) {
            if (!log.samples[i].valid) continue;
            hits[i] = proc.scene().intersect(proc.local_ray(log.samples[i]));
            h += hits[i].face != kNone;
          }
          n_hit += h;
        });
      }
    });
    rays_cpu_per_sample = t.cpu / samples;
    std::printf(
        "ray casting alone (study rays, %.0f%% of valid hit): %.2f M samples/s wall, %.2f M per "
        "CPU-second; %s\n",
        100.0 * n_hit / valid, samples / t.wall / 1e6, samples / t.cpu / 1e6, load().c_str());

    const RaycastScene& scene = proc.scene();
    std::mt19937 rng(1);
    std::normal_distribution<float> g(0.f, 1.f);
    std::uniform_real_distribution<float> u(2.5f, 5.f);
    std::vector<Ray> rays(1 << 20);
    for (Ray& r : rays) {
      r.origin = Eigen::Vector3f(g(rng), 0.3f * g(rng), g(rng)).normalized() * u(rng);
      r.dir = (Eigen::Vector3f(g(rng), g(rng), g(rng)) * 0.5f - r.origin).normalized();
    }
    RaycastOptions opt;
    opt.threads = threads;
    std::vector<Hit> hits;
    const Timing ti = measure(runs, [&] { hits = scene.intersect(rays, opt); });
    std::vector<uint8_t> occ;
    const Timing to = measure(runs, [&] { occ = scene.occluded(rays, opt); });
    std::printf(
        "random incoherent rays: closest hit %.2f M rays/s, occlusion %.2f M rays/s (packets of "
        "16)\n",
        rays.size() / ti.wall / 1e6, rays.size() / to.wall / 1e6);
  }

  // 2. Parsing: write the logs once, read them back.
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("texsal-gaze-bench-" + std::to_string(::getpid())))
          .string();
  std::filesystem::create_directories(dir);
  std::vector<std::string> paths;
  for (size_t p = 0; p < study.logs.size(); ++p) {
    paths.push_back(dir + "/" + names[p] + ".csv");
    write_gaze_log(paths.back(), study.logs[p]);
  }
  if (only != "cone") {
    const Timing t1 = measure(runs, [&] { read_logs(paths, 1); });
    const Timing tn = measure(runs, [&] { read_logs(paths, threads); });
    std::printf(
        "log parsing: %.2f M samples/s on one thread, %.2f M samples/s on %d (over files); %s\n",
        samples / t1.wall / 1e6, samples / tn.wall / 1e6, threads, load().c_str());
  }

  // 3. Stages of process(): rays (section 1), I-VT, the rest (kernel + maps).
  if (only != "cone") {
    const Timing tivt = measure(runs, [&] {
      for (const GazeLog& log : study.logs) {
        const size_t n = log.samples.size();
        std::vector<double> time(n);
        std::vector<Eigen::Vector3d> dirs(n);
        std::vector<uint8_t> v(n);
        for (size_t i = 0; i < n; ++i) {
          time[i] = log.samples[i].time_s;
          dirs[i] = log.samples[i].valid ? log.samples[i].gaze_dir : Eigen::Vector3d::UnitZ();
          v[i] = log.samples[i].valid;
        }
        classify_ivt(time, dirs, v, defaults.ivt);
      }
    });
    // As process_gaze runs them: the logs in parallel, each on one thread.
    const GazeProcessor proc(mesh, stimulus, defaults);
    const Timing tproc = measure(runs, [&] {
      parallel_chunks(static_cast<int64_t>(study.logs.size()), threads, 1,
                      [&](int64_t b, int64_t e, int) {
                        for (int64_t p = b; p < e; ++p) proc.process(study.logs[p], names[p], 1);
                      });
    });
    const double total = tproc.cpu / samples;
    const double ivt = tivt.cpu / samples;
    std::printf(
        "stages of process() per sample (CPU): total %.2f us = rays %.2f us (%.0f%%), I-VT %.2f "
        "us (%.0f%%), kernel and maps %.2f us (%.0f%%); %s\n",
        1e6 * total, 1e6 * rays_cpu_per_sample, 100 * rays_cpu_per_sample / total, 1e6 * ivt,
        100 * ivt / total, 1e6 * (total - rays_cpu_per_sample - ivt),
        100 * (total - rays_cpu_per_sample - ivt) / total, load().c_str());
  }

  // 4. End to end from the files.
  {
    GazeStudy result;
    const Timing t = measure(runs, [&] {
      const std::vector<GazeLog> logs = read_logs(paths, threads);
      result = process_gaze(mesh, stimulus, logs, names, defaults);
    });
    int64_t kernel_samples = 0, occlusion_rays = 0;
    for (const auto& p : result.participants) {
      kernel_samples += p.stats.kernel_samples;
      occlusion_rays += p.stats.occlusion_rays;
    }
    const double rate = samples / t.wall, cpu_rate = samples / t.cpu;
    std::printf(
        "END TO END (parse + scene build + rays + I-VT + cone kernel, defaults, %d threads; "
        "%.1f%% of samples in fixations, %.0f occlusion rays per fixation sample):\n"
        "  %.0f samples/s wall -> study of 8.64 M samples in %.0f s; %.0f samples per "
        "CPU-second -> %.0f s on %d dedicated cores; %s\n",
        threads, 100.0 * kernel_samples / samples,
        static_cast<double>(occlusion_rays) / std::max<int64_t>(1, kernel_samples), rate,
        kStudySamples / rate, cpu_rate, kStudySamples / (cpu_rate * threads), threads,
        load().c_str());
  }
  // 4b. The command: mesh file, stimulus and logs on disk, every output written.
  if (only != "cone") {
    const std::string exe = TEXSAL_BINARY_PATH;
    save_mesh(mesh, dir + "/mesh/sphere.obj");
    stimulus.mesh = "mesh/sphere.obj";
    write_stimulus(dir + "/stimulus.json", stimulus);
    std::string cmd = exe + " gaze -q --threads " + std::to_string(threads) + " --stimulus " + dir +
                      "/stimulus.json -o " + dir + "/out";
    for (const std::string& p : paths) cmd += " " + p;
    cmd += " > /dev/null";
    std::vector<double> w, c;
    for (int r = 0; r < runs; ++r) {
      std::filesystem::remove_all(dir + "/out");
      const double c0 = cpu_seconds(RUSAGE_CHILDREN);
      w.push_back(bench::median_seconds(1, [&] {
        if (std::system(cmd.c_str()) != 0) std::printf("texsal gaze failed: %s\n", cmd.c_str());
      }));
      c.push_back(cpu_seconds(RUSAGE_CHILDREN) - c0);
    }
    std::sort(w.begin(), w.end());
    std::sort(c.begin(), c.end());
    const double rate = samples / w[w.size() / 2], cpu_rate = samples / c[c.size() / 2];
    std::printf(
        "END TO END, the command (texsal gaze -o: OBJ load, parsing, processing, %zu+4 output "
        "files):\n"
        "  %.0f samples/s wall -> study in %.0f s; %.0f samples per CPU-second -> %.0f s on %d "
        "dedicated cores; %s\n",
        paths.size(), rate, kStudySamples / rate, cpu_rate, kStudySamples / (cpu_rate * threads),
        threads, load().c_str());
  }
  std::filesystem::remove_all(dir);
  if (only != "all") return 0;

  // 5. Variants, process_gaze only.
  struct Variant {
    const char* name;
    KernelType type;
    bool occlusion;
    double reuse_m;
  };
  for (const Variant& v :
       {Variant{"cone --visibility-reuse 0.01", KernelType::kCone, true, 0.01},
        Variant{"cone --visibility-reuse 0.1", KernelType::kCone, true, 0.1},
        Variant{"cone --visibility-reuse 0", KernelType::kCone, true, 0.0},
        Variant{"cone without occlusion (ablation)", KernelType::kCone, false, 0.0},
        Variant{"rays", KernelType::kRays, true, 0.0}}) {
    GazeOptions opt = defaults;
    opt.kernel.type = v.type;
    opt.kernel.occlusion = v.occlusion;
    opt.kernel.visibility_reuse_m = v.reuse_m;
    GazeStudy result;
    const Timing t =
        measure(runs, [&] { result = process_gaze(mesh, stimulus, study.logs, names, opt); });
    const double rate = samples / t.wall, cpu_rate = samples / t.cpu;
    int64_t kernel_samples = 0, occlusion_rays = 0;
    for (const auto& p : result.participants) {
      kernel_samples += p.stats.kernel_samples;
      occlusion_rays += p.stats.occlusion_rays;
    }
    std::printf(
        "process_gaze, --kernel %s: %.0f samples/s wall (%.0f s for the study), %.0f per "
        "CPU-second (%.0f s on %d cores), %.0f occlusion rays per fixation sample; %s\n",
        v.name, rate, kStudySamples / rate, cpu_rate, kStudySamples / (cpu_rate * threads), threads,
        static_cast<double>(occlusion_rays) / std::max<int64_t>(1, kernel_samples), load().c_str());
  }
  return 0;
}
