#include "texsal/saliency/face_values.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"

namespace texsal {

std::vector<float> read_face_values(const std::string& path, long expected_count) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  const std::string text(bytes.begin(), bytes.end());
  std::vector<float> values;
  size_t pos = 0;
  long line_no = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // Only the first comma-separated field is the value (np.savetxt with delimiter=',').
    const size_t comma = line.find(',');
    std::string field = comma == std::string::npos ? line : line.substr(0, comma);
    const size_t a = field.find_first_not_of(" \t"), b = field.find_last_not_of(" \t");
    if (a == std::string::npos) {
      if (pos >= text.size()) break;  // a trailing empty line
      throw InvalidInputError(
          path + ":" + std::to_string(line_no) +
          ": empty line; a per-face CSV has one number per line, no blank lines");
    }
    field = field.substr(a, b - a + 1);
    errno = 0;
    char* stop = nullptr;
    const double v = std::strtod(field.c_str(), &stop);
    if (stop == field.c_str() || *stop != '\0') {
      if (line_no == 1 && values.empty()) {
        throw InvalidInputError(path + ":1: '" + field.substr(0, 40) +
                                "' is not a number; per-face CSVs have no header line");
      }
      throw InvalidInputError(path + ":" + std::to_string(line_no) + ": '" + field.substr(0, 40) +
                              "' is not a number");
    }
    if (!std::isfinite(v)) {
      throw InvalidInputError(path + ":" + std::to_string(line_no) + ": non-finite value '" +
                              field + "'");
    }
    values.push_back(static_cast<float>(v));
  }
  if (expected_count >= 0 && static_cast<long>(values.size()) != expected_count) {
    throw InvalidInputError(
        path + ": " + std::to_string(values.size()) + " values but the mesh has " +
        std::to_string(expected_count) +
        " faces; the CSV must have one line per face, in the mesh's face order");
  }
  return values;
}

void write_face_values(const std::string& path, const std::vector<float>& values, int digits) {
  std::string text;
  text.reserve(values.size() * 10);
  char buf[64];
  for (float v : values) {
    const int n = std::snprintf(buf, sizeof buf, "%.*f\n", digits, static_cast<double>(v));
    text.append(buf, static_cast<size_t>(n));
  }
  write_file_atomic(path, text);
}

}  // namespace texsal
