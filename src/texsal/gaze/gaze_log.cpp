#include "texsal/gaze/gaze_log.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"

namespace texsal {

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::stringstream ss(line);
  while (std::getline(ss, field, ',')) out.push_back(trim(field));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

std::string where(const std::string& path, int64_t line) {
  return path + ":" + std::to_string(line);
}

// The field [a, b) as a number, the whole field or nothing (false). std::from_chars (correctly
// rounded, like strtod, but without locale and about 4x faster); what it does not take (a leading
// '+', hexadecimal) goes to strtod, so the accepted syntax is strtod's. [a, b) is followed by a
// separator or the terminating NUL of the buffer, where strtod stops.
bool parse_number(const char* a, const char* b, double& out) {
  if (a == b) return false;
  const std::from_chars_result r = std::from_chars(a, b, out);
  if (r.ec == std::errc() && r.ptr == b) return true;
  char* end = nullptr;
  out = std::strtod(a, &end);
  return end == b;
}

// The whole file (one read).
std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(path + ": cannot open the gaze log (check the path)");
  std::string text;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size > 0) {
    text.resize(static_cast<size_t>(size));
    in.read(text.data(), size);
    text.resize(static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw IOError(path + ": cannot read the gaze log");
  return text;
}

}  // namespace

int64_t GazeLog::num_valid() const {
  int64_t n = 0;
  for (const auto& s : samples) n += s.valid ? 1 : 0;
  return n;
}

const std::vector<std::string>& gaze_log_columns() {
  static const std::vector<std::string> kColumns = {
      "time_s",     "gaze_origin_x", "gaze_origin_y", "gaze_origin_z", "gaze_dir_x",
      "gaze_dir_y", "gaze_dir_z",    "head_pos_x",    "head_pos_y",    "head_pos_z",
      "head_dir_x", "head_dir_y",    "head_dir_z",    "valid"};
  return kColumns;
}

GazeLog read_gaze_log(const std::string& path) {
  const std::string text = read_all(path);
  GazeLog log;
  log.path = path;
  const auto& names = gaze_log_columns();
  // Lines as std::getline gives them: split at '\n', no empty last line.
  const char* pos = text.data();
  const char* const end_text = text.data() + text.size();
  auto next_line = [&](const char*& a, const char*& b) {
    if (pos >= end_text) return false;
    a = pos;
    const char* q = static_cast<const char*>(std::memchr(pos, '\n', end_text - pos));
    b = q ? q : end_text;
    pos = q ? q + 1 : end_text;
    return true;
  };
  const char* la = nullptr;
  const char* lb = nullptr;
  std::string line;
  if (next_line(la, lb)) line.assign(la, lb);
  if (la == nullptr || trim(line).empty()) {
    throw InvalidInputError(where(path, 1) +
                            ": empty or missing header row; a gaze log starts with the column "
                            "names (time_s, gaze_origin_x, ..., valid)");
  }
  if (line.size() >= 3 && static_cast<unsigned char>(line[0]) == 0xEF) line = line.substr(3);
  const std::vector<std::string> header = split_csv(line);
  std::vector<int> col(names.size(), -1);
  for (size_t c = 0; c < names.size(); ++c) {
    for (size_t h = 0; h < header.size(); ++h)
      if (header[h] == names[c]) col[c] = static_cast<int>(h);
    if (col[c] < 0) {
      throw InvalidInputError(where(path, 1) + ": missing column '" + names[c] +
                              "'; the header must name time_s, gaze_origin_{x,y,z}, "
                              "gaze_dir_{x,y,z}, head_pos_{x,y,z}, head_dir_{x,y,z}, valid "
                              "(extra columns are ignored)");
    }
  }
  size_t needed = 0;
  for (int c : col) needed = std::max(needed, static_cast<size_t>(c) + 1);
  log.samples.reserve(static_cast<size_t>(std::count(pos, end_text, '\n')) + 1);
  int64_t line_no = 1;
  double prev_time = 0;
  int64_t prev_line = 0;
  double values[14];
  // Data rows: fields located in place, no allocation per row or field.
  std::vector<std::pair<const char*, const char*>> fields;
  while (next_line(la, lb)) {
    ++line_no;
    {
      const char* c = la;
      while (c < lb && (*c == ' ' || *c == '\t' || *c == '\r')) ++c;
      if (c == lb) continue;
    }
    fields.clear();
    const char* p = la;
    for (;;) {
      const char* q = static_cast<const char*>(std::memchr(p, ',', lb - p));
      const char* e = q ? q : lb;
      const char* a = p;
      const char* b = e;
      while (a < b && (*a == ' ' || *a == '\t')) ++a;
      while (b > a && (b[-1] == ' ' || b[-1] == '\t' || b[-1] == '\r')) --b;
      fields.emplace_back(a, b);
      if (!q) break;
      p = q + 1;
    }
    if (fields.size() < needed) {
      throw InvalidInputError(where(path, line_no) + ": " + std::to_string(fields.size()) +
                              " fields but the header has " + std::to_string(header.size()) +
                              "; every row needs a value for every column");
    }
    for (size_t c = 0; c < names.size(); ++c) {
      const auto [a, b] = fields[col[c]];
      if (!parse_number(a, b, values[c])) {
        throw InvalidInputError(where(path, line_no) + ": column '" + names[c] + "' has '" +
                                std::string(a, b) + "', which is not a number");
      }
    }
    GazeSample smp;
    smp.line = line_no;
    smp.time_s = values[0];
    smp.gaze_origin = {values[1], values[2], values[3]};
    smp.gaze_dir = {values[4], values[5], values[6]};
    smp.head_pos = {values[7], values[8], values[9]};
    smp.head_dir = {values[10], values[11], values[12]};
    if (values[13] != 0.0 && values[13] != 1.0) {
      throw InvalidInputError(where(path, line_no) + ": valid is '" +
                              std::string(fields[col[13]].first, fields[col[13]].second) +
                              "'; use 1 for a valid sample and 0 for an invalid one");
    }
    smp.valid = values[13] == 1.0;
    if (!std::isfinite(smp.time_s)) {
      throw InvalidInputError(where(path, line_no) + ": time_s is not finite");
    }
    if (!log.samples.empty() && !(smp.time_s > prev_time)) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), ": time_s %.9g is not after %.9g on line %lld; ", smp.time_s,
                    prev_time, static_cast<long long>(prev_line));
      throw InvalidInputError(where(path, line_no) + buf +
                              (smp.time_s == prev_time ? "duplicate timestamp" : "unsorted log") +
                              ": timestamps must be strictly increasing (sort the rows by time_s "
                              "and drop duplicates)");
    }
    prev_time = smp.time_s;
    prev_line = line_no;
    if (smp.valid) {
      const double n = smp.gaze_dir.norm();
      if (!smp.gaze_origin.allFinite() || !smp.gaze_dir.allFinite() || !(n > 0)) {
        throw InvalidInputError(where(path, line_no) +
                                ": a valid sample has a non-finite or zero gaze origin/direction; "
                                "mark the sample valid=0 or fix the export");
      }
      smp.gaze_dir /= n;
    }
    log.samples.push_back(smp);
  }
  if (log.samples.empty()) {
    throw InvalidInputError(where(path, line_no) +
                            ": the log has a header but no samples; record at least one valid "
                            "sample per stimulus");
  }
  if (log.num_valid() == 0) {
    throw InvalidInputError(where(path, 2) + ": no valid samples in " +
                            std::to_string(log.samples.size()) +
                            " rows (every row has valid=0); check the eye tracker's calibration "
                            "or leave this log out");
  }
  return log;
}

void write_gaze_log(const std::string& path, const GazeLog& log) {
  AtomicFile file(path, true);
  std::ostream& out = file.stream();
  const auto& names = gaze_log_columns();
  for (size_t c = 0; c < names.size(); ++c) out << (c ? "," : "") << names[c];
  out << "\n";
  char buf[512];
  for (const GazeSample& s : log.samples) {
    std::snprintf(buf, sizeof(buf),
                  "%.6f,%.6f,%.6f,%.6f,%.7f,%.7f,%.7f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%d\n", s.time_s,
                  s.gaze_origin.x(), s.gaze_origin.y(), s.gaze_origin.z(), s.gaze_dir.x(),
                  s.gaze_dir.y(), s.gaze_dir.z(), s.head_pos.x(), s.head_pos.y(), s.head_pos.z(),
                  s.head_dir.x(), s.head_dir.y(), s.head_dir.z(), s.valid ? 1 : 0);
    out << buf;
  }
  file.commit();
}

}  // namespace texsal
