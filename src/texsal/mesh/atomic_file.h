// Outputs are written to a temporary file beside the target and renamed into place, so a failed
// run leaves no half-written result and never replaces a good one (docs/design.md "Conventions").
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace texsal {

/// Writes `path` atomically: the stream goes to "<path>.tmp-<pid>-<n>"; commit() flushes, checks
/// and renames it to `path`. If commit() is never reached (an exception), the destructor removes
/// the temporary file. Not copyable.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path, bool binary = true);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return out_; }
  const std::string& path() const { return path_; }
  /// Flushes and renames into place. Throws IOError (naming the path) on any write failure.
  void commit();

 private:
  std::string path_;
  std::string tmp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Atomically writes `bytes` to `path`.
void write_file_atomic(const std::string& path, const void* bytes, size_t size);
inline void write_file_atomic(const std::string& path, const std::string& text) {
  write_file_atomic(path, text.data(), text.size());
}

/// Reads a whole file. Throws IOError "<path>: cannot open (No such file or directory)".
std::vector<uint8_t> read_file_bytes(const std::string& path);

/// Creates `dir` and its parents if missing. Throws IOError if it cannot.
void ensure_directory(const std::string& dir);
/// Creates the folder that will hold `path` (nothing if it has no folder part).
void ensure_parent_directory(const std::string& path);

}  // namespace texsal
