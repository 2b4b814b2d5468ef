// Reading back the fixations.csv that `texsal gaze` writes (docs/formats.md), for the commands
// that draw fixations on the surface (render --fixations, view --fixations).
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "texsal/mesh/error.h"
#include "texsal/render/viewer.h"

namespace texsal::cli {

/// The face, barycentric coordinates and duration of every fixation in `path` on the mesh (rows
/// with face -1, fixations that missed it, are left out), checked against `num_faces`. Throws
/// IOError when it cannot be read and InvalidInputError, naming the file and line, for a missing
/// column, a malformed number or a face the mesh does not have.
inline std::vector<render::ViewerOptions::Fixation> read_fixations_csv(const std::string& path,
                                                                       int32_t num_faces) {
  std::ifstream in(path);
  if (!in) throw IOError(path + ": cannot read the fixations file");
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    return cells;
  };
  std::string line;
  if (!std::getline(in, line))
    throw InvalidInputError(path + ": empty; expected the fixations.csv that texsal gaze writes");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> header = split(line);
  auto column = [&](const char* name) {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw InvalidInputError(path + ": line 1 has no '" + name +
                            "' column; expected the fixations.csv that texsal gaze writes "
                            "(participant,start_s,end_s,duration_s,face,b0,b1,b2,...)");
  };
  const size_t duration = column("duration_s"), face = column("face");
  const size_t bary[3] = {column("b0"), column("b1"), column("b2")};
  std::vector<render::ViewerOptions::Fixation> out;
  for (long number = 2; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    const std::string where = path + ": line " + std::to_string(number);
    render::ViewerOptions::Fixation f;
    try {
      if (cells.size() < header.size()) throw std::invalid_argument("short");
      size_t used = 0;
      f.face = std::stoi(cells[face], &used);
      f.duration_s = std::stof(cells[duration]);
      for (int c = 0; c < 3; ++c) f.barycentric[c] = std::stof(cells[bary[c]]);
    } catch (const std::exception&) {
      throw InvalidInputError(where + ": expected " + std::to_string(header.size()) +
                              " comma-separated fields with numbers in face, duration_s, b0-b2");
    }
    if (f.face == -1) continue;  // texsal gaze's mark for a fixation off the mesh
    if (f.face < 0 || f.face >= num_faces)
      throw InvalidInputError(where + ": face " + std::to_string(f.face) + " but the mesh has " +
                              std::to_string(num_faces) +
                              " faces; was this file made for another mesh?");
    out.push_back(f);
  }
  return out;
}

}  // namespace texsal::cli
