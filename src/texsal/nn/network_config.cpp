#include "texsal/nn/network_config.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "texsal/mesh/error.h"

namespace texsal::nn {

const std::vector<std::string>& model_names() {
  static const std::vector<std::string> names = {
      "texmeshnet", "pointnet", "pointnet2-ssg", "pointnet2-msg", "sal3d", "meshnet", "meshnet++"};
  return names;
}

int64_t NetworkConfig::point_channels() const {
  return point_features == "xyz" ? 3 : 6;
}

bool NetworkConfig::is_published() const {
  return model == "texmeshnet" && stage == "texture" && spatial && shape && structural &&
         aggregation && latent_code && bilinear && grid_expand && width == 1.0 && depth == 2 &&
         num_kernel == 64;
}

int64_t NetworkConfig::channels(int64_t published) const {
  return std::max<int64_t>(1, std::llround(static_cast<double>(published) * width));
}

void NetworkConfig::validate() const {
  const auto& names = model_names();
  if (std::find(names.begin(), names.end(), model) == names.end()) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InvalidInputError("unknown model '" + model + "': use one of " + list);
  }
  if (point_features != "normal" && point_features != "xyz") {
    throw InvalidInputError("point features '" + point_features + "': use normal or xyz");
  }
  if (stage != "texture" && stage != "color" && stage != "geometry") {
    throw InvalidInputError("stage '" + stage + "': use geometry, color or texture");
  }
  if (!shape && !structural) {
    throw InvalidInputError(
        "the network needs the shape or the structural features (the structural stream); keep "
        "at least one of them");
  }
  if (!(width > 0 && width <= 4)) {
    throw InvalidInputError("width multiplier " + std::to_string(width) + ": use (0, 4]");
  }
  if (depth < 1 || depth > 4) {
    throw InvalidInputError("depth " + std::to_string(depth) + ": use 1 to 4 mesh convolutions");
  }
  // Bounded above too: a checkpoint's texsal.json is untrusted, and a crafted count would ask for
  // gigabytes before the weights' shapes are compared (the published network has 64).
  if (num_kernel < 1 || num_kernel > 4096) {
    throw InvalidInputError("num_kernel " + std::to_string(num_kernel) + ": use 1 to 4096");
  }
}

std::string NetworkConfig::describe() const {
  if (model != "texmeshnet") {
    std::string out = model + ", " + stage;
    if (point_features != "normal") out += ", xyz only";
    if (width != 1.0) {
      char buf[32];
      std::snprintf(buf, sizeof buf, ", width %g", width);
      out += buf;
    }
    return out;
  }
  std::string out = stage, without;
  auto add = [&](bool on, const char* name) {
    if (!on) without += (without.empty() ? "" : ", ") + std::string(name);
  };
  add(spatial, "spatial");
  add(shape, "shape");
  add(structural, "structural");
  add(aggregation, "aggregation");
  if (stage == "texture") {
    add(latent_code, "latent code");
    add(grid_expand, "grid expand");
  }
  if (!without.empty()) out += " w/o " + without;
  if (stage == "texture" && !bilinear) out += ", nearest sampling";
  if (width != 1.0) {
    char buf[32];
    std::snprintf(buf, sizeof buf, ", width %g", width);
    out += buf;
  }
  if (depth != 2) out += ", depth " + std::to_string(depth);
  if (num_kernel != 64) out += ", " + std::to_string(num_kernel) + " kernels";
  return out;
}

std::string NetworkConfig::to_json() const {
  nlohmann::json j = {
      {"stage", stage},           {"spatial", spatial},         {"shape", shape},
      {"structural", structural}, {"aggregation", aggregation}, {"latent_code", latent_code},
      {"bilinear", bilinear},     {"grid_expand", grid_expand}, {"width", width},
      {"depth", depth},           {"num_kernel", num_kernel}};
  // Written only when not the default, so texmeshnet records read as before by older texsal.
  if (model != "texmeshnet") j["model"] = model;
  if (point_features != "normal") j["point_features"] = point_features;
  return j.dump();
}

NetworkConfig NetworkConfig::from_json(const std::string& text, const std::string& context) {
  NetworkConfig c;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (!j.is_object()) throw InvalidInputError(context + ": the network record is not an object");
    for (const auto& [key, value] : j.items()) {
      if (key == "model") {
        c.model = value.get<std::string>();
      } else if (key == "point_features") {
        c.point_features = value.get<std::string>();
      } else if (key == "stage") {
        c.stage = value.get<std::string>();
      } else if (key == "spatial") {
        c.spatial = value.get<bool>();
      } else if (key == "shape") {
        c.shape = value.get<bool>();
      } else if (key == "structural") {
        c.structural = value.get<bool>();
      } else if (key == "aggregation") {
        c.aggregation = value.get<bool>();
      } else if (key == "latent_code") {
        c.latent_code = value.get<bool>();
      } else if (key == "bilinear") {
        c.bilinear = value.get<bool>();
      } else if (key == "grid_expand") {
        c.grid_expand = value.get<bool>();
      } else if (key == "width") {
        c.width = value.get<double>();
      } else if (key == "depth") {
        c.depth = value.get<int>();
      } else if (key == "num_kernel") {
        c.num_kernel = value.get<int>();
      } else {
        throw InvalidInputError(context + ": unknown network setting '" + key + "'");
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(context + ": bad network record (" + e.what() + ")");
  }
  try {
    c.validate();
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(context + ": " + e.what());
  }
  return c;
}

}  // namespace texsal::nn
