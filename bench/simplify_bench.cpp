// texsal simplify vs meshoptimizer on real meshes: at 8K and 16K faces (every listed mesh with more
// faces than the target) and ToyCar at 10 %. The meshes are read from the test corpus
// (tests/data/meshes) or from `--assets DIR`, a folder laid out the same way with more of them
// (bob, doll, girlStanding, hamburger, horse, MaterialsVariantsShoe are not in the corpus); a
// mesh missing there is left out with a note. Columns: time (median of runs), output
// faces, input triangles per second, Hausdorff and RMS (fractions of the bbox diagonal),
// saliency-weighted RMS, texture colour error (quality.h, 100K samples per direction).
//
// Saliency: a smooth synthetic map, exp(-d^2 / (2 (0.2 diag)^2)) with d the geodesic-ish
// distance (Dijkstra over face centroids through shared edges; Euclidean where unreachable) from
// the face with the highest centroid (+y, the head of the figures). The same map drives texsal's
// weighting and the weighted error of every method.
//
// Peer: Debian's meshoptimizer 0.18 has no meshopt_simplifyWithAttributes (added in 0.20), so it
// runs meshopt_simplify on a vertex buffer split by (position, uv, material): seams and material
// boundaries are kept as attribute seams, but UVs do not enter its error. Open borders are locked
// (meshopt_SimplifyLockBorder), as texsal locks them by default.
//
// Per mesh and target, the texsal+saliency row also gives the ratios, sal-RMS and
// Hausdorff over plain texsal's; the end prints the means, the median Mtri/s, how many rows meet
// each goal of issue 7, and per mesh a density-model bound on the sal-RMS ratio (model_bound()).
//
// With a fourth argument `classical`, the saliency is instead the training-free predictor's
// (saliency/classical.h, SaliencyMethod::kClassical).
//
// Any other fourth argument is a folder of per-face maps, DIR/<mesh file stem>.csv (one value per
// face, the mesh's face order; texsal predict or texsal gaze write them): real eye-tracking maps,
// or the simulated study of bench/simulated_gaze_maps.sh. A mesh without a map is left out.
//
// A fifth argument sets the blob's width (sigma, a fraction of the bounding-box diagonal;
// default 0.2): the narrower the map, the more weighting can gain (docs/simplify.md).
//
// A sixth sets SimplifyOptions::parts (default 4; 1: one global greedy order, no first phase).
//
//   build/bench/simplify_bench [runs=3] [samples=100000] [strength=24] [blob|classical|DIR]
//                              [sigma]
//                              [parts=4]
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <queue>
#include <string>
#include <thread>
#include <tuple>

#include "bench_util.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/saliency/classical.h"
#include "texsal/saliency/face_values.h"
#include "texsal/simplify/quality.h"
#include "texsal/simplify/simplify.h"
#ifdef TEXSAL_HAVE_MESHOPTIMIZER
#include <meshoptimizer.h>
#endif

using namespace texsal;

namespace {

Eigen::Vector3d centroid(const TexturedMesh& m, int32_t f) {
  return (m.position(m.faces[3 * f]) + m.position(m.faces[3 * f + 1]) +
          m.position(m.faces[3 * f + 2]))
             .cast<double>() /
         3.0;
}

double g_blob_sigma = 0.2;  // the blob's width, a fraction of the bounding-box diagonal

std::vector<float> blob_saliency(const TexturedMesh& m) {
  const int32_t nf = m.num_faces();
  const Topology topo = build_topology(m);
  int32_t seed = 0;
  for (int32_t f = 1; f < nf; ++f)
    if (centroid(m, f).y() > centroid(m, seed).y()) seed = f;
  std::vector<double> d(nf, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  d[seed] = 0;
  q.push({0, seed});
  while (!q.empty()) {
    const auto [dist, f] = q.top();
    q.pop();
    if (dist > d[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t g = topo.edge_neighbors[3 * f + k];
      if (g == f) continue;
      const double nd = dist + (centroid(m, f) - centroid(m, g)).norm();
      if (nd < d[g]) {
        d[g] = nd;
        q.push({nd, g});
      }
    }
  }
  const auto box = bounding_box(m);
  const double sigma = g_blob_sigma * (box.second - box.first).norm();
  std::vector<float> s(nf);
  for (int32_t f = 0; f < nf; ++f) {
    const double dist = std::isfinite(d[f]) ? d[f] : (centroid(m, f) - centroid(m, seed)).norm();
    s[f] = static_cast<float>(std::exp(-dist * dist / (2 * sigma * sigma)));
  }
  return s;
}

// The best sal-RMS ratio any density redistribution can reach at equal face count, in a model:
// uniform curvature, squared distance ~ h^4 for local edge length h, budget sum A h^-2 fixed,
// plain = uniform h0. Minimising sum A s h^4 gives h ~ s^(-1/6) (the best any weighting can
// do, whatever its form), ratio^2 = (sum A s^(1/3))^3 / (sum A s (sum A)^2).
// `hmax` > 0 also caps h <= hmax h0 (Hausdorff ~ h^2: hmax = sqrt(1.3) for <= 1.3x).
double model_bound(const TexturedMesh& m, const std::vector<float>& sal, double hmax) {
  std::vector<double> area(m.num_faces()), s(m.num_faces());
  double total = 0, smax = 0;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.position(m.faces[3 * f]).cast<double>();
    area[f] = 0.5 * (m.position(m.faces[3 * f + 1]).cast<double>() - a)
                        .cross(m.position(m.faces[3 * f + 2]).cast<double>() - a)
                        .norm();
    s[f] = std::max(0.f, sal[f]);
    total += area[f];
    smax = std::max(smax, s[f]);
  }
  if (!(smax > 0)) return 1.0;
  auto h_of = [&](double c, double sf) {
    const double h = sf > 0 ? c * std::pow(sf / smax, -1.0 / 6.0) : 1e30;
    return hmax > 0 ? std::min(h, hmax) : h;
  };
  auto budget = [&](double c) {
    double b = 0;
    for (size_t f = 0; f < area.size(); ++f) b += area[f] / (h_of(c, s[f]) * h_of(c, s[f]));
    return b;
  };
  double lo = 1e-6, hi = 1e6;  // budget(c) decreases with c: find budget(c) = total
  for (int it = 0; it < 200; ++it) {
    const double mid = std::sqrt(lo * hi);
    (budget(mid) > total ? lo : hi) = mid;
  }
  double num = 0, den = 0;
  for (size_t f = 0; f < area.size(); ++f) {
    const double h = h_of(lo, s[f]);
    num += area[f] * s[f] * h * h * h * h;
    den += area[f] * s[f];
  }
  return std::sqrt(num / den);
}

#ifdef TEXSAL_HAVE_MESHOPTIMIZER
// Split vertices by (vertex, uv index, material), run meshopt_simplify, rebuild a textured mesh.
struct MeshoptInput {
  std::vector<float> vertices;  // x y z per split vertex
  std::vector<float> uvs;
  std::vector<int32_t> has_uv, material;
  std::vector<unsigned> indices;
};
MeshoptInput meshopt_input(const TexturedMesh& m) {
  MeshoptInput in;
  std::map<std::tuple<int32_t, int32_t, int32_t>, unsigned> ids;
  for (int32_t f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int32_t v = m.faces[3 * f + c];
      const int32_t t = m.face_uvs.empty() ? kNone : m.face_uvs[3 * f + c];
      const int32_t mat = m.face_materials.empty() ? kNone : m.face_materials[f];
      auto [it, inserted] =
          ids.emplace(std::make_tuple(v, t, mat), static_cast<unsigned>(in.material.size()));
      if (inserted) {
        for (int k = 0; k < 3; ++k) in.vertices.push_back(m.positions[3 * v + k]);
        in.uvs.push_back(t == kNone ? 0.f : m.uvs[2 * t]);
        in.uvs.push_back(t == kNone ? 0.f : m.uvs[2 * t + 1]);
        in.has_uv.push_back(t != kNone);
        in.material.push_back(mat);
      }
      in.indices.push_back(it->second);
    }
  return in;
}
TexturedMesh meshopt_output(const TexturedMesh& src, const MeshoptInput& in,
                            const std::vector<unsigned>& idx) {
  TexturedMesh out;
  out.positions = in.vertices;
  out.uvs = in.uvs;
  out.materials = src.materials;
  out.images = src.images;
  for (size_t i = 0; i < idx.size(); i += 3) {
    for (int c = 0; c < 3; ++c) {
      out.faces.push_back(static_cast<int32_t>(idx[i + c]));
      if (!src.face_uvs.empty())
        out.face_uvs.push_back(in.has_uv[idx[i + c]] ? static_cast<int32_t>(idx[i + c]) : kNone);
    }
    if (!src.face_materials.empty()) out.face_materials.push_back(in.material[idx[i]]);
  }
  return out;
}
#endif

struct Row {
  double seconds = 0;
  int64_t faces = 0;
  int64_t part_collapses = 0;
  QualityReport q;
};

// Distances in units of the bbox diagonal: Hausdorff x 1e3, RMS and saliency-weighted RMS x 1e4.
// `plain` (the texsal row of the same mesh) fills the two ratio columns.
void print_row(const std::string& mesh, int64_t in_faces, const char* method, const Row& r,
               const Row* plain = nullptr) {
  char ratios[64] = "|                 |                  |";
  if (plain)
    std::snprintf(ratios, sizeof ratios, "| %15.3f | %16.3f |",
                  r.q.weighted_rms / plain->q.weighted_rms, r.q.hausdorff / plain->q.hausdorff);
  std::printf(
      "| %-22s | %7lld | %-15s | %7lld | %8.1f | %6.2f | %7.3f | %7.3f | %7.3f | %9.3f %s\n",
      mesh.c_str(), static_cast<long long>(in_faces), method, static_cast<long long>(r.faces),
      1e3 * r.seconds, in_faces / r.seconds / 1e6, 1e3 * r.q.hausdorff, 1e4 * r.q.rms,
      1e4 * r.q.weighted_rms, 1e3 * r.q.color_rms, ratios);
}

struct Totals {
  double wrms_ratio_sum = 0, haus_ratio_sum = 0, color_vs_meshopt_sum = 0;
  int n = 0, n_meshopt = 0;
  double in_faces = 0, seconds_plain = 0, seconds_sal = 0;
  // Rows (mesh x target) meeting each goal of issue 7.
  int wrms_ok = 0, haus_ok = 0, both_ok = 0, color_ok = 0, color_plain_ok = 0, target_ok = 0;
  int speed_plain_ok = 0, speed_sal_ok = 0;
  std::vector<double> mtris_plain, mtris_sal;
  std::vector<double> mtris_plain_8k, mtris_sal_8k;  // the 8K rows (the speed goal)
  // per row where the first phase ran: plain time with parts = 1 over that with g_parts
  std::vector<double> parts_speedup;
  std::vector<double> time_vs_meshopt;  // per row: texsal+saliency time over meshoptimizer's
  std::map<std::string, std::pair<double, double>> bounds;  // per mesh: model_bound free, capped
};

double g_strength = kDefaultSaliencyStrength;
int g_parts = kDefaultSimplifyParts;
bool g_classical = false;
std::string g_maps;  // a folder of per-face maps, or empty

void run(const std::string& rel, int64_t target, double ratio, int runs, int64_t samples,
         Totals* totals) {
  const std::string path = bench::asset(rel);
  if (path.empty()) return;
  const TexturedMesh mesh = load_mesh(path);
  const int64_t nf = mesh.num_faces();
  if (target < 0) target = std::llround(ratio * static_cast<double>(nf));
  if (target >= nf) return;
  std::string name = rel.substr(rel.find_last_of('/') + 1);
  name = name.substr(0, name.find_last_of('.'));
  std::vector<float> sal;
  if (!g_maps.empty()) {
    const std::string map_path = g_maps + "/" + name + ".csv";
    if (!std::filesystem::exists(map_path)) {
      std::printf("(%s: no map %s, left out)\n", name.c_str(), map_path.c_str());
      return;
    }
    sal = read_face_values(map_path, nf);
  } else {
    sal = g_classical ? predict_classical(mesh, SaliencyMethod::kClassical).values
                      : blob_saliency(mesh);
  }
  QualityOptions qo;
  qo.samples = samples;
  if (totals->bounds.find(name) == totals->bounds.end())
    totals->bounds[name] = {model_bound(mesh, sal, 0.0), model_bound(mesh, sal, std::sqrt(1.3))};
  auto texsal_row = [&](bool weighted, double* one_order_seconds = nullptr) {
    SimplifyOptions o;
    o.target_faces = target;
    if (weighted) o.saliency = sal;
    o.strength = g_strength;
    o.parts = g_parts;
    SimplifyResult res;
    Row r;
    if (one_order_seconds) {
      // The same options with one global order (parts = 1), timed in turns with these, so the
      // first phase's speed-up is a ratio taken under the same load.
      SimplifyOptions one = o;
      one.parts = 1;
      std::vector<double> a, b;
      for (int i = 0; i < runs; ++i) {
        a.push_back(bench::median_seconds(1, [&] { res = simplify(mesh, one); }));
        b.push_back(bench::median_seconds(1, [&] { res = simplify(mesh, o); }));
      }
      *one_order_seconds = bench::median(a);
      r.seconds = bench::median(b);
    } else {
      r.seconds = bench::median_seconds(runs, [&] { res = simplify(mesh, o); });
    }
    r.faces = res.mesh.num_faces();
    r.part_collapses = res.part_collapses;
    r.q = measure_quality(mesh, res.mesh, sal, qo);
    return r;
  };
  double one_order = 0;
  const Row plain = texsal_row(false, &one_order), weighted = texsal_row(true);
  if (plain.part_collapses > 0) totals->parts_speedup.push_back(one_order / plain.seconds);
  print_row(name, nf, "texsal", plain);
  print_row(name, nf, "texsal+saliency", weighted, &plain);
  const double wrms_ratio = weighted.q.weighted_rms / plain.q.weighted_rms;
  const double haus_ratio = weighted.q.hausdorff / plain.q.hausdorff;
  totals->wrms_ratio_sum += wrms_ratio;
  totals->haus_ratio_sum += haus_ratio;
  totals->wrms_ok += wrms_ratio <= 0.7;
  totals->haus_ok += haus_ratio <= 1.3;
  totals->both_ok += wrms_ratio <= 0.7 && haus_ratio <= 1.3;
  auto within = [&](const Row& r) { return std::abs(r.faces - target) <= 0.01 * target; };
  totals->target_ok += within(plain) && within(weighted);
  const double mt_plain = nf / plain.seconds / 1e6, mt_sal = nf / weighted.seconds / 1e6;
  totals->mtris_plain.push_back(mt_plain);
  totals->mtris_sal.push_back(mt_sal);
  if (target == 8000) {
    totals->mtris_plain_8k.push_back(mt_plain);
    totals->mtris_sal_8k.push_back(mt_sal);
  }
  totals->speed_plain_ok += mt_plain >= 1.0;
  totals->speed_sal_ok += mt_sal >= 1.0;
  totals->in_faces += static_cast<double>(nf);
  totals->seconds_plain += plain.seconds;
  totals->seconds_sal += weighted.seconds;
  ++totals->n;
#ifdef TEXSAL_HAVE_MESHOPTIMIZER
  const MeshoptInput in = meshopt_input(mesh);
  std::vector<unsigned> idx(in.indices.size());
  size_t count = 0;
  Row mo;
  mo.seconds = bench::median_seconds(runs, [&] {
    count =
        meshopt_simplify(idx.data(), in.indices.data(), in.indices.size(), in.vertices.data(),
                         in.vertices.size() / 3, 3 * sizeof(float), static_cast<size_t>(target) * 3,
                         1.0f, meshopt_SimplifyLockBorder, nullptr);
  });
  idx.resize(count);
  const TexturedMesh mo_mesh = meshopt_output(mesh, in, idx);
  mo.faces = mo_mesh.num_faces();
  mo.q = measure_quality(mesh, mo_mesh, sal, qo);
  print_row(name, nf, "meshopt 0.18", mo);
  totals->color_vs_meshopt_sum += weighted.q.color_rms / mo.q.color_rms;
  totals->color_ok += weighted.q.color_rms <= mo.q.color_rms;
  totals->color_plain_ok += plain.q.color_rms <= mo.q.color_rms;
  totals->time_vs_meshopt.push_back(weighted.seconds / mo.seconds);
  ++totals->n_meshopt;
#endif
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (!bench::take_assets_flag(argc, argv)) return 2;
  const int runs = argc > 1 ? std::atoi(argv[1]) : 3;
  const int64_t samples = argc > 2 ? std::atoll(argv[2]) : 100000;
  if (argc > 3) g_strength = std::atof(argv[3]);
  const std::string map_arg = argc > 4 ? argv[4] : "blob";
  g_classical = map_arg == "classical";
  if (map_arg != "blob" && map_arg != "classical") g_maps = map_arg;
  if (argc > 5) g_blob_sigma = std::atof(argv[5]);
  if (argc > 6) g_parts = std::atoi(argv[6]);
  std::printf(
      "simplify_bench: median of %d runs, %u hardware threads (texsal simplify uses them all: "
      "SimplifyOptions::threads = 0), %lld quality samples per direction\n",
      runs, std::thread::hardware_concurrency(), static_cast<long long>(samples));
  char blob[96];
  std::snprintf(blob, sizeof blob,
                "synthetic geodesic Gaussian blob (sigma %.2f diag) around the highest face",
                g_blob_sigma);
  const std::string maps = "per-face maps from " + g_maps;
  std::printf("saliency: %s; texsal strength %.1f, parts %d\n\n",
              !g_maps.empty() ? maps.c_str()
              : g_classical   ? "predict_classical (classical)"
                              : blob,
              g_strength, g_parts);
  const std::vector<std::string> meshes = {
      "keenan-crane/blub/blub_textured.obj",
      "keenan-crane/bob/bob_tri.obj",
      "gltf-sample-assets/GlassVaseFlowers/GlassVaseFlowers.glb",
      "gltf-sample-assets/IridescenceLamp/glTF/IridescenceLamp.gltf",
      "gltf-sample-assets/MaterialsVariantsShoe/glTF/MaterialsVariantsShoe.gltf",
      "gltf-sample-assets/SheenChair/glTF/SheenChair.gltf",
      "sweethome3d/boyStanding/boyStanding.obj",
      "sweethome3d/bulldog/bulldog.obj",
      "sweethome3d/doll/doll.obj",
      "sweethome3d/girlStanding/girlStanding.obj",
      "sweethome3d/hamburger/hamburger.obj",
      "sweethome3d/horse/horse.obj",
      "sweethome3d/teddyBear/teddyBear.obj",
  };
  const char* header =
      "| mesh                   | in tris | method          | out     | ms       | Mtri/s | "
      "Hausdorff e-3 | RMS e-4 | sal-RMS e-4 | colour e-3 | sal-RMS / plain | Hausdorff / plain |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  Totals totals;
  for (int64_t target : {8000, 16000}) {
    std::printf("target %lld faces\n\n%s", static_cast<long long>(target), header);
    for (const std::string& m : meshes) run(m, target, 0, runs, samples, &totals);
    std::printf("\n");
  }
  std::printf("ToyCar at 10 %%\n\n%s", header);
  run("gltf-sample-assets/ToyCar/glTF/ToyCar.gltf", -1, 0.1, runs, samples, &totals);
  std::printf(
      "\nmeans over %d rows: saliency-weighted RMS texsal+saliency / texsal = %.3f; "
      "Hausdorff ratio = %.3f",
      totals.n, totals.wrms_ratio_sum / totals.n, totals.haus_ratio_sum / totals.n);
  if (totals.n_meshopt > 0)
    std::printf("; colour error texsal+saliency / meshopt = %.3f",
                totals.color_vs_meshopt_sum / totals.n_meshopt);
  std::printf("\nthroughput over all rows: texsal %.2f M input tris/s, texsal+saliency %.2f\n",
              totals.in_faces / totals.seconds_plain / 1e6,
              totals.in_faces / totals.seconds_sal / 1e6);
  std::printf(
      "\nmodel bound on sal-RMS(sal)/sal-RMS(plain) (uniform curvature, density redistributed "
      "freely; free / with Hausdorff <= 1.3x):\n");
  for (const auto& [mesh, b] : totals.bounds)
    std::printf("  %-22s %.3f / %.3f%s\n", mesh.c_str(), b.first, b.second,
                b.second > 0.7 ? "  (0.7x with Hausdorff <= 1.3x out of reach in the model)" : "");
  std::printf(
      "median Mtri/s per row: texsal %.2f, texsal+saliency %.2f; at 8K: texsal %.2f, "
      "texsal+saliency %.2f\n",
      bench::median(totals.mtris_plain), bench::median(totals.mtris_sal),
      bench::median(totals.mtris_plain_8k), bench::median(totals.mtris_sal_8k));
  std::printf(
      "medians per row, same run: plain texsal with one global order (parts 1) takes %.2fx the "
      "time of parts %d (%zu rows where the first phase runs); texsal+saliency takes %.2fx "
      "meshoptimizer's time (all rows)\n",
      bench::median(totals.parts_speedup), g_parts, totals.parts_speedup.size(),
      bench::median(totals.time_vs_meshopt));
  std::printf(
      "goals met, rows of %d: sal-RMS(sal)/sal-RMS(plain) <= 0.7: %d; Hausdorff(sal)/"
      "Hausdorff(plain) <= 1.3: %d; both: %d; colour(sal) <= meshopt: %d of %d (plain: %d); target "
      "within 1 %% (both texsal rows): %d; >= 1 Mtri/s: texsal %d, texsal+saliency %d\n",
      totals.n, totals.wrms_ok, totals.haus_ok, totals.both_ok, totals.color_ok, totals.n_meshopt,
      totals.color_plain_ok, totals.target_ok, totals.speed_plain_ok, totals.speed_sal_ok);
  return 0;
}
