// Evaluation over many meshes (`texsal eval`, a trainer's test evaluation): the per-mesh
// MetricReport (metrics.h), unweighted and, when face areas are given, area-weighted; the mean
// over meshes; the published pooled SE; warnings with the mesh name; JSON and the paper's
// Markdown table.
//
// Undefined metrics (a constant map, no fixations) enter the means with their documented fallback
// value (CC 0, AUC 0.5, ...), never dropped: a collapsed model must not score better than an
// honest one. Each mean says how many meshes entered it and how many of them were undefined.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "texsal/saliency/metrics.h"

namespace texsal {

struct EvaluationOptions {
  /// Base seed of the AUCs; each mesh uses mesh_seed(seed, name), so a mesh's AUC-Borji does not
  /// depend on which other meshes are evaluated or in which order.
  uint64_t seed = 0;
  int borji_splits = 100;  ///< AucOptions::splits
  /// AucOptions::python_off_by_one (reproduce the published AUC-Judd indexing).
  bool python_off_by_one = false;
};

/// A stable per-mesh seed: seed mixed with the FNV-1a hash of name.
uint64_t mesh_seed(uint64_t seed, const std::string& name);

struct MeshEvaluation {
  std::string name;
  long faces = 0;
  bool has_fixations = false;  ///< NSS and the AUCs are meaningful only then
  bool has_areas = false;      ///< area_weighted is filled only then
  MetricReport unweighted;
  MetricReport area_weighted;
  /// "<name>: <metric>: <warning>" for each undefined metric (area-weighted ones tagged
  /// "(area-weighted)"); the "no fixation map" warnings are left out when has_fixations is false.
  std::vector<std::string> warnings;
};

/// One mesh. pred, gt: #F; fixations: #F or empty; areas: #F or empty. Throws InvalidInputError
/// (naming `name`) for mismatched sizes, non-finite or negative values (metrics.h).
MeshEvaluation evaluate_mesh(const std::string& name, const std::vector<float>& pred,
                             const std::vector<float>& gt, const std::vector<float>& fixations = {},
                             const std::vector<float>& areas = {},
                             const EvaluationOptions& options = {});

struct MetricMean {
  double value = 0;   ///< mean over `meshes` (fallback values of undefined ones included)
  int meshes = 0;     ///< meshes that entered the mean (NSS / AUC: only those with fixations)
  int undefined = 0;  ///< of them, how many had the metric undefined
};

struct MetricMeans {
  MetricMean cc, sim, kld, se, nss, auc_judd, auc_borji;
  /// The published SE: mean squared error over all faces of all meshes, i.e. the per-mesh SE
  /// weighted by face count (area-weighted variant: the per-mesh area-weighted SE weighted by
  /// face count, since areas of different meshes are in different units).
  double se_pooled = 0;
};

struct EvaluationSummary {
  std::string label;  ///< the run's row label in the Markdown table ("Texture", "Ours", ...)
  std::vector<MeshEvaluation> meshes;
  MetricMeans mean;                   ///< unweighted
  MetricMeans mean_area_weighted;     ///< over the meshes with areas (all of them or none)
  bool has_fixations = false;         ///< some mesh has a fixation map
  bool has_areas = false;             ///< every mesh has areas
  std::vector<std::string> warnings;  ///< every mesh's warnings, in mesh order
};

/// Means over the given per-mesh results (in the given order). Empty input: all zero. Throws
/// InvalidInputError if some meshes have areas and others do not.
EvaluationSummary summarize(std::vector<MeshEvaluation> meshes, const std::string& label = "");

/// JSON: {"label", "meshes": [{"name", "faces", "metrics": {...}, "area_weighted": {...}?,
/// "warnings": [...]}], "mean": {...}, "mean_area_weighted": {...}?, "warnings": [...]}.
/// A metrics object has "cc", "sim", "kld", "se" (and "nss", "auc_judd", "auc_borji" with
/// fixations), each {"value", "defined"}; a mean object has the same keys, each {"value",
/// "meshes", "undefined"}, plus "se_pooled".
nlohmann::json evaluation_json(const EvaluationSummary& summary);

/// The paper's table: | Method | CC↑ | SIM↑ | KLD↓ | SE↓ | (and NSS↑ | AUC-J↑ | AUC-B↑ when any
/// run has fixations; "-" for a run without), one row per run, SE = se_pooled, 4 decimals.
std::string markdown_table(const std::vector<EvaluationSummary>& runs, bool area_weighted = false);

/// A fixed-width text table: one row per mesh, then the mean (and pooled SE); area-weighted rows
/// below when areas were given. For a terminal.
std::string text_table(const EvaluationSummary& summary);

}  // namespace texsal
