#include "texsal/saliency/texture_saliency.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/topology.h"
#include "texsal/saliency/surface_filters.h"
#include "texsal/texture/heatmap.h"
#include "texsal/texture/sampling.h"

namespace texsal {

namespace {

Eigen::Vector3f srgb_to_lab(const Eigen::Vector3f& srgb) {
  const float r = srgb_to_linear(srgb[0]), g = srgb_to_linear(srgb[1]), b = srgb_to_linear(srgb[2]);
  // Linear sRGB -> XYZ (D65), normalised by the white point.
  const float x = (0.4124564f * r + 0.3575761f * g + 0.1804375f * b) / 0.95047f;
  const float y = 0.2126729f * r + 0.7151522f * g + 0.0721750f * b;
  const float z = (0.0193339f * r + 0.1191920f * g + 0.9503041f * b) / 1.08883f;
  auto f = [](float t) { return t > 0.008856452f ? std::cbrt(t) : t / 0.12841855f + 0.137931034f; };
  const float fx = f(x), fy = f(y), fz = f(z);
  return {116.f * fy - 16.f, 500.f * (fx - fy), 200.f * (fy - fz)};
}

}  // namespace

bool has_surface_color(const TexturedMesh& mesh) {
  if (!mesh.colors.empty()) return true;
  std::set<std::array<float, 4>> base;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Material* m = mesh.face_material(f);
    if (m && m->base_color_image != kNone && !mesh.images.empty() &&
        !mesh.images[m->base_color_image].empty()) {
      return true;
    }
    base.insert(m ? m->base_color : std::array<float, 4>{1.f, 1.f, 1.f, 1.f});
    if (base.size() > 1) return true;
  }
  return false;
}

FaceColors face_surface_colors(const TexturedMesh& mesh, int max_subdivision) {
  const int32_t nf = mesh.num_faces();
  FaceColors out;
  out.lab.assign(3 * static_cast<size_t>(nf), 0.f);
  out.detail.assign(nf, 0.f);
  const bool vertex_colors = mesh.colors.size() == 3 * static_cast<size_t>(mesh.num_vertices());
  const int nmax = std::max(1, max_subdivision);
  tbb::parallel_for(tbb::blocked_range<int32_t>(0, nf), [&](const tbb::blocked_range<int32_t>& r) {
    for (int32_t f = r.begin(); f != r.end(); ++f) {
      const Material* mat = mesh.face_material(f);
      const Image* img = mesh.face_image(f);
      const Eigen::Vector2f t0 = mesh.corner_uv(f, 0), t1 = mesh.corner_uv(f, 1),
                            t2 = mesh.corner_uv(f, 2);
      int n = 1;
      if (img && !img->empty()) {
        const Eigen::Vector2f e1 = t1 - t0, e2 = t2 - t0;
        const double texels = 0.5 * std::fabs(e1.x() * e2.y() - e1.y() * e2.x()) * img->width *
                              static_cast<double>(img->height);
        n = std::min(nmax, std::max(2, static_cast<int>(std::ceil(std::sqrt(texels) / 2.0))));
      }
      Eigen::Vector3f vc[3] = {Eigen::Vector3f::Ones(), Eigen::Vector3f::Ones(),
                               Eigen::Vector3f::Ones()};
      if (vertex_colors) {
        for (int c = 0; c < 3; ++c) {
          const int32_t v = mesh.face_vertex(f, c);
          vc[c] = {mesh.colors[3 * v], mesh.colors[3 * v + 1], mesh.colors[3 * v + 2]};
        }
      }
      Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
      int count = 0;
      auto sample = [&](double a, double b) {
        const double w0 = 1.0 - a - b;
        const Eigen::Vector2f uv =
            (static_cast<float>(w0) * t0 + static_cast<float>(a) * t1 + static_cast<float>(b) * t2);
        Eigen::Vector3f rgb = Eigen::Vector3f::Ones();
        if (mat) rgb = sample_material(mesh, *mat, uv, Filter::kBilinear).head<3>();
        if (vertex_colors) {
          rgb = rgb.cwiseProduct(static_cast<float>(w0) * vc[0] + static_cast<float>(a) * vc[1] +
                                 static_cast<float>(b) * vc[2]);
        }
        const Eigen::Vector3d lab = srgb_to_lab(rgb.cwiseMax(0.f).cwiseMin(1.f)).cast<double>();
        sum += lab;
        sum2 += lab.cwiseProduct(lab);
        ++count;
      };
      // Centroids of the n^2 sub-triangles: strictly inside the face.
      for (int i = 0; i < n; ++i) {
        for (int j = 0; i + j < n; ++j) {
          sample((i + 1.0 / 3.0) / n, (j + 1.0 / 3.0) / n);
          if (i + j < n - 1) sample((i + 2.0 / 3.0) / n, (j + 2.0 / 3.0) / n);
        }
      }
      const Eigen::Vector3d mean = sum / count;
      const Eigen::Vector3d var = (sum2 / count - mean.cwiseProduct(mean)).cwiseMax(0.0);
      for (int a = 0; a < 3; ++a) out.lab[3 * f + a] = static_cast<float>(mean[a]);
      out.detail[f] = static_cast<float>(std::sqrt(var.sum()));
    }
  });
  return out;
}

TextureSaliency texture_saliency(const TexturedMesh& mesh, const TextureSaliencyOptions& options) {
  if (mesh.num_faces() == 0) {
    throw InvalidInputError(mesh.source_path + ": the mesh has no faces; saliency needs a surface");
  }
  if (!(options.epsilon_fraction > 0) || options.scales.empty() || !(options.cutoff > 0) ||
      !(options.detail_weight >= 0 && options.detail_weight <= 1)) {
    throw InvalidInputError(
        "texture saliency: epsilon, scales and cutoff must be positive and detail_weight in [0,1]");
  }
  TextureSaliency result;
  result.colors = face_surface_colors(mesh, options.max_subdivision);
  const FaceGeometry geo = compute_face_geometry(mesh.positions, mesh.faces);
  const int32_t nf = mesh.num_faces();
  result.epsilon = options.epsilon_fraction * invariant_diameter(mesh);

  const std::vector<double> multiples = center_surround_multiples(options.scales);
  std::vector<double> sigmas;
  for (double m : multiples) sigmas.push_back(m * std::max(result.epsilon, 1e-30));
  const std::vector<float> avg =
      gaussian_averages(geo.centers, geo.areas, result.colors.lab, 3, sigmas, options.cutoff,
                        options.cluster_fraction);
  // Edge-adjacent faces as the neighbourhood of the local-maximum test.
  const Topology topo = build_topology(mesh);
  std::vector<int32_t> offsets(nf + 1), adjacency(3 * static_cast<size_t>(nf));
  for (int32_t f = 0; f <= nf; ++f) offsets[f] = 3 * f;
  adjacency = topo.edge_neighbors;

  const size_t ns = sigmas.size();
  auto index_of = [&](double m) {
    return static_cast<size_t>(std::lower_bound(multiples.begin(), multiples.end(), m) -
                               multiples.begin());
  };
  std::vector<float> contrast(nf, 0.f), level(nf);
  for (double s : options.scales) {
    const size_t a = index_of(s), b = index_of(2 * s);
    for (int32_t f = 0; f < nf; ++f) {
      const float* ca = &avg[(f * ns + a) * 3];
      const float* cb = &avg[(f * ns + b) * 3];
      const float d0 = ca[0] - cb[0], d1 = ca[1] - cb[1], d2 = ca[2] - cb[2];
      level[f] = std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    }
    const std::vector<float> sup = normalize_and_suppress(level, offsets, adjacency);
    for (int32_t f = 0; f < nf; ++f) contrast[f] += sup[f];
  }
  contrast = normalize01(std::move(contrast));
  const std::vector<float> detail =
      normalize_and_suppress(result.colors.detail, offsets, adjacency);
  const float w = static_cast<float>(options.detail_weight);
  std::vector<float> t(nf);
  for (int32_t f = 0; f < nf; ++f) t[f] = (1.f - w) * contrast[f] + w * detail[f];
  result.face = normalize01(std::move(t));
  return result;
}

}  // namespace texsal
