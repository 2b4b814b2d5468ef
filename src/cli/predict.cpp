// texsal predict MESH... [--weights W.pt] [-o OUT] [--export OUT.glb] [--device cpu|cuda]
// Per-face saliency of one or more meshes, one CSV per mesh (docs/formats.md's per-face format).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/progress.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/saliency/classical.h"
#include "texsal/saliency/face_values.h"
#include "texsal/texture/heatmap.h"
#include "texsal/texture/network_inputs.h"
#ifdef TEXSAL_WITH_TORCH
#include "texsal/nn/predictor.h"
#endif

namespace texsal::cli {

namespace {

namespace fs = std::filesystem;

struct PredictArgs {
  std::vector<std::string> meshes;
  std::string list_file;
  std::string weights;
  std::string method;
  std::string output;
  std::string export_path;
  std::string device = "cpu";
  std::string model;           ///< for checkpoints without texsal's record
  std::string point_features;  ///< likewise
  int threads = 0;
  bool skip_bad = false;
  bool reference_graph = false;
  bool allow_degenerate = false;
  bool timings = false;
};

std::vector<std::string> read_list(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IOError(path + ": cannot open the mesh list");
  std::vector<std::string> out;
  std::string line;
  const fs::path base = fs::path(path).parent_path();
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t a = line.find_first_not_of(" \t");
    if (a == std::string::npos || line[a] == '#') continue;
    line = line.substr(a, line.find_last_not_of(" \t") - a + 1);
    const fs::path p(line);
    out.push_back(p.is_absolute() || fs::exists(p) ? p.string() : (base / p).string());
  }
  if (out.empty()) throw InvalidInputError(path + ": the mesh list is empty");
  return out;
}

// Output path for mesh i: -o is a file for one mesh, a folder for several.
std::string output_for(const std::string& option, const std::string& mesh, bool several,
                       const std::string& suffix) {
  const std::string stem = fs::path(mesh).stem().string();
  if (option.empty()) return stem + suffix;
  if (several) return (fs::path(option) / (stem + suffix)).string();
  return option;
}

// The CSV, and the heat-map GLB when asked for.
void write_outputs(const PredictArgs& a, const std::string& path, bool several,
                   const TexturedMesh& mesh, const std::vector<float>& values) {
  const std::string csv = output_for(a.output, path, several, "_saliency.csv");
  ensure_parent_directory(csv);
  write_face_values(csv, values);
  if (!a.export_path.empty()) {
    const std::string glb = output_for(a.export_path, path, several, "_saliency.glb");
    ensure_parent_directory(glb);
    HeatmapOptions hopt;
    hopt.range = RangeMode::kFixed;
    hopt.lo = 0.f;
    hopt.hi = 1.f;
    save_mesh(make_heatmap_mesh(mesh, values, hopt), glb);
  }
}

void run_predict(const PredictArgs& a) {
  std::vector<std::string> meshes = a.meshes;
  if (!a.list_file.empty()) {
    const std::vector<std::string> listed = read_list(a.list_file);
    meshes.insert(meshes.end(), listed.begin(), listed.end());
  }
  if (meshes.empty()) throw InvalidInputError("predict: give a mesh file or --list FILE");
  const std::string method =
      a.method.empty() ? (a.weights.empty() ? "classical" : "network") : a.method;
  const bool several = meshes.size() > 1;
  if (several) {
    if (!a.output.empty()) ensure_directory(a.output);
    if (!a.export_path.empty()) ensure_directory(a.export_path);
  }
  if (method != "network") {
    if (!a.weights.empty()) {
      throw InvalidInputError("predict: --weights is for --method network, not '" + method + "'");
    }
    const SaliencyMethod m = parse_saliency_method(method);
    Progress progress("predict", static_cast<int64_t>(meshes.size()), several);
    for (const std::string& path : meshes) {
      const auto start = std::chrono::steady_clock::now();
      const TexturedMesh mesh = load_mesh(path);
      const SaliencyPrediction p = predict_classical(mesh, m);
      for (const std::string& w : p.warnings) progress.warn(path + ": " + w);
      write_outputs(a, path, several, mesh, p.values);
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      progress.step(fs::path(path).filename().string() + ": " + std::to_string(mesh.num_faces()) +
                    " faces, " + saliency_method_name(p.method_used) + " " + format_seconds(secs) +
                    " -> " + output_for(a.output, path, several, "_saliency.csv"));
    }
    progress.finish();
    return;
  }
  if (a.weights.empty()) {
    throw InvalidInputError(
        "predict: --method network needs --weights W.pt (a checkpoint of the published network: "
        "the published training script's, or texsal train's RUNDIR/best.pt); without weights use "
        "--method classical");
  }
#ifndef TEXSAL_WITH_TORCH
  run_network_binary("predict");
#else
  nn::PredictorOptions popt;
  popt.device = a.device;
  popt.threads = a.threads;
  popt.fast = !a.reference_graph;
  popt.model = a.model;
  popt.point_features = a.point_features;
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  auto t0 = Clock::now();
  nn::SaliencyPredictor predictor(a.weights, popt);
  const double load_weights = since(t0);
  NetworkInputOptions iopt = predictor.input_options();
  iopt.reject_degenerate = !a.allow_degenerate;
  Progress progress("predict", static_cast<int64_t>(meshes.size()), several);
  int skipped = 0;
  for (const std::string& path : meshes) {
    try {
      t0 = Clock::now();
      const TexturedMesh mesh = load_mesh(path);
      const double load = since(t0);
      const bool needs_texture = predictor.info().network.stage != "geometry";
      if (needs_texture && !mesh.has_uvs()) {
        throw InvalidInputError(
            path + ": has no texture coordinates; the " + predictor.info().network.stage +
            " stage needs a textured mesh (UVs and a base-colour texture); a "
            "geometry-stage checkpoint (texsal train --stage geometry) does not");
      }
      t0 = Clock::now();
      const Topology topo = build_topology(mesh);
      const NetworkInputs in = prepare_network_inputs(mesh, topo, iopt);
      const double preprocess = since(t0);
      if (needs_texture && in.texture_material == kNone) {
        throw InvalidInputError(path + ": has no base-colour texture; the " +
                                predictor.info().network.stage +
                                " stage needs one (a geometry-stage checkpoint does not)");
      }
      if (!topo.is_closed_manifold()) {
        progress.warn(path + " is not a closed 2-manifold (" +
                      std::to_string(topo.num_boundary_edges) + " boundary, " +
                      std::to_string(topo.num_nonmanifold_edges) +
                      " non-manifold edges): the published network assumes one; missing neighbours "
                      "are the face itself and rings stop at the edge (topology.h)");
      }
      int textured = 0;
      for (const Material& m : mesh.materials) textured += m.base_color_image != kNone;
      if (textured > 1) {
        progress.warn(path + " has " + std::to_string(textured) +
                      " textures; the network reads one, so '" +
                      mesh.materials[in.texture_material].name + "''s is used for every face");
      }
      std::vector<float> values;
      try {
        values = predictor.predict(in);
      } catch (const InvalidInputError& e) {
        throw InvalidInputError(path + ": " + e.what());
      }
      const std::string csv = output_for(a.output, path, several, "_saliency.csv");
      t0 = Clock::now();
      write_outputs(a, path, several, mesh, values);
      const double write = since(t0);
      const auto& t = predictor.last_timings();
      if (a.timings) {
        std::fprintf(
            stderr,
            "timings %s: weights %.3f s (once), load %.3f s, preprocess %.3f s, network %.3f "
            "s (texture_conv %.3f, patches %.3f, tex_conv %.3f, geometry %.3f, mesh_conv "
            "%.3f, head %.3f), write %.3f s\n",
            path.c_str(), load_weights, load, preprocess, t.total, t.texture_conv,
            t.texture_patches, t.tex_conv, t.geometry, t.mesh_conv, t.head, write);
      }
      progress.step(fs::path(path).filename().string() + ": " + std::to_string(mesh.num_faces()) +
                    " faces, network " + format_seconds(t.total) + " -> " + csv);
    } catch (const InvalidInputError& e) {
      if (!a.skip_bad) throw;
      progress.warn(std::string("skipped: ") + e.what());
      ++skipped;
    }
  }
  progress.finish();
  if (skipped > 0 && skipped == static_cast<int>(meshes.size())) {
    throw InvalidInputError("predict: every mesh was skipped (see the warnings)");
  }
#endif
}

void add_predict_command(CLI::App& app) {
  auto a = std::make_shared<PredictArgs>();
  CLI::App* cmd =
      app.add_subcommand("predict", "Per-face saliency of textured meshes (CSV, heat map)");
  cmd->add_option("meshes", a->meshes, "Mesh files (.obj, .gltf, .glb)");
  cmd->add_option("--list", a->list_file, "A text file with one mesh path per line");
  cmd->add_option("--method", a->method,
                  "classical (the default without --weights: curvature + surface colour "
                  "contrast), geometry, texture, or network (the default with --weights)");
  cmd->add_option("--weights", a->weights,
                  "Network checkpoint (published torch.save format or texsal's)");
  cmd->add_option("--model", a->model,
                  "The model of a checkpoint saved by a reference implementation (torch.save of "
                  "its state_dict): texmeshnet (default), pointnet, pointnet2-ssg, pointnet2-msg, "
                  "sal3d, meshnet, meshnet++; texsal checkpoints record theirs");
  cmd->add_option(
      "--point-features", a->point_features,
      "Point models' inputs of such a checkpoint: normal (xyz + normal, default) or xyz");
  cmd->add_flag("--skip-bad", a->skip_bad,
                "Warn and go on when a mesh cannot be used (network predictions)");
  cmd->add_option("-o,--output", a->output,
                  "Output CSV (one mesh) or folder (several); default <stem>_saliency.csv here");
  cmd->add_option("--export", a->export_path,
                  "Also write a heat-map GLB (file, or folder for several)");
  cmd->add_option("--device", a->device, "cpu, cuda or cuda:N")->capture_default_str();
  cmd->add_option("--threads", a->threads, "Threads for the network (0 = all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--reference-graph", a->reference_graph,
                "Run the network's module graph as published instead of the folded fast path");
  cmd->add_flag("--timings", a->timings,
                "Print where the time goes (per stage and network module)");
  cmd->add_flag("--allow-degenerate", a->allow_degenerate,
                "Accept zero-area faces (zero normals, as the published code)");
  cmd->callback([a]() { run_predict(*a); });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(40, add_predict_command);

}  // namespace texsal::cli
