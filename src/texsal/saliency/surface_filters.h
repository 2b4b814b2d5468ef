// Building blocks shared by the classical predictors (geometry_saliency.h, texture_saliency.h):
// multi-scale Gaussian-weighted averages over Euclidean neighbourhoods through a uniform grid
// (never O(#P^2) memory), and the Itti / Lee-Varshney-Jacobs non-linear normalisation.
#pragma once

#include <cstdint>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// For every point i and every sigma s:
///   avg[i][s] = sum_{j : |x_j - x_i| < cutoff * sigma_s} w_j g_ij v_j / sum_j w_j g_ij,
///   g_ij = exp(-|x_j - x_i|^2 / (2 sigma_s^2)).
/// `points` #P x 3, `weights` #P (empty = all 1), `values` #P x dim. Returns #P x #sigmas x dim.
/// A point always counts itself; a point whose neighbourhood has zero total weight gets its own
/// value.
///
/// Density: with `cluster_fraction` c > 0, the sources j of scale s are first merged per cubic cell
/// of side c * sigma_s into one source at their weighted centroid carrying their summed weight and
/// weighted mean value (the queries stay exact). Cells holding one point are exact, so on meshes
/// whose spacing is above c * sigma nothing changes; in dense regions the cost per query is bounded
/// by the ~(2 cutoff / c)^2 cells a surface crosses inside the ball, instead of growing with the
/// local vertex count. The approximation error is second order in c: the within-cell spread
/// (c sigma)^2 / 4 against sigma^2, about 1.6 % of a weight at c = 1/4, and it largely cancels
/// between numerator and denominator. c = 0: exact sums.
/// Cost: O(#P #sigmas k), k <= the clusters within cutoff * sigma; memory O(#P (#sigmas dim + 1)).
/// Parallel (oneTBB) over queries; deterministic (each output is summed in a fixed order).
std::vector<float> gaussian_averages(const std::vector<float>& points,
                                     const std::vector<float>& weights,
                                     const std::vector<float>& values, int dim,
                                     const std::vector<double>& sigmas, double cutoff,
                                     double cluster_fraction = 0.25);

/// The distinct multiples of the mesh size a centre-surround operator at `scales` filters with,
/// sorted: every s_i (centre) and 2 s_i (surround), duplicates once.
std::vector<double> center_surround_multiples(const std::vector<double>& scales);

/// The non-linear suppression of Itti et al. 1998 as used by Lee, Varshney, Jacobs 2005: the map
/// is min-max normalised to [0,1], then multiplied by (M - m)^2, M = 1 the global maximum and m
/// the mean of the other local maxima (elements >= all their neighbours, value > 0). Maps with one
/// dominant peak keep their weight, maps with many similar peaks are suppressed. A constant map
/// becomes all zeros. `neighbors` is CSR: the neighbours of i are
/// adjacency[offsets[i] .. offsets[i+1]). Returns the factor (M - m)^2 in *factor if given.
std::vector<float> normalize_and_suppress(const std::vector<float>& map,
                                          const std::vector<int32_t>& offsets,
                                          const std::vector<int32_t>& adjacency,
                                          double* factor = nullptr);

/// Min-max normalisation to [0,1]; a constant (or empty) map becomes all zeros.
std::vector<float> normalize01(std::vector<float> map);

/// A rotation- and translation-invariant size of the mesh: twice the largest distance of a
/// referenced vertex from the area-weighted surface centroid (the diameter of the bounding sphere
/// about the centroid). For box-like shapes it equals the bounding-box diagonal that Lee et al.
/// use; for round shapes it is up to sqrt(3) smaller. 0 for an empty mesh.
double invariant_diameter(const TexturedMesh& mesh);

/// Diagonal of the axis-aligned bounding box of the referenced vertices (the literal LVJ choice,
/// not invariant to rotation).
double axis_aligned_diagonal(const TexturedMesh& mesh);

}  // namespace texsal
