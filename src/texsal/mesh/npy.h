// NumPy .npy files (format 1.0, little endian, C order): the exchange format of the network inputs
// (`texsal prepare`), matching tests/data/reference/spot/inputs/.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace texsal {

struct NpyArray {
  std::string dtype;  ///< numpy descr: "<f4", "<f8", "<i4", "<i8", "|u1"
  std::vector<int64_t> shape;
  std::vector<uint8_t> data;  ///< raw little-endian bytes, C order

  int64_t size() const;  ///< product of shape
  /// Values converted to double / int64 (any supported dtype).
  std::vector<double> as_double() const;
  std::vector<int64_t> as_int64() const;
};

/// Reads a .npy file. Throws IOError / InvalidInputError naming the file.
NpyArray read_npy(const std::string& path);

/// Writes atomically. `shape` must multiply to the element count.
void write_npy(const std::string& path, const std::vector<float>& values,
               const std::vector<int64_t>& shape);
void write_npy(const std::string& path, const std::vector<int64_t>& values,
               const std::vector<int64_t>& shape);

}  // namespace texsal
