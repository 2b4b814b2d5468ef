// Gaze pipeline throughput on the dataset-sized mesh (32,868 faces, bench_util.h lat_long_sphere)
// with 2 threads: Embree ray casting alone (incoherent study-like rays), log parsing, and end to
// end (rays + I-VT + cone kernel with occlusion) on simulated observers; extrapolated to the
// paper's study (30 participants x 100 meshes x 24 s x 120 Hz = 8.64 M samples).
//
//   build/bench/gaze_bench [participants=8] [threads=2]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <thread>

#include <unistd.h>

#include <sys/resource.h>

#include "bench_util.h"
#include "texsal/gaze/gaze_log.h"
#include "texsal/gaze/gaze_maps.h"
#include "texsal/gaze/simulator.h"
#include "texsal/mesh/geometry.h"
#include "texsal/raycast/scene.h"

using namespace texsal;

namespace {
// CPU seconds of this process (user + system): a throughput per CPU-second is what 2 dedicated
// cores would give, even when the machine is shared.
double cpu_seconds() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

int main(int argc, char** argv) {
  const int participants = argc > 1 ? std::atoi(argv[1]) : 8;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const double kStudySamples = 30.0 * 100 * 24 * 120;
  const TexturedMesh mesh = bench::lat_long_sphere();
  std::printf("mesh: %d faces; %d threads; %u hardware threads\n", mesh.num_faces(), threads,
              std::thread::hardware_concurrency());

  // 1. Ray casting alone: 1 M rays from eyes 2.5-5 radii away at random points of the unit ball.
  {
    RaycastDevice device("threads=" + std::to_string(threads));
    const std::vector<float> local =
        apply_normalization(mesh.positions, network_normalization(mesh.positions));
    RaycastScene scene(device, local, mesh.faces, mesh.face_uvs, mesh.uvs);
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
    const double t = bench::median_seconds(5, [&] { hits = scene.intersect(rays, opt); });
    int64_t n_hit = 0;
    for (const Hit& h : hits) n_hit += h.face != kNone;
    std::printf("ray casting alone: %.2f M rays/s (%.0f%% hit), %.2f M rays/s per thread\n",
                rays.size() / t / 1e6, 100.0 * n_hit / rays.size(),
                rays.size() / t / 1e6 / threads);
    std::vector<uint8_t> occ;
    const double to = bench::median_seconds(5, [&] { occ = scene.occluded(rays, opt); });
    std::printf("occlusion alone:   %.2f M rays/s (packets of 16, incoherent)\n",
                rays.size() / to / 1e6);
  }

  // 2. Simulated study on the mesh, attention = a smooth band.
  std::vector<float> attention(mesh.num_faces());
  {
    const FaceGeometry g = compute_face_geometry(mesh.positions, mesh.faces);
    for (int32_t f = 0; f < mesh.num_faces(); ++f)
      attention[f] = 0.1f + std::exp(-std::pow(g.centers[3 * f + 1] - 0.3f, 2.f) / 0.08f);
  }
  SimulatorOptions sim;
  sim.participants = participants;
  SimulatedStudy study;
  const double t_sim =
      bench::median_seconds(1, [&] { study = simulate_observers(mesh, attention, sim); });
  int64_t samples = 0;
  for (const GazeLog& l : study.logs) samples += static_cast<int64_t>(l.samples.size());
  std::printf("simulated %d observers, %lld samples in %.2f s\n", participants,
              static_cast<long long>(samples), t_sim);
  study.stimulus.source_path = "bench";

  // 3. Parsing: write the logs once, read them back.
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("texsal-gaze-bench-" + std::to_string(::getpid())))
          .string();
  std::filesystem::create_directories(dir);
  std::vector<std::string> names;
  for (size_t p = 0; p < study.logs.size(); ++p) {
    names.push_back("p" + std::to_string(p));
    write_gaze_log(dir + "/" + names.back() + ".csv", study.logs[p]);
  }
  const double t_read = bench::median_seconds(3, [&] {
    for (const std::string& n : names) read_gaze_log(dir + "/" + n + ".csv");
  });
  std::filesystem::remove_all(dir);
  std::printf("log parsing:       %.2f M samples/s (one thread)\n", samples / t_read / 1e6);

  // 4. End to end in memory: rays + I-VT + kernel.
  for (const std::string kernel :
       {"cone", "cone --visibility-reuse 0.03", "cone --visibility-reuse 0 (exact)",
        "cone without occlusion (ablation)", "rays"}) {
    GazeOptions opt;
    opt.threads = threads;
    opt.kernel.type = kernel == "rays" ? KernelType::kRays : KernelType::kCone;
    opt.kernel.occlusion = kernel.find("without") == std::string::npos;
    if (kernel.find("0.03") != std::string::npos) opt.kernel.visibility_reuse_m = 0.03;
    if (kernel.find("exact") != std::string::npos) opt.kernel.visibility_reuse_m = 0.0;
    GazeStudy result;
    const double c0 = cpu_seconds();
    const double t = bench::median_seconds(
        3, [&] { result = process_gaze(mesh, study.stimulus, study.logs, names, opt); });
    const double cpu = (cpu_seconds() - c0) / 3;
    int64_t kernel_samples = 0;
    for (const auto& p : result.participants) kernel_samples += p.stats.kernel_samples;
    const double rate = samples / t;
    const double cpu_rate = samples / cpu;  // per CPU-second
    std::printf(
        "end to end, --kernel %s (scene build included), %.1f%% of samples in fixations:\n"
        "  wall %.0f samples/s -> study of 8.64 M samples in %.0f s; CPU %.0f samples per "
        "CPU-second -> %.0f s on %d dedicated cores (+ parsing %.0f s on one)\n",
        kernel.c_str(), 100.0 * kernel_samples / samples, rate, kStudySamples / rate, cpu_rate,
        kStudySamples / (cpu_rate * threads), threads, kStudySamples / (samples / t_read));
  }
  return 0;
}
