#include "texsal/saliency/surface_filters.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <set>
#include <type_traits>

namespace texsal {

namespace {

struct Sources {
  std::vector<float> points;  // #S x 3
  std::vector<float> weights;
  std::vector<float> values;  // #S x dim
};

/// Merges points per cubic cell of side `cell` (weighted centroid, summed weight, weighted mean
/// value; unweighted means for a cell of zero total weight). cell <= 0: a copy.
Sources cluster_sources(const std::vector<float>& points, const std::vector<float>& weights,
                        const std::vector<float>& values, int dim, double cell) {
  const size_t np = points.size() / 3;
  Sources out;
  if (!(cell > 0)) {
    out.points = points;
    out.weights = weights.empty() ? std::vector<float>(np, 1.f) : weights;
    out.values = values;
    return out;
  }
  using Key = std::array<int64_t, 3>;
  std::vector<std::pair<Key, int32_t>> keys(np);
  for (size_t i = 0; i < np; ++i) {
    Key key;
    for (int a = 0; a < 3; ++a) key[a] = static_cast<int64_t>(std::floor(points[3 * i + a] / cell));
    keys[i] = {key, static_cast<int32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  for (size_t b = 0; b < np;) {
    size_t e = b;
    double wsum = 0, usum = 0;
    Eigen::Vector3d pw = Eigen::Vector3d::Zero(), pu = Eigen::Vector3d::Zero();
    std::vector<double> vw(dim, 0.0), vu(dim, 0.0);
    for (; e < np && keys[e].first == keys[b].first; ++e) {
      const int32_t i = keys[e].second;
      const double w = weights.empty() ? 1.0 : weights[i];
      const Eigen::Vector3d p(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
      wsum += w;
      usum += 1;
      pw += w * p;
      pu += p;
      for (int d = 0; d < dim; ++d) {
        vw[d] += w * values[static_cast<size_t>(i) * dim + d];
        vu[d] += values[static_cast<size_t>(i) * dim + d];
      }
    }
    const bool weighted = wsum > 0;
    const Eigen::Vector3d p = weighted ? Eigen::Vector3d(pw / wsum) : Eigen::Vector3d(pu / usum);
    for (int a = 0; a < 3; ++a) out.points.push_back(static_cast<float>(p[a]));
    out.weights.push_back(static_cast<float>(wsum));
    for (int d = 0; d < dim; ++d)
      out.values.push_back(static_cast<float>(weighted ? vw[d] / wsum : vu[d] / usum));
    b = e;
  }
  return out;
}

/// Uniform grid over the sources with cells of `cell`, CSR by cell.
struct Grid {
  Eigen::Vector3d lo;
  double cell = 1;
  int dims[3] = {1, 1, 1};
  std::vector<int32_t> start;                  // num_cells + 1
  std::vector<float> points, weights, values;  // sorted by cell

  int coord(double x, int a) const {
    return std::min(dims[a] - 1, std::max(0, static_cast<int>(std::floor((x - lo[a]) / cell))));
  }
};

Grid build_grid(const Sources& src, int dim, double radius) {
  Grid g;
  const size_t np = src.weights.size();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (size_t i = 0; i < np; ++i) {
    const Eigen::Vector3d p(src.points[3 * i], src.points[3 * i + 1], src.points[3 * i + 2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  g.lo = lo;
  const double extent = (hi - lo).maxCoeff();
  // Cells of half the query radius (a query scans 5^3 cells, 3.7x the ball's volume, against
  // 6.4x for 3^3 cells of the radius), capped at 256 per axis so tiny radii do not blow up memory.
  g.cell = std::max(radius / 2, extent / 255.0);
  if (!(g.cell > 0)) g.cell = 1.0;
  for (int a = 0; a < 3; ++a)
    g.dims[a] = static_cast<int>(std::floor((hi[a] - lo[a]) / g.cell)) + 1;
  const size_t num_cells = static_cast<size_t>(g.dims[0]) * g.dims[1] * g.dims[2];
  std::vector<int32_t> cell_of(np);
  g.start.assign(num_cells + 1, 0);
  for (size_t i = 0; i < np; ++i) {
    const int cx = g.coord(src.points[3 * i], 0), cy = g.coord(src.points[3 * i + 1], 1),
              cz = g.coord(src.points[3 * i + 2], 2);
    cell_of[i] = static_cast<int32_t>((static_cast<size_t>(cz) * g.dims[1] + cy) * g.dims[0] + cx);
    ++g.start[cell_of[i] + 1];
  }
  for (size_t c = 0; c < num_cells; ++c) g.start[c + 1] += g.start[c];
  std::vector<int32_t> fill(g.start.begin(), g.start.end() - 1);
  g.points.resize(3 * np);
  g.weights.resize(np);
  g.values.resize(np * dim);
  for (size_t i = 0; i < np; ++i) {
    const int32_t k = fill[cell_of[i]]++;
    for (int a = 0; a < 3; ++a) g.points[3 * k + a] = src.points[3 * i + a];
    g.weights[k] = src.weights[i];
    for (int d = 0; d < dim; ++d)
      g.values[static_cast<size_t>(k) * dim + d] = src.values[i * dim + d];
  }
  return g;
}

}  // namespace

std::vector<float> gaussian_averages(const std::vector<float>& points,
                                     const std::vector<float>& weights,
                                     const std::vector<float>& values, int dim,
                                     const std::vector<double>& sigmas, double cutoff,
                                     double cluster_fraction) {
  const size_t np = points.size() / 3;
  const int ns = static_cast<int>(sigmas.size());
  std::vector<float> out(np * ns * dim, 0.f);
  if (np == 0 || ns == 0) return out;
  for (int s = 0; s < ns; ++s) {
    const double sigma = sigmas[s];
    const double radius = cutoff * sigma;
    const Sources src = cluster_sources(points, weights, values, dim, cluster_fraction * sigma);
    const Grid g = build_grid(src, dim, radius);
    const double cut2 = radius * radius, inv2s2 = 1.0 / (2.0 * sigma * sigma);
    const int reach = static_cast<int>(std::ceil(radius / g.cell - 1e-9));
    // Queries in grid-cell order, so that consecutive queries scan the same source cells.
    std::vector<std::pair<int64_t, int32_t>> qorder(np);
    for (size_t i = 0; i < np; ++i) {
      const int cx = g.coord(points[3 * i], 0), cy = g.coord(points[3 * i + 1], 1),
                cz = g.coord(points[3 * i + 2], 2);
      qorder[i] = {(static_cast<int64_t>(cz) * g.dims[1] + cy) * g.dims[0] + cx,
                   static_cast<int32_t>(i)};
    }
    std::sort(qorder.begin(), qorder.end());
    // exp(-d^2 / (2 sigma^2)) from a table over u = d^2 / cut^2 in [0, 1] with linear
    // interpolation: relative error < 1e-7 (the curvature of the table cell), 3-4x faster than exp.
    constexpr int kTable = 4096;
    std::array<float, kTable + 2> table;
    for (int t = 0; t <= kTable + 1; ++t) {
      table[t] = static_cast<float>(std::exp(-(static_cast<double>(t) / kTable) * cut2 * inv2s2));
    }
    const float cut2f = static_cast<float>(cut2), to_table = static_cast<float>(kTable / cut2);
    auto kernel = [&](auto dim_tag, const tbb::blocked_range<size_t>& range) {
      constexpr int kDim = decltype(dim_tag)::value;
      const int nd = kDim > 0 ? kDim : dim;
      std::vector<double> num(nd);
      for (size_t q = range.begin(); q != range.end(); ++q) {
        const size_t i = static_cast<size_t>(qorder[q].second);
        const float px = points[3 * i], py = points[3 * i + 1], pz = points[3 * i + 2];
        const int cx = g.coord(px, 0), cy = g.coord(py, 1), cz = g.coord(pz, 2);
        std::fill(num.begin(), num.end(), 0.0);
        double den = 0;
        for (int z = std::max(0, cz - reach); z <= std::min(g.dims[2] - 1, cz + reach); ++z) {
          for (int y = std::max(0, cy - reach); y <= std::min(g.dims[1] - 1, cy + reach); ++y) {
            const size_t row = (static_cast<size_t>(z) * g.dims[1] + y) * g.dims[0];
            const int32_t b = g.start[row + std::max(0, cx - reach)];
            const int32_t e = g.start[row + std::min(g.dims[0] - 1, cx + reach) + 1];
            for (int32_t j = b; j < e; ++j) {
              const float dx = g.points[3 * j] - px, dy = g.points[3 * j + 1] - py,
                          dz = g.points[3 * j + 2] - pz;
              const float d2 = dx * dx + dy * dy + dz * dz;
              if (d2 >= cut2f) continue;
              const float u = d2 * to_table;
              const int t = static_cast<int>(u);
              const float gauss =
                  table[t] + (u - static_cast<float>(t)) * (table[t + 1] - table[t]);
              const float w = g.weights[j] * gauss;
              den += w;
              const float* v = &g.values[static_cast<size_t>(j) * nd];
              for (int d = 0; d < nd; ++d) num[d] += w * v[d];
            }
          }
        }
        float* o = &out[(i * ns + s) * dim];
        for (int d = 0; d < nd; ++d) {
          o[d] = den > 0 ? static_cast<float>(num[d] / den) : values[i * dim + d];
        }
      }
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(0, np, 256),
                      [&](const tbb::blocked_range<size_t>& range) {
                        if (dim == 1) {
                          kernel(std::integral_constant<int, 1>(), range);
                        } else if (dim == 3) {
                          kernel(std::integral_constant<int, 3>(), range);
                        } else {
                          kernel(std::integral_constant<int, 0>(), range);
                        }
                      });
  }
  return out;
}

std::vector<float> normalize01(std::vector<float> map) {
  if (map.empty()) return map;
  const auto [mn, mx] = std::minmax_element(map.begin(), map.end());
  const float lo = *mn, span = *mx - *mn;
  for (float& v : map) v = span > 0 ? std::min(1.f, std::max(0.f, (v - lo) / span)) : 0.f;
  return map;
}

std::vector<float> normalize_and_suppress(const std::vector<float>& map,
                                          const std::vector<int32_t>& offsets,
                                          const std::vector<int32_t>& adjacency, double* factor) {
  std::vector<float> n = normalize01(map);
  const size_t count = n.size();
  size_t global = 0;
  for (size_t i = 1; i < count; ++i)
    if (n[i] > n[global]) global = i;
  double sum = 0;
  long maxima = 0;
  for (size_t i = 0; i < count; ++i) {
    if (i == global || !(n[i] > 0.f)) continue;
    bool is_max = true;
    for (int32_t k = offsets[i]; k < offsets[i + 1] && is_max; ++k)
      is_max = n[adjacency[k]] <= n[i];
    if (is_max) {
      sum += n[i];
      ++maxima;
    }
  }
  const double mean_other = maxima > 0 ? sum / static_cast<double>(maxima) : 0.0;
  const double f = count > 0 && n[global] > 0 ? (1.0 - mean_other) * (1.0 - mean_other) : 0.0;
  for (float& v : n) v = static_cast<float>(v * f);
  if (factor) *factor = f;
  return n;
}

namespace {
std::vector<char> referenced(const TexturedMesh& mesh) {
  std::vector<char> used(mesh.num_vertices(), 0);
  for (int32_t v : mesh.faces) used[v] = 1;
  return used;
}
}  // namespace

double invariant_diameter(const TexturedMesh& mesh) {
  const int32_t nf = mesh.num_faces();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double area = 0;
  for (int32_t f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = mesh.position(mesh.face_vertex(f, 0)).cast<double>();
    const Eigen::Vector3d b = mesh.position(mesh.face_vertex(f, 1)).cast<double>();
    const Eigen::Vector3d d = mesh.position(mesh.face_vertex(f, 2)).cast<double>();
    const double w = 0.5 * (b - a).cross(d - a).norm();
    c += w * (a + b + d) / 3.0;
    area += w;
  }
  const std::vector<char> used = referenced(mesh);
  if (area > 0) {
    c /= area;
  } else {
    long n = 0;
    for (int32_t v = 0; v < mesh.num_vertices(); ++v)
      if (used[v]) c += mesh.position(v).cast<double>(), ++n;
    if (n > 0) c /= static_cast<double>(n);
  }
  double r2 = 0;
  for (int32_t v = 0; v < mesh.num_vertices(); ++v)
    if (used[v]) r2 = std::max(r2, (mesh.position(v).cast<double>() - c).squaredNorm());
  return 2.0 * std::sqrt(r2);
}

double axis_aligned_diagonal(const TexturedMesh& mesh) {
  const std::vector<char> used = referenced(mesh);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  bool any = false;
  for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
    if (!used[v]) continue;
    lo = lo.cwiseMin(mesh.position(v).cast<double>());
    hi = hi.cwiseMax(mesh.position(v).cast<double>());
    any = true;
  }
  return any ? (hi - lo).norm() : 0.0;
}

std::vector<double> center_surround_multiples(const std::vector<double>& scales) {
  std::set<double> all;
  for (double s : scales) {
    all.insert(s);
    all.insert(2 * s);
  }
  return std::vector<double>(all.begin(), all.end());
}

}  // namespace texsal
