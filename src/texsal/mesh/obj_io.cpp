#include "texsal/mesh/obj_io.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cctype>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/image.h"

namespace texsal {

namespace {

namespace fs = std::filesystem;

// Written by save_obj for runs of faces without material; load_obj reads it back as kNone.
constexpr const char* kNoMaterialName = "texsal:no-material";
// mtllib lines are replaced by "mtllib <kMtllibToken><k>" before tinyobjloader sees them, so that
// our MaterialReader resolves line k's file names itself (tinyobjloader treats '\' as an escape
// and stops at the first file of a line that loads).
constexpr std::string_view kMtllibToken = "@texsal-mtllib-";
// tinyobjloader stores the corner count of a face in an unsigned char.
constexpr size_t kMaxCorners = 255;

void warn(const std::string& message) {
  std::cerr << "texsal: warning: " << message << '\n';
}

std::string at(const std::string& file, int64_t line) {
  return file + ":" + std::to_string(line) + ": ";
}

bool is_space(char c) {
  return c == ' ' || c == '\t';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (is_space(s.front()) || s.front() == '\r' || s.front() == '\n')) {
    s.remove_prefix(1);
  }
  while (!s.empty() && (is_space(s.back()) || s.back() == '\r' || s.back() == '\n')) {
    s.remove_suffix(1);
  }
  return s;
}

void split_tokens(std::string_view s, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_space(s[i])) ++i;
    const size_t b = i;
    while (i < s.size() && !is_space(s[i])) ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
}

/// The first whitespace-delimited token of s, and s after it.
std::string_view first_token(std::string_view s, std::string_view* rest) {
  size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  const size_t b = i;
  while (i < s.size() && !is_space(s[i])) ++i;
  if (rest) *rest = s.substr(i);
  return s.substr(b, i - b);
}

std::string quote(std::string_view s) {
  constexpr size_t kMax = 40;
  std::string q(s.substr(0, kMax));
  for (char& c : q) {
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) >= 127) c = '?';
  }
  return "'" + q + (s.size() > kMax ? "...'" : "'");
}

/// Parses a whole token as a number (leading '+' allowed). Overflow gives +-inf, underflow 0.
bool parse_number(std::string_view s, double* out) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-') s.remove_prefix(1);
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  const auto result = std::from_chars(b, e, *out);
  if (result.ec == std::errc::result_out_of_range && result.ptr == e) {
    *out = std::strtod(std::string(s).c_str(), nullptr);  // +-HUGE_VAL or a denormal/zero
    return true;
  }
  return result.ec == std::errc() && result.ptr == e;
}

bool finite_float(double x) {
  return std::isfinite(x) && std::fabs(x) <= FLT_MAX;
}

bool parse_index(std::string_view s, int64_t* out) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-') s.remove_prefix(1);
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  const auto result = std::from_chars(b, e, *out);
  return result.ec == std::errc() && result.ptr == e;
}

std::string to_lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string slashes(std::string s) {
  std::replace(s.begin(), s.end(), '\\', '/');
  return s;
}

/// Splits text into lines exactly as tinyobjloader's safeGetline does (\n, \r\n or \r), so that
/// line numbers agree. Calls f(line_number, line_without_terminator).
template <typename F>
void for_each_line(std::string_view text, F&& f) {
  int64_t line = 0;
  size_t i = 0;
  while (i < text.size()) {
    const size_t b = i;
    while (i < text.size() && text[i] != '\n' && text[i] != '\r') ++i;
    const std::string_view content = text.substr(b, i - b);
    if (i < text.size()) {
      if (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      ++i;
    }
    f(++line, content);
  }
}

// ------------------------------------------------------------------------------------------
// Pre-scan of the OBJ text: validates everything tinyobjloader accepts silently, with line
// numbers, and produces the text handed to tinyobjloader (same line count).

struct UsemtlStatement {
  int64_t line = 0;
  std::string name;
};

struct MtllibStatement {
  int64_t line = 0;
  std::vector<std::string> files;  ///< '\' already turned into '/'
};

struct IndexCheck {  // a positive index beyond the count so far: checked against the final count
  int64_t line;
  int64_t index;
  char kind;  // 'v', 't' (vt), 'n' (vn)
};

struct ObjScan {
  std::string text;  ///< cleaned text for tinyobjloader
  int64_t num_lines = 0;
  int64_t num_v = 0, num_vt = 0, num_vn = 0, num_colored_v = 0;
  std::vector<int64_t> face_lines;   ///< line of each polygon, file order
  std::vector<int32_t> face_usemtl;  ///< per polygon: index into usemtls, or -1
  std::vector<UsemtlStatement> usemtls;
  std::vector<MtllibStatement> mtllibs;
  int64_t num_unknown = 0, first_unknown_line = 0;
  std::string first_unknown;
  int64_t num_ignored = 0;  ///< l, p and free-form statements
  int64_t first_bad_vn_line = 0;
};

const std::set<std::string_view>& ignored_keywords() {
  static const std::set<std::string_view> k = {
      "vn",   "vp",     "vw",     "l",    "p",          "g",         "o",        "s",     "t",
      "mg",   "maplib", "usemap", "lod",  "shadow_obj", "trace_obj", "ctech",    "stech", "cstype",
      "deg",  "bmat",   "step",   "curv", "curv2",      "surf",      "parm",     "trim",  "hole",
      "scrv", "sp",     "end",    "con",  "bevel",      "c_interp",  "d_interp", "call",  "csh"};
  return k;
}

const std::set<std::string_view>& geometry_free_keywords() {  // statements that carry no faces
  static const std::set<std::string_view> k = {"l",    "p",    "curv", "curv2", "surf",
                                               "parm", "trim", "hole", "scrv",  "sp"};
  return k;
}

/// Checks one corner index (1-based or negative) of kind `kind` against `count_so_far`.
void check_index(const std::string& path, int64_t line, int64_t idx, int64_t count_so_far,
                 char kind, std::vector<IndexCheck>& forward, std::string_view field) {
  const char* what = kind == 'v' ? "vertex" : kind == 't' ? "texture coordinate" : "normal";
  if (idx == 0) {
    throw InvalidInputError(at(path, line) + "face corner " + quote(field) + " has " + what +
                            " index 0, but OBJ indices start at 1; fix or re-export the file");
  }
  if (idx < 0) {
    if (count_so_far + idx < 0) {
      throw InvalidInputError(at(path, line) + "face corner " + quote(field) + " has relative " +
                              what + " index " + std::to_string(idx) + " but only " +
                              std::to_string(count_so_far) +
                              " are defined before it; the file is corrupt or its indices are "
                              "wrong");
    }
    return;
  }
  if (idx > count_so_far) forward.push_back({line, idx, kind});
}

/// Throws InvalidInputError if bytes hold a NUL: binary data, not OBJ text.
void reject_binary(const std::string& path, const std::vector<uint8_t>& bytes) {
  if (const void* nul = bytes.empty() ? nullptr : std::memchr(bytes.data(), 0, bytes.size())) {
    const size_t offset = static_cast<const uint8_t*>(nul) - bytes.data();
    throw InvalidInputError(path + ": binary data (a NUL byte at offset " + std::to_string(offset) +
                            "): this is not a text Wavefront OBJ file; check the file, or "
                            "convert it to OBJ (or glTF/GLB with the right extension)");
  }
}

/// scan_obj's state: feed every line in order to scan_line, then take the result with finish().
/// Each scan_* method validates one statement kind and throws "<file>:<line>: ..." errors.
class ObjScanner {
 public:
  ObjScanner(const std::string& path, size_t text_size) : path_(path) {
    scan_.text.reserve(text_size + 16);
  }

  /// Validates and counts one line, and appends its cleaned form to the text for tinyobjloader.
  void scan_line(int64_t line, std::string_view raw);
  /// Checks forward indices against the final counts and that there are faces; returns the scan.
  ObjScan finish();

 private:
  /// "v x y z [w | r g b]": 3, 4 or 6 finite numbers.
  void scan_vertex(int64_t line, std::string_view rest);
  /// "vt u [v [w]]": 1 to 3 finite numbers.
  void scan_texcoord(int64_t line, std::string_view rest);
  /// "f c1 c2 c3 ...": 3 to kMaxCorners corners; records the face's line and usemtl.
  void scan_face(int64_t line, std::string_view rest);
  /// One corner v | v/vt | v//vn | v/vt/vn: integer indices, in range so far (or queued).
  void scan_corner(int64_t line, std::string_view tok);
  /// "mtllib file...": records the files and returns the line tinyobjloader gets instead.
  std::string scan_mtllib(int64_t line, std::string_view rest);

  const std::string& path_;
  ObjScan scan_;
  std::vector<IndexCheck> forward_;
  std::vector<std::string_view> tokens_;
  std::vector<std::string_view> fields_;
  int32_t current_usemtl_ = -1;
};

void ObjScanner::scan_line(int64_t line, std::string_view raw) {
  scan_.num_lines = line;
  std::string_view rest;
  const std::string_view keyword = first_token(raw, &rest);
  std::string_view emitted = raw;
  std::string replaced;
  const bool is_geometry = keyword == "v" || keyword == "vt" || keyword == "vn" || keyword == "f";
  if (is_geometry) {
    // Inline comments: tinyobjloader would read "#" as a (zero) index or number.
    const size_t hash = raw.find('#');
    if (hash != std::string_view::npos) {
      emitted = raw.substr(0, hash);
      rest = rest.substr(0, rest.find('#'));
    }
  }
  if (keyword.empty() || keyword[0] == '#') {
    // blank or comment
  } else if (keyword == "v") {
    scan_vertex(line, rest);
  } else if (keyword == "vt") {
    scan_texcoord(line, rest);
  } else if (keyword == "vn") {
    ++scan_.num_vn;  // normals are not used: values are not checked
  } else if (keyword == "f") {
    scan_face(line, rest);
  } else if (keyword == "usemtl") {
    UsemtlStatement u;
    u.line = line;
    u.name = std::string(first_token(rest, nullptr));
    scan_.usemtls.push_back(std::move(u));
    current_usemtl_ = static_cast<int32_t>(scan_.usemtls.size()) - 1;
  } else if (keyword == "mtllib") {
    replaced = scan_mtllib(line, rest);
    emitted = replaced;
  } else if (ignored_keywords().count(keyword)) {
    if (geometry_free_keywords().count(keyword)) ++scan_.num_ignored;
  } else {
    if (scan_.num_unknown++ == 0) {
      scan_.first_unknown_line = line;
      scan_.first_unknown = std::string(trim(raw));
    }
  }
  scan_.text.append(emitted.data(), emitted.size());
  scan_.text.push_back('\n');
}

void ObjScanner::scan_vertex(int64_t line, std::string_view rest) {
  split_tokens(rest, tokens_);
  const size_t n = tokens_.size();
  if (n != 3 && n != 4 && n != 6) {
    throw InvalidInputError(at(path_, line) + "vertex has " + std::to_string(n) +
                            " numbers; expected 'v x y z', 'v x y z w' or 'v x y z r g b'" +
                            (n < 3 ? " (the file may be truncated)" : "") +
                            "; fix or re-export the file");
  }
  for (size_t k = 0; k < n; ++k) {
    double x = 0;
    if (!parse_number(tokens_[k], &x)) {
      throw InvalidInputError(at(path_, line) + quote(tokens_[k]) +
                              " is not a number in this vertex; fix or re-export the file");
    }
    if (!finite_float(x)) {
      throw InvalidInputError(at(path_, line) + "vertex " + std::to_string(scan_.num_v + 1) +
                              " has a non-finite value " + quote(tokens_[k]) +
                              " (nan, inf or beyond float range); fix or remove it");
    }
  }
  ++scan_.num_v;
  if (n == 6) ++scan_.num_colored_v;
}

void ObjScanner::scan_texcoord(int64_t line, std::string_view rest) {
  split_tokens(rest, tokens_);
  if (tokens_.empty() || tokens_.size() > 3) {
    throw InvalidInputError(at(path_, line) + "texture coordinate has " +
                            std::to_string(tokens_.size()) + " numbers; expected 'vt u [v [w]]'" +
                            (tokens_.empty() ? " (the file may be truncated)" : "") +
                            "; fix or re-export the file");
  }
  for (const std::string_view tok : tokens_) {
    double x = 0;
    if (!parse_number(tok, &x)) {
      throw InvalidInputError(at(path_, line) + quote(tok) +
                              " is not a number in this texture coordinate; fix or "
                              "re-export the file");
    }
    if (!finite_float(x)) {
      throw InvalidInputError(at(path_, line) + "texture coordinate " +
                              std::to_string(scan_.num_vt + 1) + " has a non-finite value " +
                              quote(tok) + "; fix or remove it");
    }
  }
  ++scan_.num_vt;
}

void ObjScanner::scan_face(int64_t line, std::string_view rest) {
  split_tokens(rest, tokens_);
  if (tokens_.size() < 3) {
    throw InvalidInputError(at(path_, line) + "face has " + std::to_string(tokens_.size()) +
                            " corners but a face needs at least 3 (the file may be "
                            "truncated); fix or remove the face");
  }
  if (tokens_.size() > kMaxCorners) {
    throw InvalidInputError(at(path_, line) + "polygon with " + std::to_string(tokens_.size()) +
                            " corners; at most " + std::to_string(kMaxCorners) +
                            " are supported: triangulate it in a modelling tool");
  }
  for (const std::string_view tok : tokens_) scan_corner(line, tok);
  scan_.face_lines.push_back(line);
  scan_.face_usemtl.push_back(current_usemtl_);
}

void ObjScanner::scan_corner(int64_t line, std::string_view tok) {
  // v | v/vt | v//vn | v/vt/vn
  fields_.clear();
  size_t b = 0;
  for (size_t i = 0; i <= tok.size(); ++i) {
    if (i == tok.size() || tok[i] == '/') {
      fields_.push_back(tok.substr(b, i - b));
      b = i + 1;
    }
  }
  const bool shape_ok = fields_.size() <= 3 && !fields_[0].empty() &&
                        !(fields_.size() == 2 && fields_[1].empty()) &&
                        !(fields_.size() == 3 && fields_[2].empty());
  int64_t idx[3] = {0, 0, 0};
  bool ok = shape_ok;
  for (size_t k = 0; ok && k < fields_.size(); ++k) {
    if (k == 1 && fields_[1].empty()) continue;  // v//vn
    ok = parse_index(fields_[k], &idx[k]);
  }
  if (!ok) {
    throw InvalidInputError(at(path_, line) + "bad face corner " + quote(tok) +
                            "; expected v, v/vt, v//vn or v/vt/vn with integer indices "
                            "(the file may be truncated or corrupt)");
  }
  check_index(path_, line, idx[0], scan_.num_v, 'v', forward_, tok);
  if (fields_.size() >= 2 && !fields_[1].empty()) {
    check_index(path_, line, idx[1], scan_.num_vt, 't', forward_, tok);
  }
  if (fields_.size() == 3) {
    // Normals are unused: a bad normal index only warns, but 0 is a parse error.
    if (idx[2] == 0) {
      check_index(path_, line, 0, scan_.num_vn, 'n', forward_, tok);
    } else if (idx[2] < 0) {
      if (scan_.num_vn + idx[2] < 0 && scan_.first_bad_vn_line == 0) {
        scan_.first_bad_vn_line = line;
      }
    } else if (idx[2] > scan_.num_vn) {
      forward_.push_back({line, idx[2], 'n'});
    }
  }
}

std::string ObjScanner::scan_mtllib(int64_t line, std::string_view rest) {
  MtllibStatement m;
  m.line = line;
  const std::string whole = slashes(std::string(trim(rest)));
  split_tokens(whole, tokens_);
  // A name with spaces is one file if a file of that name exists; otherwise split at spaces.
  if (tokens_.size() > 1 && !whole.empty()) {
    std::error_code ec;
    const fs::path obj_dir = fs::path(path_).parent_path();
    if (fs::is_regular_file(obj_dir / whole, ec) || fs::is_regular_file(whole, ec)) {
      m.files.push_back(whole);
    }
  }
  if (m.files.empty()) {
    for (const std::string_view tok : tokens_) m.files.emplace_back(tok);
  }
  if (m.files.empty()) {
    warn(at(path_, line) + "mtllib without a file name, ignored");
    return "#";
  }
  std::string replaced =
      "mtllib " + std::string(kMtllibToken) + std::to_string(scan_.mtllibs.size());
  scan_.mtllibs.push_back(std::move(m));
  return replaced;
}

ObjScan ObjScanner::finish() {
  for (const IndexCheck& c : forward_) {
    const int64_t count = c.kind == 'v' ? scan_.num_v : c.kind == 't' ? scan_.num_vt : scan_.num_vn;
    if (c.index <= count) continue;
    if (c.kind == 'n') {
      if (scan_.first_bad_vn_line == 0) scan_.first_bad_vn_line = c.line;
      continue;
    }
    const char* what = c.kind == 'v' ? "vertex" : "texture coordinate";
    throw InvalidInputError(at(path_, c.line) + "face references " + what + " " +
                            std::to_string(c.index) + " but the file has only " +
                            std::to_string(count) + (c.kind == 'v' ? " vertices" : "") +
                            "; the file is truncated or its indices are wrong");
  }
  if (scan_.face_lines.empty()) {
    std::string why = path_ + ": no faces found (" + std::to_string(scan_.num_lines) + " lines, " +
                      std::to_string(scan_.num_v) + " vertices)";
    if (scan_.num_unknown > 0) {
      why += "; line " + std::to_string(scan_.first_unknown_line) + " " +
             quote(scan_.first_unknown) + " is not an OBJ statement: this is not an OBJ file";
    } else {
      why += ": the file is empty, truncated or holds only points/lines";
    }
    throw InvalidInputError(why + "; export the mesh with faces as Wavefront OBJ");
  }
  return std::move(scan_);
}

/// Validates the OBJ text (see load_obj's errors) and returns its counts, statements and the
/// cleaned text for tinyobjloader (same line count). O(file size).
ObjScan scan_obj(const std::string& path, const std::vector<uint8_t>& bytes) {
  reject_binary(path, bytes);
  std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 BOM
  ObjScanner scanner(path, text.size());
  for_each_line(text, [&](int64_t line, std::string_view raw) { scanner.scan_line(line, raw); });
  return scanner.finish();
}

// ------------------------------------------------------------------------------------------
// MTL: tinyobjloader parses Kd, d, Tr; we parse map_Kd ourselves (tinyobjloader's -o/-s read
// exactly three numbers and swallow whatever follows, e.g. the file name) and keep line numbers.

struct MtlRecord {
  std::string name;
  int64_t line = 0;  ///< newmtl line
  bool has_kd = false;
  int64_t map_line = 0;  ///< 0 if no map_Kd
  std::string map_file;  ///< '\' turned into '/'
  UvTransform transform;
  bool clamp = false;
};

struct MtlSource {
  std::string path;
  size_t first = 0;  ///< range in tinyobjloader's material vector
  std::vector<MtlRecord> records;
};

bool is_on_off(std::string_view s) {
  return s == "on" || s == "off";
}

/// Parses "map_Kd [options] file" (the part after map_Kd).
void parse_map_kd(const std::string& mtl, int64_t line, std::string_view rest, MtlRecord& r) {
  std::string_view s = trim(rest);
  r.map_line = line;
  r.map_file.clear();
  r.transform = UvTransform{};
  r.clamp = false;
  while (!s.empty()) {
    std::string_view after;
    const std::string_view opt = first_token(s, &after);
    if (opt.size() < 2 || opt[0] != '-') break;
    auto numbers = [&](size_t max_count, std::vector<double>& out) {
      out.clear();
      while (out.size() < max_count) {
        std::string_view next_rest;
        const std::string_view tok = first_token(after, &next_rest);
        double x = 0;
        if (tok.empty() || !parse_number(tok, &x)) break;
        out.push_back(x);
        after = next_rest;
      }
    };
    std::vector<double> vals;
    if (opt == "-blendu" || opt == "-blendv" || opt == "-cc" || opt == "-clamp") {
      std::string_view next_rest;
      const std::string_view tok = first_token(after, &next_rest);
      bool on = true;
      if (is_on_off(tok)) {
        on = tok == "on";
        after = next_rest;
      }
      if (opt == "-clamp") r.clamp = on;
    } else if (opt == "-o" || opt == "-s" || opt == "-t") {
      numbers(3, vals);
      if (vals.empty()) {
        warn(at(mtl, line) + "map_Kd option " + std::string(opt) + " without numbers, ignored");
      }
      const float dflt = opt == "-s" ? 1.f : 0.f;
      const float u = vals.size() > 0 ? static_cast<float>(vals[0]) : dflt;
      const float v = vals.size() > 1 ? static_cast<float>(vals[1]) : dflt;
      if (opt == "-o") r.transform.offset = {u, v};
      if (opt == "-s") r.transform.scale = {u, v};
    } else if (opt == "-mm") {
      numbers(2, vals);
    } else if (opt == "-bm" || opt == "-boost" || opt == "-texres") {
      numbers(1, vals);
    } else if (opt == "-imfchan" || opt == "-type" || opt == "-colorspace") {
      first_token(after, &after);
    } else {
      break;  // not an option: a file name that starts with '-'
    }
    s = trim(after);
  }
  r.map_file = slashes(std::string(s));
  if (r.map_file.empty()) warn(at(mtl, line) + "map_Kd without a file name, ignored");
}

/// Scans MTL text into records in the order tinyobjloader's LoadMtl pushes materials.
std::vector<MtlRecord> scan_mtl(const std::string& mtl, std::string_view text) {
  std::vector<MtlRecord> records;
  MtlRecord current;
  for_each_line(text, [&](int64_t line, std::string_view raw) {
    std::string_view s = raw;
    while (!s.empty() && (is_space(s.back()) || s.back() == '\r')) s.remove_suffix(1);
    while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
    if (s.empty() || s[0] == '#') return;
    std::string_view rest;
    const std::string_view keyword = first_token(s, &rest);
    if (keyword == "newmtl" && s.size() > 6) {
      if (!current.name.empty()) records.push_back(std::move(current));
      current = MtlRecord{};
      current.name = std::string(s.substr(7));  // as tinyobjloader: the rest after one space
      current.line = line;
    } else if (keyword == "Kd") {
      current.has_kd = true;
    } else if (to_lower(std::string(keyword)) == "map_kd") {  // tinyobjloader: map_Kd only
      parse_map_kd(mtl, line, rest, current);
    }
  });
  records.push_back(std::move(current));  // tinyobjloader always pushes the last one
  return records;
}

/// Resolves the file names of our rewritten mtllib lines relative to the OBJ's folder.
class MtlReader : public tinyobj::MaterialReader {
 public:
  MtlReader(std::string obj_path, const ObjScan& scan)
      : obj_path_(std::move(obj_path)), obj_dir_(fs::path(obj_path_).parent_path()), scan_(scan) {}

  bool operator()(const std::string& mat_id, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* mat_map, std::string* /*warn*/,
                  std::string* /*err*/) override {
    try {
      if (mat_id.compare(0, kMtllibToken.size(), kMtllibToken) != 0) return false;
      const size_t k = std::stoul(mat_id.substr(kMtllibToken.size()));
      if (k >= scan_.mtllibs.size()) return false;
      const MtllibStatement& stmt = scan_.mtllibs[k];
      bool any = false;
      for (const std::string& file : stmt.files) {
        const fs::path p = fs::path(file).is_absolute() ? fs::path(file) : obj_dir_ / file;
        std::error_code ec;
        if (!fs::is_regular_file(p, ec)) {
          missing.push_back({stmt.line, p.string()});
          continue;
        }
        const std::string key = fs::weakly_canonical(p, ec).string();
        if (!loaded_.insert(key).second) {
          any = true;
          continue;
        }
        load_one(p.string(), materials, mat_map);
        any = true;
      }
      return any;
    } catch (...) {
      if (!error) error = std::current_exception();
      return false;
    }
  }

  struct Missing {
    int64_t line;
    std::string path;
  };
  std::vector<Missing> missing;
  std::vector<MtlSource> sources;
  std::exception_ptr error;

 private:
  void load_one(const std::string& mtl_path, std::vector<tinyobj::material_t>* materials,
                std::map<std::string, int>* mat_map) {
    const std::vector<uint8_t> bytes = read_file_bytes(mtl_path);
    if (!bytes.empty() && std::memchr(bytes.data(), 0, bytes.size())) {
      throw InvalidInputError(mtl_path +
                              ": binary data, not a text MTL file; fix the mtllib "
                              "line of " +
                              obj_path_ + " or re-export the materials");
    }
    std::string text(bytes.begin(), bytes.end());
    if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
    MtlSource src;
    src.path = mtl_path;
    src.first = materials->size();
    src.records = scan_mtl(mtl_path, text);
    std::istringstream in(text);
    std::string w, e;
    tinyobj::LoadMtl(mat_map, materials, &in, &w, &e);
    std::istringstream lines(w + "\n" + e);
    for (std::string l; std::getline(lines, l);) {
      if (!trim(l).empty()) warn(mtl_path + ": " + std::string(trim(l)));
    }
    if (src.records.size() != materials->size() - src.first) {
      // Should not happen; fall back to tinyobjloader's view of the file.
      warn(mtl_path + ": material list differs from tinyobjloader's; using its map_Kd values");
      src.records.clear();
      for (size_t i = src.first; i < materials->size(); ++i) {
        MtlRecord r;
        r.name = (*materials)[i].name;
        r.has_kd = true;
        r.map_file = slashes((*materials)[i].diffuse_texname);
        r.map_line = r.map_file.empty() ? 0 : 1;
        src.records.push_back(r);
      }
    }
    sources.push_back(std::move(src));
  }

  std::string obj_path_;
  fs::path obj_dir_;
  const ObjScan& scan_;
  std::set<std::string> loaded_;
};

bool replaced_by_our_checks(const std::string& line) {
  return line.rfind("material [ '", 0) == 0 || line.rfind("Material file [", 0) == 0 ||
         line.rfind("Failed to load material file", 0) == 0 || line == ".";
}

void print_tinyobj_warnings(const std::string& path, const std::string& text) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    const std::string t(trim(l));
    if (!t.empty() && !replaced_by_our_checks(t)) warn(path + ": " + t);
  }
}

/// What tinyobjloader read from the scan's cleaned text.
struct TinyObjData {
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
};

/// Runs tinyobjloader on scan.text (no triangulation, no default vertex colours), MTL files read
/// through `reader`; rethrows the reader's error, throws InvalidInputError on a parse error and
/// prints tinyobjloader's warnings.
TinyObjData run_tinyobj(const std::string& path, const ObjScan& scan, MtlReader& reader) {
  TinyObjData tiny;
  std::string twarn, terr;
  bool ok = false;
  {
    std::istringstream in(scan.text);
    ok = tinyobj::LoadObj(&tiny.attrib, &tiny.shapes, &tiny.materials, &twarn, &terr, &in, &reader,
                          /*triangulate=*/false, /*default_vcols_fallback=*/false);
  }
  if (reader.error) std::rethrow_exception(reader.error);
  if (!ok || !trim(terr).empty()) {
    std::string first(trim(terr));
    first = first.substr(0, first.find('\n'));
    throw InvalidInputError(path + ": tinyobjloader: " + (first.empty() ? "parse failed" : first) +
                            "; fix or re-export the file");
  }
  print_tinyobj_warnings(path, twarn);
  return tiny;
}

/// Prints the scan's warnings: unknown statements, ignored statements, bad normal indices.
void warn_scan_findings(const std::string& path, const ObjScan& scan) {
  if (scan.num_unknown > 0) {
    warn(path + ": " + std::to_string(scan.num_unknown) +
         " line(s) with unknown statements ignored, the first at line " +
         std::to_string(scan.first_unknown_line) + ": " + quote(scan.first_unknown));
  }
  if (scan.num_ignored > 0) {
    warn(path + ": " + std::to_string(scan.num_ignored) +
         " line, point or free-form statement(s) ignored (texsal reads faces only)");
  }
  if (scan.first_bad_vn_line > 0) {
    warn(at(path, scan.first_bad_vn_line) +
         "normal index out of range (normals are not used, so this is ignored)");
  }
}

/// Returns the polygon count, after checking that tinyobjloader's counts agree with the scan's
/// (or the face order and line numbers would be wrong).
size_t checked_polygon_count(const std::string& path, const ObjScan& scan,
                             const TinyObjData& tiny) {
  size_t num_polys = 0;
  for (const auto& s : tiny.shapes) num_polys += s.mesh.num_face_vertices.size();
  const tinyobj::attrib_t& attrib = tiny.attrib;
  if (attrib.vertices.size() != 3 * static_cast<size_t>(scan.num_v) ||
      attrib.texcoords.size() != 2 * static_cast<size_t>(scan.num_vt) ||
      num_polys != scan.face_lines.size()) {
    throw InvalidInputError(
        path + ": tinyobjloader read " + std::to_string(attrib.vertices.size() / 3) +
        " vertices and " + std::to_string(num_polys) + " faces where the file has " +
        std::to_string(scan.num_v) + " and " + std::to_string(scan.face_lines.size()) +
        "; the file uses syntax texsal cannot read reliably");
  }
  return num_polys;
}

/// Copies positions, uvs and (only if every vertex has one, clamped to [0, 1]) colours.
void copy_vertices(const std::string& path, const ObjScan& scan, const tinyobj::attrib_t& attrib,
                   TexturedMesh& mesh) {
  mesh.positions.assign(attrib.vertices.begin(), attrib.vertices.end());
  mesh.uvs.assign(attrib.texcoords.begin(), attrib.texcoords.end());
  if (scan.num_colored_v == scan.num_v && attrib.colors.size() == attrib.vertices.size()) {
    mesh.colors.assign(attrib.colors.begin(), attrib.colors.end());
    int64_t clamped = 0;
    for (float& c : mesh.colors) {
      if (c < 0.f || c > 1.f) {
        ++clamped;
        c = std::clamp(c, 0.f, 1.f);
      }
    }
    if (clamped > 0) {
      warn(path + ": " + std::to_string(clamped) +
           " vertex colour value(s) outside [0, 1] clamped");
    }
  } else if (scan.num_colored_v > 0) {
    warn(path + ": only " + std::to_string(scan.num_colored_v) + " of " +
         std::to_string(scan.num_v) + " vertices have colours; vertex colours ignored");
  }
}

/// Where a material of mesh.materials came from: its MTL file and record.
struct MaterialOrigin {
  const MtlSource* src;
  const MtlRecord* rec;
};

/// Appends every named material of every loaded MTL, in file order, to mesh.materials; returns
/// the origin of each (parallel to mesh.materials).
std::vector<MaterialOrigin> collect_materials(const MtlReader& reader,
                                              const std::vector<tinyobj::material_t>& tmaterials,
                                              TexturedMesh& mesh) {
  std::vector<MaterialOrigin> origins;
  for (const MtlSource& src : reader.sources) {
    for (size_t k = 0; k < src.records.size(); ++k) {
      const size_t ti = src.first + k;
      if (ti >= tmaterials.size() || tmaterials[ti].name.empty()) continue;
      const tinyobj::material_t& tm = tmaterials[ti];
      const MtlRecord& rec = src.records[k];
      Material m;
      m.name = tm.name;
      if (rec.has_kd) {
        m.base_color = {tm.diffuse[0], tm.diffuse[1], tm.diffuse[2], 1.f};
      }
      m.base_color[3] = std::isfinite(tm.dissolve) ? std::clamp(tm.dissolve, 0.f, 1.f) : 1.f;
      m.uv_transform = rec.transform;
      if (rec.clamp) m.wrap_u = m.wrap_v = WrapMode::kClampToEdge;
      mesh.materials.push_back(std::move(m));
      origins.push_back({&src, &rec});
    }
  }
  return origins;
}

/// Per usemtl statement: the material it names (first definition wins, as tinyobjloader), or
/// kNone with one warning per unknown name.
std::vector<int32_t> usemtl_materials(const std::string& path, const ObjScan& scan,
                                      const MtlReader& reader,
                                      const std::vector<Material>& materials) {
  std::unordered_map<std::string, int32_t> by_name;
  for (size_t i = 0; i < materials.size(); ++i) {
    by_name.emplace(materials[i].name, static_cast<int32_t>(i));
  }
  std::vector<int32_t> usemtl_material(scan.usemtls.size(), kNone);
  std::set<std::string> reported;
  const bool any_mtl_loaded = !reader.sources.empty();
  for (size_t u = 0; u < scan.usemtls.size(); ++u) {
    const UsemtlStatement& stmt = scan.usemtls[u];
    const auto it = by_name.find(stmt.name);
    if (it != by_name.end()) {
      usemtl_material[u] = it->second;
      continue;
    }
    if (stmt.name == kNoMaterialName || !reported.insert(stmt.name).second) continue;
    if (scan.mtllibs.empty()) {
      if (reported.size() == 1) {
        warn(at(path, stmt.line) + "usemtl without any mtllib; faces get no material");
      }
    } else if (any_mtl_loaded) {
      warn(at(path, stmt.line) + "usemtl " + quote(stmt.name) +
           " names a material that no MTL file defines; its faces get no material");
    }
  }
  return usemtl_material;
}

/// Fan-triangulates each polygon in file order into mesh.faces, face_uvs (only if any corner has
/// a vt) and face_materials.
void triangulate_faces(const std::string& path, const ObjScan& scan,
                       const std::vector<tinyobj::shape_t>& shapes,
                       const std::vector<int32_t>& usemtl_material, size_t num_polys,
                       TexturedMesh& mesh) {
  mesh.faces.reserve(3 * num_polys);
  bool any_uv = false;
  std::vector<int32_t> face_uvs;
  face_uvs.reserve(3 * num_polys);
  const int32_t nv = static_cast<int32_t>(scan.num_v);
  const int32_t nt = static_cast<int32_t>(scan.num_vt);
  size_t poly = 0;
  for (const auto& s : shapes) {
    size_t offset = 0;
    for (size_t f = 0; f < s.mesh.num_face_vertices.size(); ++f, ++poly) {
      const size_t n = s.mesh.num_face_vertices[f];
      const int32_t material =
          scan.face_usemtl[poly] < 0 ? kNone : usemtl_material[scan.face_usemtl[poly]];
      for (size_t i = 0; i < n; ++i) {  // defensive: the scan already checked the ranges
        const tinyobj::index_t& c = s.mesh.indices[offset + i];
        if (c.vertex_index < 0 || c.vertex_index >= nv || c.texcoord_index < -1 ||
            c.texcoord_index >= nt) {
          throw InvalidInputError(at(path, scan.face_lines[poly]) +
                                  "face index out of range; fix or re-export the file");
        }
      }
      for (size_t i = 1; i + 1 < n; ++i) {
        const size_t corner[3] = {offset, offset + i, offset + i + 1};
        for (const size_t k : corner) {
          const tinyobj::index_t& c = s.mesh.indices[k];
          mesh.faces.push_back(c.vertex_index);
          face_uvs.push_back(c.texcoord_index < 0 ? kNone : c.texcoord_index);
          any_uv = any_uv || c.texcoord_index >= 0;
        }
        mesh.face_materials.push_back(material);
      }
      offset += n;
    }
  }
  if (any_uv) mesh.face_uvs = std::move(face_uvs);
}

/// A missing MTL file: IOError if its textures would be silently lost (see load_obj), else one
/// warning per missing file.
void report_missing_mtls(const std::string& path, const ObjScan& scan, const MtlReader& reader,
                         const LoadOptions& options) {
  if (reader.missing.empty()) return;
  const auto& miss = reader.missing.front();
  const std::string what = at(path, miss.line) + "material library '" + miss.path + "' not found";
  if (options.load_images && options.require_images && !scan.usemtls.empty()) {
    throw IOError(what +
                  "; copy it beside the OBJ or fix the mtllib line (or allow missing "
                  "textures to load the mesh without materials)");
  }
  for (const auto& m : reader.missing) {
    warn(at(path, m.line) + "material library '" + m.path +
         "' not found; loading without its materials");
  }
}

/// Loads material i's map_Kd image into mesh.images (once per canonical file, via image_of) and
/// sets its base_color_image; a missing or undecodable image throws if `strict`, else warns.
void load_material_texture(const std::string& path, const MaterialOrigin& origin, bool strict,
                           std::unordered_map<std::string, int32_t>& image_of, Material& m,
                           TexturedMesh& mesh) {
  std::error_code ec;
  const MtlRecord& rec = *origin.rec;
  const std::string& mtl = origin.src->path;
  const fs::path mtl_dir = fs::path(mtl).parent_path();
  const fs::path tex(rec.map_file);
  fs::path file = tex.is_absolute() ? tex : mtl_dir / tex;
  if (!fs::is_regular_file(file, ec) && fs::is_regular_file(mtl_dir / tex.filename(), ec)) {
    file = mtl_dir / tex.filename();
  }
  const std::string where =
      at(mtl, rec.map_line) + "material '" + m.name + "': texture '" + rec.map_file + "'";
  if (!fs::is_regular_file(file, ec)) {
    if (strict) {
      throw IOError(where + " not found (looked for " + file.string() + "), needed by " + path +
                    "; copy the image there, fix the map_Kd line, or allow missing "
                    "textures");
    }
    warn(where + " not found (looked for " + file.string() + "); loading without it");
    return;
  }
  const std::string key = fs::weakly_canonical(file, ec).string();
  auto it = image_of.find(key);
  if (it == image_of.end()) {
    try {
      mesh.images.push_back(load_image(file.string()));
    } catch (const Error& e) {
      if (strict) {
        throw InvalidInputError(where + ": " + e.what() + " (needed by " + path + ")");
      }
      warn(where + ": " + e.what() + "; loading without it");
      image_of.emplace(key, kNone);
      return;
    }
    it = image_of.emplace(key, static_cast<int32_t>(mesh.images.size()) - 1).first;
  }
  m.base_color_image = it->second;
}

/// Loads the textures of every material with a map_Kd; strict (options.require_images) only
/// for materials that faces use.
void load_textures(const std::string& path, const LoadOptions& options,
                   const std::vector<MaterialOrigin>& origins, TexturedMesh& mesh) {
  std::vector<bool> used(mesh.materials.size(), false);
  for (const int32_t m : mesh.face_materials) {
    if (m != kNone) used[m] = true;
  }
  std::unordered_map<std::string, int32_t> image_of;  // canonical path -> images index
  for (size_t i = 0; i < mesh.materials.size(); ++i) {
    if (origins[i].rec->map_file.empty()) continue;
    const bool strict = options.require_images && used[i];
    load_material_texture(path, origins[i], strict, image_of, mesh.materials[i], mesh);
  }
}

}  // namespace

TexturedMesh load_obj(const std::string& path, const LoadOptions& options) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IOError(path + ": no such file; check the path");
  if (fs::is_directory(path, ec)) throw IOError(path + ": is a folder, expected an .obj file");
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  const ObjScan scan = scan_obj(path, bytes);
  MtlReader reader(path, scan);
  const TinyObjData tiny = run_tinyobj(path, scan, reader);
  warn_scan_findings(path, scan);

  TexturedMesh mesh;
  mesh.source_path = path;
  const size_t num_polys = checked_polygon_count(path, scan, tiny);
  copy_vertices(path, scan, tiny.attrib, mesh);
  const std::vector<MaterialOrigin> origins = collect_materials(reader, tiny.materials, mesh);
  const std::vector<int32_t> usemtl_material = usemtl_materials(path, scan, reader, mesh.materials);
  triangulate_faces(path, scan, tiny.shapes, usemtl_material, num_polys, mesh);
  report_missing_mtls(path, scan, reader, options);
  if (options.load_images) load_textures(path, options, origins, mesh);
  return mesh;
}

// ------------------------------------------------------------------------------------------
// save_obj

namespace {

void append_float(std::string& out, float x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), x);
  out.append(buf, r.ptr);
}

std::string sanitize_name(std::string s, const std::string& fallback) {
  for (char& c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u <= 32 || u == 127 || c == '/' || c == '\\' || c == '#') c = '_';
  }
  return s.empty() ? fallback : s;
}

std::string unique_name(const std::string& name, std::set<std::string>& taken,
                        bool case_insensitive) {
  auto key = [&](const std::string& s) { return case_insensitive ? to_lower(s) : s; };
  if (taken.insert(key(name)).second) return name;
  const fs::path p(name);
  const std::string stem = p.stem().string(), ext = p.extension().string();
  for (int i = 1;; ++i) {
    const std::string candidate = stem + "_" + std::to_string(i) + ext;
    if (taken.insert(key(candidate)).second) return candidate;
  }
}

}  // namespace

void save_obj(const TexturedMesh& mesh, const std::string& path) {
  validate(mesh);
  const fs::path obj_path(path);
  const fs::path dir = obj_path.parent_path();
  if (!dir.empty()) ensure_directory(dir.string());
  const std::string stem = obj_path.stem().string();
  const std::string mtl_name = stem + ".mtl";
  const bool with_mtl = !mesh.materials.empty();

  // Material names: whitespace-free (usemtl reads one token) and unique.
  std::vector<std::string> names(mesh.materials.size());
  {
    std::set<std::string> taken = {kNoMaterialName};
    for (size_t i = 0; i < mesh.materials.size(); ++i) {
      names[i] = unique_name(sanitize_name(mesh.materials[i].name, "material_" + std::to_string(i)),
                             taken, false);
    }
  }

  // 1. Images referenced by materials, in order of first reference.
  std::vector<std::string> image_file(mesh.images.size());
  {
    std::set<std::string> taken = {to_lower(obj_path.filename().string()), to_lower(mtl_name)};
    for (const Material& m : mesh.materials) {
      const int32_t i = m.base_color_image;
      if (i == kNone || !image_file[i].empty()) continue;
      const Image& img = mesh.images[i];
      std::string mime;
      const std::vector<uint8_t> bytes = encoded_bytes(img, &mime);
      fs::path name = sanitize_name(fs::path(slashes(img.name)).filename().string(),
                                    "texture_" + std::to_string(i));
      const std::string ext = to_lower(name.extension().string());
      if (mime == "image/jpeg") {
        if (ext != ".jpg" && ext != ".jpeg") name.replace_extension(".jpg");
      } else if (ext != ".png") {
        name.replace_extension(".png");
      }
      image_file[i] = unique_name(name.string(), taken, true);
      write_file_atomic((dir / image_file[i]).string(), bytes.data(), bytes.size());
    }
  }

  // 2. MTL.
  if (with_mtl) {
    std::string mtl = "# texsal MTL for " + obj_path.filename().string() + "\n";
    for (size_t i = 0; i < mesh.materials.size(); ++i) {
      const Material& m = mesh.materials[i];
      mtl += "\nnewmtl " + names[i] + "\nKd ";
      for (int k = 0; k < 3; ++k) {
        append_float(mtl, m.base_color[k]);
        mtl += k < 2 ? " " : "\n";
      }
      if (m.base_color[3] != 1.f) {
        mtl += "d ";
        append_float(mtl, m.base_color[3]);
        mtl += "\n";
      }
      if (m.base_color_image == kNone) continue;
      const bool clamp = m.wrap_u == WrapMode::kClampToEdge && m.wrap_v == WrapMode::kClampToEdge;
      if (m.uv_transform.rotation != 0.f || m.wrap_u != m.wrap_v ||
          m.wrap_u == WrapMode::kMirroredRepeat) {
        warn(path + ": material '" + m.name +
             "': OBJ cannot store UV rotation, mirrored or per-axis wrap modes; written as "
             "repeat without rotation");
      }
      mtl += "map_Kd ";
      if (clamp) mtl += "-clamp on ";
      const UvTransform& t = m.uv_transform;
      if (t.offset[0] != 0.f || t.offset[1] != 0.f) {  // three numbers: what other readers expect
        mtl += "-o ";
        append_float(mtl, t.offset[0]);
        mtl += " ";
        append_float(mtl, t.offset[1]);
        mtl += " 0 ";
      }
      if (t.scale[0] != 1.f || t.scale[1] != 1.f) {
        mtl += "-s ";
        append_float(mtl, t.scale[0]);
        mtl += " ";
        append_float(mtl, t.scale[1]);
        mtl += " 1 ";
      }
      mtl += image_file[m.base_color_image] + "\n";
    }
    write_file_atomic((dir / mtl_name).string(), mtl);
  }

  // 3. OBJ.
  const int32_t nv = mesh.num_vertices(), nf = mesh.num_faces(), nt = mesh.num_uvs();
  std::string out;
  out.reserve(static_cast<size_t>(nv) * 40 + static_cast<size_t>(nt) * 24 +
              static_cast<size_t>(nf) * 40 + 256);
  out +=
      "# texsal OBJ: " + std::to_string(nv) + " vertices, " + std::to_string(nf) + " triangles\n";
  if (with_mtl) out += "mtllib " + mtl_name + "\n";
  const bool colors = mesh.colors.size() == mesh.positions.size();
  for (int32_t v = 0; v < nv; ++v) {
    out += "v ";
    for (int k = 0; k < 3; ++k) {
      append_float(out, mesh.positions[3 * v + k]);
      if (k < 2) out += ' ';
    }
    if (colors) {
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        append_float(out, mesh.colors[3 * v + k]);
      }
    }
    out += '\n';
  }
  for (int32_t t = 0; t < nt; ++t) {
    out += "vt ";
    append_float(out, mesh.uvs[2 * t]);
    out += ' ';
    append_float(out, mesh.uvs[2 * t + 1]);
    out += '\n';
  }
  int32_t current = kNone;
  for (int32_t f = 0; f < nf; ++f) {
    const int32_t m = mesh.face_materials.empty() ? kNone : mesh.face_materials[f];
    if (m != current) {
      out += "usemtl ";
      out += m == kNone ? std::string(kNoMaterialName) : names[m];
      out += '\n';
      current = m;
    }
    out += 'f';
    for (int c = 0; c < 3; ++c) {
      out += ' ';
      out += std::to_string(mesh.faces[3 * f + c] + 1);
      const int32_t t = mesh.face_uvs.empty() ? kNone : mesh.face_uvs[3 * f + c];
      if (t != kNone) {
        out += '/';
        out += std::to_string(t + 1);
      }
    }
    out += '\n';
  }
  write_file_atomic(path, out);
}

}  // namespace texsal
