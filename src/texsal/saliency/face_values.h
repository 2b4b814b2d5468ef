// Per-face value files: one value per line, no header, exactly #F lines, in the mesh's face order
// (docs/design.md; the published dataset's SaliencyMap/<condition>/<name>.csv format).
#pragma once

#include <string>
#include <vector>

namespace texsal {

/// Reads a per-face CSV. A trailing empty line is allowed; blank lines elsewhere, several values on
/// a line (other than the first column of a comma-separated line), or non-finite values are errors
/// naming the file and line. If expected_count >= 0, a different line count throws
/// InvalidInputError
/// "<file>: 5000 values but the mesh has 5856 faces; the CSV must have one line per face in the
/// mesh's face order".
std::vector<float> read_face_values(const std::string& path, long expected_count = -1);

/// Writes "%.6f\n" per value (or `digits` decimals), atomically.
void write_face_values(const std::string& path, const std::vector<float>& values, int digits = 6);

}  // namespace texsal
