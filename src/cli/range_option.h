// The `--range` option of the commands that colour per-face values (export, render).
#pragma once

#include <stdexcept>
#include <string>

#include "texsal/mesh/error.h"
#include "texsal/texture/heatmap.h"

namespace texsal::cli {

/// "" (minmax, or percentile for a feature), "minmax", "percentile" or "LO,HI". Throws
/// InvalidInputError naming the option otherwise.
inline HeatmapOptions parse_range(const std::string& range, bool is_feature) {
  HeatmapOptions opt;
  if (range.empty()) {
    opt.range = is_feature ? RangeMode::kPercentile : RangeMode::kMinMax;
  } else if (range == "minmax") {
    opt.range = RangeMode::kMinMax;
  } else if (range == "percentile") {
    opt.range = RangeMode::kPercentile;
  } else {
    const size_t comma = range.find(',');
    try {
      if (comma == std::string::npos) throw std::invalid_argument("no comma");
      opt.lo = std::stof(range.substr(0, comma));
      opt.hi = std::stof(range.substr(comma + 1));
    } catch (const std::exception&) {
      throw InvalidInputError("--range '" + range +
                              "': use minmax, percentile or LO,HI (e.g. 0,1)");
    }
    opt.range = RangeMode::kFixed;
  }
  return opt;
}

}  // namespace texsal::cli
