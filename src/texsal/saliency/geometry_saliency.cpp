#include "texsal/saliency/geometry_saliency.h"

#include <algorithm>
#include <cmath>

#include "texsal/mesh/curvature.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/topology.h"
#include "texsal/saliency/surface_filters.h"

namespace texsal {

namespace {

/// CSR 1-ring of the welded vertices from the welded faces (collapsed faces skipped).
void vertex_rings(const std::vector<int32_t>& faces, int32_t nv, std::vector<int32_t>* offsets,
                  std::vector<int32_t>* adjacency) {
  std::vector<int32_t> count(nv + 1, 0);
  const size_t nf = faces.size() / 3;
  for (size_t f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) count[faces[3 * f + c] + 1] += 2;
  for (int32_t v = 0; v < nv; ++v) count[v + 1] += count[v];
  std::vector<int32_t> adj(count[nv]);
  std::vector<int32_t> fill(count.begin(), count.end() - 1);
  for (size_t f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t a = faces[3 * f + c];
      adj[fill[a]++] = faces[3 * f + (c + 1) % 3];
      adj[fill[a]++] = faces[3 * f + (c + 2) % 3];
    }
  }
  // Duplicates are harmless for the local-maximum test; self-loops of collapsed faces too
  // (a <= a holds).
  *offsets = std::move(count);
  *adjacency = std::move(adj);
}

}  // namespace

GeometrySaliency geometry_saliency(const TexturedMesh& mesh,
                                   const GeometrySaliencyOptions& options) {
  if (mesh.num_faces() == 0) {
    throw InvalidInputError(mesh.source_path + ": the mesh has no faces; saliency needs a surface");
  }
  if (!(options.epsilon_fraction > 0) || options.scales.empty() || !(options.cutoff > 0)) {
    throw InvalidInputError("geometry saliency: epsilon, scales and cutoff must be positive");
  }
  for (double s : options.scales) {
    if (!(s > 0)) throw InvalidInputError("geometry saliency: every scale must be positive");
  }
  const Topology topo = build_topology(mesh);
  const Curvature curv = compute_curvature(mesh, topo);
  const int32_t nv = topo.weld.num_welded;
  const double size = options.scale_reference == ScaleReference::kInvariantDiameter
                          ? invariant_diameter(mesh)
                          : axis_aligned_diagonal(mesh);
  GeometrySaliency result;
  result.epsilon = options.epsilon_fraction * size;

  // Referenced welded vertices only (their representative positions).
  std::vector<int32_t> rep(nv, kNone);
  for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
    const int32_t w = topo.weld.vertex_map[v];
    if (rep[w] == kNone) rep[w] = v;
  }
  std::vector<char> used(nv, 0);
  for (int32_t w : topo.weld.faces) used[w] = 1;
  std::vector<int32_t> compact(nv, kNone), ids;
  for (int32_t w = 0; w < nv; ++w) {
    if (!used[w]) continue;
    compact[w] = static_cast<int32_t>(ids.size());
    ids.push_back(w);
  }
  const size_t n = ids.size();
  std::vector<float> points(3 * n), values(n), weights;
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f p = mesh.position(rep[ids[k]]);
    for (int a = 0; a < 3; ++a) points[3 * k + a] = p[a];
    values[k] = curv.vertex_mean[ids[k]];
  }
  if (options.area_weighted) {
    weights.resize(n);
    for (size_t k = 0; k < n; ++k) weights[k] = curv.vertex_area[ids[k]];
  }
  const std::vector<double> multiples = center_surround_multiples(options.scales);
  std::vector<double> sigmas;
  for (double m : multiples) sigmas.push_back(m * result.epsilon);
  std::vector<float> avg;
  if (result.epsilon > 0) {
    avg = gaussian_averages(points, weights, values, 1, sigmas, options.cutoff,
                            options.cluster_fraction);
  } else {
    // A single point: every average is the point's own value.
    avg.resize(n * sigmas.size());
    for (size_t k = 0; k < n; ++k)
      for (size_t s = 0; s < sigmas.size(); ++s) avg[k * sigmas.size() + s] = values[k];
  }
  auto index_of = [&](double m) {
    return static_cast<size_t>(std::lower_bound(multiples.begin(), multiples.end(), m) -
                               multiples.begin());
  };
  std::vector<int32_t> compact_faces(topo.weld.faces.size());
  for (size_t i = 0; i < compact_faces.size(); ++i) compact_faces[i] = compact[topo.weld.faces[i]];
  std::vector<int32_t> offsets, adjacency;
  vertex_rings(compact_faces, static_cast<int32_t>(n), &offsets, &adjacency);
  std::vector<float> total(n, 0.f), level(n);
  const size_t ns = sigmas.size();
  for (double s : options.scales) {
    const size_t a = index_of(s), b = index_of(2 * s);
    for (size_t k = 0; k < n; ++k) level[k] = std::fabs(avg[k * ns + a] - avg[k * ns + b]);
    const std::vector<float> sup = normalize_and_suppress(level, offsets, adjacency);
    for (size_t k = 0; k < n; ++k) total[k] += sup[k];
  }
  result.vertex.assign(nv, 0.f);
  for (size_t k = 0; k < n; ++k) result.vertex[ids[k]] = total[k];
  const int32_t nf = mesh.num_faces();
  std::vector<float> face(nf);
  for (int32_t f = 0; f < nf; ++f) {
    face[f] = (total[compact_faces[3 * f]] + total[compact_faces[3 * f + 1]] +
               total[compact_faces[3 * f + 2]]) /
              3.f;
  }
  result.face = normalize01(std::move(face));
  return result;
}

}  // namespace texsal
