// simplify(): input checks, the Hausdorff guard's probe and the run (the Simplifier, simplifier.h).
#include "texsal/simplify/simplify.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "texsal/mesh/error.h"
#include "texsal/simplify/simplifier.h"
#include "texsal/util/parallel.h"

namespace texsal {

using simplify_internal::Simplifier;

const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::kTargetReached:
      return "target reached";
    case StopReason::kNoValidCollapse:
      return "no valid collapse left";
    case StopReason::kNothingToDo:
      return "target not below the input face count";
  }
  return "?";
}

SimplifyResult simplify(const TexturedMesh& mesh, const SimplifyOptions& options) {
  const std::string where = mesh.source_path.empty() ? "mesh" : mesh.source_path;
  const int64_t nf = mesh.num_faces();
  if (nf == 0) {
    throw InvalidInputError(where + ": the mesh has no faces; nothing to simplify");
  }
  int64_t target = options.target_faces;
  if (target < 0) {
    if (!(options.target_ratio > 0.0 && options.target_ratio <= 1.0)) {
      throw InvalidInputError(where + ": ratio " + std::to_string(options.target_ratio) +
                              " is outside (0, 1]; pass the fraction of faces to keep, e.g. 0.1");
    }
    target = std::max<int64_t>(1, std::llround(options.target_ratio * static_cast<double>(nf)));
  }
  if (target <= 0) {
    throw InvalidInputError(where + ": a target of " + std::to_string(target) +
                            " faces is not positive; ask for at least 1 face");
  }
  if (target > nf) {
    throw InvalidInputError(where + ": a target of " + std::to_string(target) +
                            " faces is more than the mesh's " + std::to_string(nf) +
                            " faces; ask for fewer faces (or a ratio below 1)");
  }
  if (!options.saliency.empty()) {
    if (static_cast<int64_t>(options.saliency.size()) != nf) {
      throw InvalidInputError(where + ": the saliency has " +
                              std::to_string(options.saliency.size()) +
                              " values but the mesh has " + std::to_string(nf) +
                              " faces; give one value per face in the mesh's face order");
    }
    for (size_t f = 0; f < options.saliency.size(); ++f) {
      if (!std::isfinite(options.saliency[f])) {
        throw InvalidInputError(where + ": saliency of face " + std::to_string(f) +
                                " is not finite; give finite values");
      }
    }
  }
  if (!(options.strength >= 0.0) || !(options.uv_weight > 0.0) ||
      !(options.hausdorff_guard >= 0.0)) {
    throw InvalidInputError(where +
                            ": strength and hausdorff_guard must be >= 0 and uv_weight > 0");
  }
  if (options.parts < 1 || options.parts > 64) {
    throw InvalidInputError(where + ": " + std::to_string(options.parts) +
                            " parts is outside 1 to 64; pass 1 for one global order");
  }
  validate(mesh);
  SimplifyResult result;
  result.input_faces = nf;
  result.target_faces = target;
  double cap = std::numeric_limits<double>::infinity();
  if (!options.saliency.empty() && options.hausdorff_guard > 0.0) {
    // The guard's probe: the plain run to the same target; its largest collapse cost bounds the
    // unweighted cost of the weighted run's collapses (until nothing under the bound is left).
    SimplifyOptions plain = options;
    plain.saliency.clear();
    SimplifyResult probe;
    Simplifier p(mesh, plain, &probe);
    p.run(target);
    cap = options.hausdorff_guard * probe.max_cost;
    result.guard_cap = cap;
  }
  // The output's copy of the images (tens of MB for some assets, most of it fresh memory) needs
  // nothing from the run: with a second thread it is made beside it, and the run's parallel
  // steps take one thread fewer until it is done.
  std::vector<Image> images;
  const int threads = mesh.images.empty() ? 1 : resolve_threads(options.threads);
  std::atomic<bool> copying{threads > 1};
  parallel_invoke(
      threads,
      [&] {
        Simplifier s(mesh, options, &result, cap, &copying);
        s.run(target);
      },
      [&] {
        images = mesh.images;
        copying = false;
      });
  result.mesh.images = std::move(images);
  if (target >= nf) {
    result.stop_reason = StopReason::kNothingToDo;
    result.message = "the target of " + std::to_string(target) +
                     " faces is the input's face count: nothing to simplify";
  }
  return result;
}

}  // namespace texsal
