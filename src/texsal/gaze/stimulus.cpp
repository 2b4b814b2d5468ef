#include "texsal/gaze/stimulus.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"

namespace texsal {

namespace {

Eigen::Vector3d read_vec3(const nlohmann::json& j, const std::string& key,
                          const std::string& file) {
  if (!j.is_array() || j.size() != 3) {
    throw InvalidInputError(file + ": \"" + key +
                            "\" must be an array of 3 numbers, e.g. [0, 1.3, 0]");
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) {
      throw InvalidInputError(file + ": \"" + key + "\"[" + std::to_string(i) +
                              "] is not a number");
    }
    v[i] = j[i].get<double>();
  }
  if (!v.allFinite()) throw InvalidInputError(file + ": \"" + key + "\" is not finite");
  return v;
}

double read_number(const nlohmann::json& obj, const std::string& key, const std::string& file,
                   double fallback, bool required) {
  if (!obj.contains(key)) {
    if (required) {
      throw InvalidInputError(file + ": missing \"" + key +
                              "\"; see docs/formats.md for the stimulus keys");
    }
    return fallback;
  }
  if (!obj[key].is_number()) throw InvalidInputError(file + ": \"" + key + "\" must be a number");
  const double v = obj[key].get<double>();
  if (!std::isfinite(v)) throw InvalidInputError(file + ": \"" + key + "\" is not finite");
  return v;
}

}  // namespace

Stimulus read_stimulus(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(path + ": cannot open the stimulus file (check the path)");
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidInputError(path + ": not valid JSON (byte " + std::to_string(e.byte) +
                            "); the stimulus is a JSON object, see docs/formats.md");
  }
  if (!j.is_object()) throw InvalidInputError(path + ": the stimulus must be a JSON object");
  Stimulus s;
  s.source_path = path;
  if (!j.contains("mesh") || !j["mesh"].is_string() || j["mesh"].get<std::string>().empty()) {
    throw InvalidInputError(path + ": missing \"mesh\" (the mesh file, relative to this file)");
  }
  s.mesh = j["mesh"].get<std::string>();
  namespace fs = std::filesystem;
  fs::path mp(s.mesh);
  if (mp.is_relative()) mp = fs::path(path).parent_path() / mp;
  s.mesh_path = mp.lexically_normal().string();
  if (!fs::is_regular_file(mp)) {
    throw IOError(path + ": mesh \"" + s.mesh + "\" not found (looked at " + s.mesh_path +
                  "); the path is relative to the stimulus file's folder");
  }
  if (!j.contains("center"))
    throw InvalidInputError(path + ": missing \"center\" ([x, y, z] metres)");
  s.center = read_vec3(j["center"], "center", path);
  s.radius_m = read_number(j, "radius_m", path, 0, true);
  if (!(s.radius_m > 0)) throw InvalidInputError(path + ": \"radius_m\" must be > 0 (metres)");
  if (j.contains("rotation")) {
    const nlohmann::json& r = j["rotation"];
    if (!r.is_object()) throw InvalidInputError(path + ": \"rotation\" must be an object");
    if (r.contains("axis")) s.axis = read_vec3(r["axis"], "rotation.axis", path);
    if (!(s.axis.norm() > 0)) throw InvalidInputError(path + ": \"rotation.axis\" is zero");
    s.axis.normalize();
    s.deg_per_s = read_number(r, "deg_per_s", path, 0.0, false);
    s.start_deg = read_number(r, "start_deg", path, 0.0, false);
    s.start_time_s = read_number(r, "start_time_s", path, 0.0, false);
  } else {
    s.deg_per_s = 0.0;
  }
  return s;
}

void write_stimulus(const std::string& path, const Stimulus& s) {
  nlohmann::json j;
  j["mesh"] = s.mesh;
  j["center"] = {s.center.x(), s.center.y(), s.center.z()};
  j["radius_m"] = s.radius_m;
  j["rotation"] = {{"axis", {s.axis.x(), s.axis.y(), s.axis.z()}},
                   {"deg_per_s", s.deg_per_s},
                   {"start_deg", s.start_deg},
                   {"start_time_s", s.start_time_s}};
  write_file_atomic(path, j.dump(2) + "\n");
}

Pose pose_at(const Stimulus& s, double t) {
  const double pi = std::acos(-1.0);
  const double deg = s.start_deg + s.deg_per_s * (t - s.start_time_s);
  Pose p;
  p.rotation = Eigen::AngleAxisd(deg * pi / 180.0, s.axis).toRotationMatrix();
  p.center = s.center;
  p.scale = s.radius_m;
  return p;
}

}  // namespace texsal
