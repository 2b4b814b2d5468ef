#include "texsal/mesh/npy.h"

#include <cstring>
#include <sstream>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"

namespace texsal {

namespace {

size_t dtype_size(const std::string& d) {
  if (d == "<f4" || d == "<i4" || d == "<u4") return 4;
  if (d == "<f8" || d == "<i8" || d == "<u8") return 8;
  if (d == "|u1" || d == "|i1" || d == "|b1") return 1;
  return 0;
}

std::string header_value(const std::string& header, const std::string& key) {
  const size_t k = header.find("'" + key + "'");
  if (k == std::string::npos) return "";
  size_t p = header.find(':', k);
  if (p == std::string::npos) return "";
  ++p;
  while (p < header.size() && header[p] == ' ') ++p;
  if (header[p] == '(') return header.substr(p, header.find(')', p) - p + 1);
  if (header[p] == '\'') return header.substr(p + 1, header.find('\'', p + 1) - p - 1);
  size_t e = header.find_first_of(",}", p);
  return header.substr(p, e - p);
}

template <typename T>
void write_npy_impl(const std::string& path, const T* values, size_t count, const char* descr,
                    const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  if (static_cast<size_t>(n) != count) {
    throw Error(path + ": internal error, shape does not match element count");
  }
  std::ostringstream dict;
  dict << "{'descr': '" << descr << "', 'fortran_order': False, 'shape': (";
  for (size_t i = 0; i < shape.size(); ++i)
    dict << shape[i] << (shape.size() == 1 || i + 1 < shape.size() ? ", " : "");
  dict << "), }";
  std::string header = dict.str();
  // Magic (6) + version (2) + header length (2) + header, padded with spaces to 64 bytes, '\n'.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  AtomicFile file(path);
  std::ostream& out = file.stream();
  out.write("\x93NUMPY\x01\x00", 8);
  const uint16_t len = static_cast<uint16_t>(header.size());
  const char len_bytes[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  out.write(len_bytes, 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(values), static_cast<std::streamsize>(count * sizeof(T)));
  file.commit();
}

}  // namespace

int64_t NpyArray::size() const {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  return n;
}

template <typename Out>
static std::vector<Out> convert(const NpyArray& a) {
  const int64_t n = a.size();
  std::vector<Out> out(static_cast<size_t>(n));
  const uint8_t* p = a.data.data();
  for (int64_t i = 0; i < n; ++i) {
    if (a.dtype == "<f4") {
      float v;
      std::memcpy(&v, p + 4 * i, 4);
      out[i] = static_cast<Out>(v);
    } else if (a.dtype == "<f8") {
      double v;
      std::memcpy(&v, p + 8 * i, 8);
      out[i] = static_cast<Out>(v);
    } else if (a.dtype == "<i4") {
      int32_t v;
      std::memcpy(&v, p + 4 * i, 4);
      out[i] = static_cast<Out>(v);
    } else if (a.dtype == "<i8") {
      int64_t v;
      std::memcpy(&v, p + 8 * i, 8);
      out[i] = static_cast<Out>(v);
    } else if (a.dtype == "<u4") {
      uint32_t v;
      std::memcpy(&v, p + 4 * i, 4);
      out[i] = static_cast<Out>(v);
    } else if (a.dtype == "<u8") {
      uint64_t v;
      std::memcpy(&v, p + 8 * i, 8);
      out[i] = static_cast<Out>(v);
    } else {
      out[i] = static_cast<Out>(p[i]);
    }
  }
  return out;
}

std::vector<double> NpyArray::as_double() const {
  return convert<double>(*this);
}
std::vector<int64_t> NpyArray::as_int64() const {
  return convert<int64_t>(*this);
}

NpyArray read_npy(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  if (bytes.size() < 10 || std::memcmp(bytes.data(), "\x93NUMPY", 6) != 0) {
    throw InvalidInputError(path + ": not a .npy file (bad magic)");
  }
  const int major = bytes[6];
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = bytes[8] | (bytes[9] << 8);
    offset = 10;
  } else if (bytes.size() >= 12) {
    header_len =
        bytes[8] | (bytes[9] << 8) | (bytes[10] << 16) | (static_cast<size_t>(bytes[11]) << 24);
    offset = 12;
  }
  if (offset == 0 || offset + header_len > bytes.size()) {
    throw InvalidInputError(path + ": truncated .npy header");
  }
  const std::string header(reinterpret_cast<const char*>(bytes.data() + offset), header_len);
  NpyArray a;
  a.dtype = header_value(header, "descr");
  if (header_value(header, "fortran_order") != "False") {
    throw InvalidInputError(path + ": Fortran-order .npy is not supported; save with C order");
  }
  const size_t elem = dtype_size(a.dtype);
  if (elem == 0) throw InvalidInputError(path + ": unsupported dtype '" + a.dtype + "'");
  std::string shape = header_value(header, "shape");
  for (char& c : shape)
    if (c == '(' || c == ')' || c == ',') c = ' ';
  std::istringstream ss(shape);
  int64_t d;
  while (ss >> d) a.shape.push_back(d);
  const size_t data_bytes = static_cast<size_t>(a.size()) * elem;
  if (offset + header_len + data_bytes > bytes.size()) {
    throw InvalidInputError(path + ": truncated .npy data");
  }
  a.data.assign(bytes.begin() + static_cast<std::ptrdiff_t>(offset + header_len),
                bytes.begin() + static_cast<std::ptrdiff_t>(offset + header_len + data_bytes));
  return a;
}

void write_npy(const std::string& path, const std::vector<float>& values,
               const std::vector<int64_t>& shape) {
  write_npy_impl(path, values.data(), values.size(), "<f4", shape);
}

void write_npy(const std::string& path, const std::vector<int64_t>& values,
               const std::vector<int64_t>& shape) {
  write_npy_impl(path, values.data(), values.size(), "<i8", shape);
}

}  // namespace texsal
