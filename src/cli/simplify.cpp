// texsal simplify MESH --faces N | --ratio R [--saliency S.csv | --predict[=METHOD]] [--strength W]
//                [--hausdorff-guard G] [--parts P] [--threads T] -o OUT
//                [--report R.json] [--provenance P.csv] [--saliency-out S_OUT.csv]
//                [--picture P.png]
// Saliency-guided quadric simplification that keeps UV seams and materials (simplify/simplify.h).
// Everything is computed before anything is written, and each file is written atomically.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.h"
#include "cli/mesh_picture.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/viewer.h"
#include "texsal/saliency/classical.h"
#include "texsal/saliency/face_values.h"
#include "texsal/simplify/quality.h"
#include "texsal/simplify/simplify.h"

namespace texsal::cli {

namespace {

struct SimplifyArgs {
  std::string mesh;
  int64_t faces = -1;
  double ratio = -1.0;
  std::string saliency;
  bool predict = false;
  std::string predict_method;
  double strength = kDefaultSaliencyStrength;
  double hausdorff_guard = kDefaultHausdorffGuard;
  double uv_weight = 1.0;
  bool unlock_boundary = false;
  int threads = 0;
  int parts = kDefaultSimplifyParts;
  std::string output;
  std::string report;
  std::string provenance;
  std::string saliency_out;
  std::string picture;
  std::string view;
  int64_t report_samples = 100000;
};

nlohmann::json quality_json(const QualityReport& q, bool weighted) {
  nlohmann::json j;
  j["hausdorff"] = q.hausdorff;
  j["rms"] = q.rms;
  j["forward_hausdorff"] = q.forward_hausdorff;
  j["backward_hausdorff"] = q.backward_hausdorff;
  if (weighted) {
    j["saliency_weighted_hausdorff"] = q.weighted_hausdorff;
    j["saliency_weighted_rms"] = q.weighted_rms;
  }
  j["color_rms"] = q.color_rms;
  j["samples"] = {q.forward_samples, q.backward_samples};
  j["units"] = "distances are fractions of the input bounding-box diagonal; colour is RGB in [0,1]";
  return j;
}

std::string default_saliency_out(const std::string& output) {
  const std::string ext = file_extension(output);
  return output.substr(0, output.size() - ext.size()) + ".saliency.csv";
}

void run_simplify(const SimplifyArgs& a) {
  const std::string ext = file_extension(a.output);
  if (ext != ".obj" && ext != ".glb" && ext != ".gltf") {
    throw InvalidInputError(a.output + ": write the simplified mesh as .obj (with .mtl) or .glb");
  }
  if (!a.picture.empty() && file_extension(a.picture) != ".png") {
    throw InvalidInputError(a.picture + ": --picture writes a .png");
  }
  if (!a.view.empty() && file_extension(a.view) != ".html") {
    throw InvalidInputError(a.view + ": --view writes an .html page");
  }
  if (!a.view.empty()) render::require_viewer();
  if ((a.faces < 0) == (a.ratio < 0)) {
    throw InvalidInputError("simplify: give exactly one of --faces N or --ratio R");
  }
  const TexturedMesh mesh = load_mesh(a.mesh);
  SimplifyOptions opt;
  opt.target_faces = a.faces;
  if (a.ratio >= 0) {
    if (!(a.ratio > 0 && a.ratio <= 1)) {
      throw InvalidInputError("--ratio " + std::to_string(a.ratio) +
                              " is outside (0, 1]; pass the fraction of faces to keep, e.g. 0.1");
    }
    opt.target_ratio = a.ratio;
  }
  if (a.faces == 0) throw InvalidInputError("--faces 0: ask for at least 1 face");
  if (!a.saliency.empty()) opt.saliency = read_face_values(a.saliency, mesh.num_faces());
  std::string saliency_source = a.saliency;
  if (a.predict) {
    const std::string name = a.predict_method.empty() ? "classical" : a.predict_method;
    SaliencyMethod method;
    try {
      method = parse_saliency_method(name);
    } catch (const InvalidInputError&) {
      throw InvalidInputError("--predict '" + name +
                              "' is unknown; use classical (the default), geometry or texture");
    }
    SaliencyPrediction pred = predict_classical(mesh, method);
    for (const std::string& w : pred.warnings)
      std::fprintf(stderr, "texsal: warning: %s\n", w.c_str());
    opt.saliency = std::move(pred.values);
    saliency_source = std::string("predicted (") + saliency_method_name(pred.method_used) + ")";
  }
  if (!(a.strength >= 0)) {
    throw InvalidInputError("--strength " + std::to_string(a.strength) + " must be >= 0");
  }
  if (!(a.hausdorff_guard >= 0)) {
    throw InvalidInputError("--hausdorff-guard " + std::to_string(a.hausdorff_guard) +
                            " must be >= 0 (0 turns the guard off)");
  }
  opt.strength = a.strength;
  opt.hausdorff_guard = a.hausdorff_guard;
  opt.uv_weight = a.uv_weight;
  opt.lock_boundary = !a.unlock_boundary;
  if (a.threads < 0) {
    throw InvalidInputError("--threads " + std::to_string(a.threads) +
                            " must be >= 0 (0 = all cores)");
  }
  opt.threads = a.threads;
  opt.parts = a.parts;
  const auto t0 = std::chrono::steady_clock::now();
  const SimplifyResult res = simplify(mesh, opt);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::string report_text;
  if (!a.report.empty()) {
    QualityOptions qo;
    qo.samples = a.report_samples;
    const QualityReport q = measure_quality(mesh, res.mesh, opt.saliency, qo);
    nlohmann::json j;
    j["input"] = a.mesh;
    j["output"] = a.output;
    j["input_faces"] = res.input_faces;
    j["output_faces"] = res.mesh.num_faces();
    j["target_faces"] = res.target_faces;
    j["stop_reason"] = to_string(res.stop_reason);
    j["message"] = res.message;
    j["saliency"] =
        saliency_source.empty() ? nlohmann::json(nullptr) : nlohmann::json(saliency_source);
    j["strength"] = opt.saliency.empty() ? 0.0 : opt.strength;
    j["seconds"] = seconds;
    j["collapses"] = res.collapses;
    j["part_collapses"] = res.part_collapses;
    j["locked_vertices"] = res.locked_vertices;
    j["nonmanifold_edges"] = res.nonmanifold_edges;
    j["back_to_back_faces"] = res.back_to_back_faces;
    j["hausdorff_guard"] = opt.saliency.empty() ? 0.0 : opt.hausdorff_guard;
    if (res.stop_reason == StopReason::kNoValidCollapse) {
      const auto& d = res.stop_detail;
      j["stop_detail"] = {{"vertices", d.vertices},
                          {"locked_boundary", d.locked_boundary},
                          {"locked_seam", d.locked_seam},
                          {"locked_both", d.locked_both},
                          {"locked_nonmanifold", d.locked_nonmanifold},
                          {"edges", d.edges},
                          {"edges_locked", d.edges_locked},
                          {"edges_constrained", d.edges_constrained},
                          {"edges_invalid", d.edges_invalid}};
    }
    j["quality"] = quality_json(q, !opt.saliency.empty());
    report_text = j.dump(2) + "\n";
  }
  std::vector<uint8_t> picture_png;
  if (!a.picture.empty()) {
    // Input, its saliency (if any) and the output, from one view.
    std::vector<PicturePanel> panels = {{&mesh, std::to_string(mesh.num_faces()) + " faces"}};
    if (!opt.saliency.empty()) panels.push_back({&mesh, "saliency", &opt.saliency});
    panels.push_back(
        {&res.mesh,
         std::to_string(res.mesh.num_faces()) + " faces" +
             (opt.saliency.empty() ? ""
                                   : ", strength " + std::to_string(std::lround(opt.strength)))});
    picture_png = picture_side_by_side(panels, 512).encode_png();
  }
  std::string view_html;
  if (!a.view.empty()) {
    // Input and output side by side, each with its saliency (the output's carried).
    std::vector<render::ViewerModel> models(2);
    models[0] = {"input, " + std::to_string(mesh.num_faces()) + " faces", &mesh, {}, {}};
    models[1] = {"output, " + std::to_string(res.mesh.num_faces()) + " faces", &res.mesh, {}, {}};
    if (!opt.saliency.empty()) {
      models[0].maps.push_back({"saliency", opt.saliency});
      models[1].maps.push_back({"saliency", res.saliency});
    }
    render::ViewerOptions vo;
    vo.title = std::filesystem::path(a.mesh).filename().string() + " simplified";
    vo.summary =
        std::to_string(mesh.num_faces()) + " -> " + std::to_string(res.mesh.num_faces()) + " faces";
    vo.generator = std::string("texsal ") + TEXSAL_VERSION;
    view_html = render::viewer_html(models, vo);
  }
  std::string prov_text;
  for (int32_t f : res.provenance) prov_text += std::to_string(f) + "\n";

  // Write: mesh, then the side files (each atomic).
  ensure_parent_directory(a.output);
  save_mesh(res.mesh, a.output);
  if (!a.provenance.empty()) {
    ensure_parent_directory(a.provenance);
    write_file_atomic(a.provenance, prov_text);
  }
  std::string sal_out;
  if (!opt.saliency.empty()) {
    sal_out = a.saliency_out.empty() ? default_saliency_out(a.output) : a.saliency_out;
    ensure_parent_directory(sal_out);
    write_face_values(sal_out, res.saliency);
  }
  if (!a.report.empty()) {
    ensure_parent_directory(a.report);
    write_file_atomic(a.report, report_text);
  }
  if (!a.picture.empty()) {
    ensure_parent_directory(a.picture);
    write_file_atomic(a.picture, picture_png.data(), picture_png.size());
  }
  if (!a.view.empty()) {
    ensure_parent_directory(a.view);
    write_file_atomic(a.view, view_html);
  }
  std::printf("%s: %s in %.3f s; wrote %s%s%s%s%s\n", a.mesh.c_str(), res.message.c_str(), seconds,
              a.output.c_str(), sal_out.empty() ? "" : (", " + sal_out).c_str(),
              a.report.empty() ? "" : (", " + a.report).c_str(),
              a.picture.empty() ? "" : (", " + a.picture).c_str(),
              a.view.empty() ? "" : (", " + a.view).c_str());
  if (res.nonmanifold_edges > 0) {
    std::printf("note: %lld non-manifold edges: their vertices were kept fixed\n",
                static_cast<long long>(res.nonmanifold_edges));
  }
  if (res.back_to_back_faces > 0) {
    std::printf("note: %lld back-to-back duplicate faces: simplified as a second layer\n",
                static_cast<long long>(res.back_to_back_faces));
  }
}

void add_simplify_command(CLI::App& app) {
  auto a = std::make_shared<SimplifyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simplify", "Saliency-guided simplification that keeps UVs, seams and materials");
  cmd->add_option("mesh", a->mesh, "Mesh file (.obj, .gltf, .glb)")->required();
  auto* faces = cmd->add_option("--faces", a->faces, "Target face count");
  cmd->add_option("--ratio", a->ratio, "Fraction of the faces to keep, in (0, 1]")->excludes(faces);
  auto* sal = cmd->add_option("--saliency", a->saliency,
                              "Per-face saliency CSV (#F lines, the mesh's face order)");
  cmd->add_option("--predict", a->predict_method,
                  "Compute saliency first with a training-free predictor: classical (default), "
                  "geometry or texture (write --predict=NAME, or put it after MESH)")
      ->expected(0, 1)
      ->excludes(sal)
      ->each([a](const std::string&) { a->predict = true; });
  cmd->add_option("--strength", a->strength,
                  "Importance weight w = 1 + strength * s for normalised saliency s in [0,1]")
      ->capture_default_str();
  cmd->add_option("--hausdorff-guard", a->hausdorff_guard,
                  "With saliency: bound the unweighted collapse cost by G x the largest of a "
                  "plain run (G = 1.69 aims at <= 1.3x its Hausdorff distance); 0: off")
      ->capture_default_str();
  cmd->add_option("--uv-weight", a->uv_weight,
                  "Weight of UV against position (diagonal units) in the quadric")
      ->capture_default_str();
  cmd->add_flag("--unlock-boundary", a->unlock_boundary,
                "Let open-boundary vertices slide along the boundary (default: kept fixed)");
  cmd->add_option("--parts", a->parts,
                  "Parts whose collapses run on threads first (1 = one global greedy order)")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads,
                  "Threads (0 = all cores); the result is the same for any count")
      ->capture_default_str();
  cmd->add_option("-o,--output", a->output, "Output .obj (+ .mtl, images copied) or .glb")
      ->required();
  cmd->add_option("--report", a->report, "Quality report JSON (distances, colour error)");
  cmd->add_option("--report-samples", a->report_samples, "Surface samples per direction")
      ->capture_default_str();
  cmd->add_option("--provenance", a->provenance,
                  "CSV of the input face each output face came from (one per line)");
  cmd->add_option("--picture", a->picture,
                  "PNG of the input and the output side by side: texture, shading and edges");
  cmd->add_option("--view", a->view,
                  "HTML page (texsal view) of the input and the output side by side, with the "
                  "saliency and the output's carried saliency");
  cmd->add_option("--saliency-out", a->saliency_out,
                  "Carried per-face saliency of the output (default: OUT.saliency.csv)");
  cmd->callback([a, cmd]() {
    if (cmd->count("--predict") > 0) a->predict = true;
    run_simplify(*a);
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(70, add_simplify_command);

}  // namespace texsal::cli
