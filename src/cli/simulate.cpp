// texsal simulate MESH --attention A.csv --participants N -o LOGDIR [--seed S]
// Synthetic observers (texsal/gaze/simulator.h documents the model): LOGDIR/stimulus.json and one
// gaze log per participant (participant_01.csv, ...), for tests and demos of `texsal gaze`.
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/commands.h"
#include "texsal/gaze/simulator.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/face_values.h"

namespace texsal::cli {

namespace {

struct SimulateArgs {
  std::string mesh;
  std::string attention;
  std::string output;
  SimulatorOptions sim;
};

std::string participant_name(int p, int total) {
  const int width = std::max(2, static_cast<int>(std::to_string(total).size()));
  std::string num = std::to_string(p + 1);
  return "participant_" + std::string(width - num.size(), '0') + num;
}

void add_simulate_command(CLI::App& app) {
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Write gaze logs of synthetic observers of a turning mesh (tests and demos)");
  cmd->add_option("mesh", a->mesh, "Mesh file (.obj, .gltf, .glb)")->required();
  cmd->add_option("--attention", a->attention,
                  "Per-face CSV (#F lines, >= 0): the density of fixations on the surface")
      ->required();
  cmd->add_option("--participants", a->sim.participants, "Number of observers")
      ->capture_default_str();
  cmd->add_option("-o,--output", a->output, "Output folder for stimulus.json and the logs")
      ->required();
  cmd->add_option("--seed", a->sim.seed, "Random seed")->capture_default_str();
  cmd->add_option("--duration", a->sim.duration_s, "Seconds per observer")->capture_default_str();
  cmd->add_option("--rate", a->sim.rate_hz, "Samples per second")->capture_default_str();
  cmd->add_option("--radius", a->sim.radius_m, "Radius of the normalised mesh in metres")
      ->capture_default_str();
  cmd->add_option("--deg-per-s", a->sim.deg_per_s, "Turntable speed (negative = clockwise)")
      ->capture_default_str();
  cmd->add_option("--noise", a->sim.noise_deg, "Per-sample angular noise, degrees")
      ->capture_default_str();
  cmd->add_option("--accuracy", a->sim.accuracy_deg, "Per-fixation offset, degrees")
      ->capture_default_str();
  cmd->add_option("--blink-rate", a->sim.blink_rate_hz, "Blinks per second")->capture_default_str();
  cmd->add_option("--look-away", a->sim.look_away_probability,
                  "Probability that a fixation misses the mesh")
      ->capture_default_str();
  cmd->callback([a]() {
    LoadOptions load;
    load.load_images = false;
    const TexturedMesh mesh = load_mesh(a->mesh, load);
    const std::vector<float> attention = read_face_values(a->attention, mesh.num_faces());
    SimulatedStudy study = simulate_observers(mesh, attention, a->sim);
    namespace fs = std::filesystem;
    ensure_directory(a->output);
    const fs::path out = fs::absolute(a->output);
    std::error_code ec;
    fs::path rel = fs::relative(fs::absolute(a->mesh), out, ec);
    // Relative when the mesh is near the logs (the folder can move with it), else absolute.
    const bool far = ec || rel.empty() || rel.string().rfind("../..", 0) == 0;
    study.stimulus.mesh = far ? fs::absolute(a->mesh).lexically_normal().string() : rel.string();
    for (size_t p = 0; p < study.logs.size(); ++p) {
      const std::string name = participant_name(static_cast<int>(p), a->sim.participants);
      write_gaze_log((out / (name + ".csv")).string(), study.logs[p]);
    }
    write_stimulus((out / "stimulus.json").string(), study.stimulus);
    int64_t samples = 0, valid = 0;
    for (const GazeLog& g : study.logs) {
      samples += static_cast<int64_t>(g.samples.size());
      valid += g.num_valid();
    }
    std::printf("wrote %s: stimulus.json and %d logs, %lld samples (%.1f%% valid)\n",
                a->output.c_str(), a->sim.participants, static_cast<long long>(samples),
                samples ? 100.0 * valid / samples : 0.0);
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(85, add_simulate_command);

}  // namespace texsal::cli
