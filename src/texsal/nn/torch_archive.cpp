#include "texsal/nn/torch_archive.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <unordered_map>
#include <unordered_set>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"

namespace texsal {

size_t dtype_size(TensorDType d) {
  switch (d) {
    case TensorDType::kFloat64:
    case TensorDType::kInt64:
      return 8;
    case TensorDType::kFloat32:
    case TensorDType::kInt32:
      return 4;
    case TensorDType::kFloat16:
    case TensorDType::kInt16:
      return 2;
    default:
      return 1;
  }
}

const char* dtype_name(TensorDType d) {
  switch (d) {
    case TensorDType::kFloat32:
      return "float32";
    case TensorDType::kFloat64:
      return "float64";
    case TensorDType::kFloat16:
      return "float16";
    case TensorDType::kInt64:
      return "int64";
    case TensorDType::kInt32:
      return "int32";
    case TensorDType::kInt16:
      return "int16";
    case TensorDType::kInt8:
      return "int8";
    case TensorDType::kUInt8:
      return "uint8";
    case TensorDType::kBool:
      return "bool";
  }
  return "?";
}

namespace {

// Checked arithmetic for sizes, offsets and counts read from a file. Every bounds check of the
// reader goes through these: none of them can overflow, whatever the operands.
bool in_bounds(uint64_t offset, uint64_t length, uint64_t size) {
  return offset <= size && length <= size - offset;
}
bool checked_add(int64_t a, int64_t b, int64_t& out) {
  return !__builtin_add_overflow(a, b, &out);
}
bool checked_mul(int64_t a, int64_t b, int64_t& out) {
  return !__builtin_mul_overflow(a, b, &out);
}
bool checked_mul(uint64_t a, uint64_t b, uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out);
}

// The advice every "damaged file" message ends with.
const char* const kDamaged =
    "the file is damaged or truncated: download it again, or re-save it with "
    "torch.save(model.state_dict())";

// A string from the file as it may appear in a one-line message: control and non-ASCII bytes as
// \xNN, at most 80 bytes of it.
std::string printable(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size() && i < 80; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out.push_back(static_cast<char>(c));
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  if (s.size() > 80) out += "...";
  return out;
}

std::string dims_str(const std::vector<int64_t>& v) {
  std::string out = "[";
  for (size_t i = 0; i < v.size() && i < 8; ++i) out += (i ? "," : "") + std::to_string(v[i]);
  if (v.size() > 8) out += ",...";
  return out + "]";
}

const std::array<std::pair<const char*, TensorDType>, 9> kStorageTypes = {{
    {"FloatStorage", TensorDType::kFloat32},
    {"DoubleStorage", TensorDType::kFloat64},
    {"HalfStorage", TensorDType::kFloat16},
    {"LongStorage", TensorDType::kInt64},
    {"IntStorage", TensorDType::kInt32},
    {"ShortStorage", TensorDType::kInt16},
    {"CharStorage", TensorDType::kInt8},
    {"ByteStorage", TensorDType::kUInt8},
    {"BoolStorage", TensorDType::kBool},
}};

// A view sharing its storage may hold more elements than the storage (stride 0, an expand()), up
// to this many: more is a crafted file asking for gigabytes from a few bytes.
constexpr int64_t kMaxOverlappingElements = int64_t{1} << 24;
// Objects an unpickled data.pkl may create (a state dict needs about 20 per tensor): bounds the
// memory a crafted pickle can ask for to a few hundred MB.
constexpr size_t kMaxPickleObjects = size_t{1} << 20;

double half_to_float(uint16_t h) {
  const int e = (h >> 10) & 0x1f, m = h & 0x3ff;
  const double s = (h & 0x8000) ? -1.0 : 1.0;
  if (e == 0) return s * std::ldexp(m, -24);
  if (e == 31) return m ? NAN : s * INFINITY;
  return s * std::ldexp(m + 1024, e - 25);
}

double element_as_double(const uint8_t* p, TensorDType d) {
  switch (d) {
    case TensorDType::kFloat32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TensorDType::kFloat64: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
    case TensorDType::kFloat16: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return half_to_float(v);
    }
    case TensorDType::kInt64: {
      int64_t v;
      std::memcpy(&v, p, 8);
      return static_cast<double>(v);
    }
    case TensorDType::kInt32: {
      int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TensorDType::kInt16: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case TensorDType::kInt8:
      return static_cast<int8_t>(*p);
    default:
      return *p;
  }
}

// Throws unless the view is well formed (ArchiveTensor::view_problem()).
void check_view(const ArchiveTensor& t) {
  const std::string problem = t.view_problem();
  if (!problem.empty()) throw InvalidInputError("tensor '" + printable(t.name) + "' " + problem);
}

// Visits the elements of a strided tensor in C order, giving byte offsets into the storage.
// The view must have passed check_view(): then no offset overflows or leaves the storage.
void for_each_offset(const ArchiveTensor& t, const std::function<void(size_t)>& fn) {
  const size_t esize = dtype_size(t.dtype);
  const size_t nd = t.shape.size();
  const int64_t n = t.numel();
  if (n == 0) return;
  std::vector<int64_t> idx(nd, 0);
  for (int64_t k = 0; k < n; ++k) {
    int64_t off = t.storage_offset;
    for (size_t d = 0; d < nd; ++d) off += idx[d] * t.strides[d];
    fn(static_cast<size_t>(off) * esize);
    for (size_t d = nd; d-- > 0;) {
      if (++idx[d] < t.shape[d]) break;
      idx[d] = 0;
    }
  }
}

// ------------------------------------------------------------------------------------------
// Zip (stored entries only, as torch.save writes them).

uint16_t rd16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
uint32_t rd32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
uint64_t rd64(const uint8_t* p) {
  return rd32(p) | (static_cast<uint64_t>(rd32(p + 4)) << 32);
}

struct ZipEntry {
  uint64_t data_offset = 0;
  uint64_t size = 0;
};

// Reads the central directory of `n` bytes at `bytes` (not owned: they must outlive the reader).
// Every offset and size from the file is checked with in_bounds() before it is dereferenced.
class ZipReader {
 public:
  ZipReader(const uint8_t* bytes, size_t n, std::string path)
      : bytes_(bytes), path_(std::move(path)) {
    if (n < 22) fail("is too short to be a zip archive (torch.save's format; truncated?)");
    size_t eocd = std::string::npos;
    for (size_t i = n - 22 + 1; i-- > (n > 65557 ? n - 65557 : 0);) {
      if (rd32(&bytes_[i]) == 0x06054b50) {
        eocd = i;
        break;
      }
    }
    if (eocd == std::string::npos) {
      if (n >= 2 && bytes_[0] == 0x80) {
        fail("is in PyTorch's legacy (pre-1.6) format; re-save it with a current torch.save");
      }
      fail("is not a zip archive (torch.save's format since PyTorch 1.6), or it is truncated");
    }
    uint64_t count = rd16(&bytes_[eocd + 10]);
    uint64_t cd_offset = rd32(&bytes_[eocd + 16]);
    if ((count == 0xffff || cd_offset == 0xffffffffu) && eocd >= 20 &&
        rd32(&bytes_[eocd - 20]) == 0x07064b50) {  // zip64 locator
      const uint64_t z64 = rd64(&bytes_[eocd - 20 + 8]);
      if (!in_bounds(z64, 56, n) || rd32(&bytes_[z64]) != 0x06064b50)
        corrupt("its zip64 end of directory record is missing or lies outside the file");
      count = rd64(&bytes_[z64 + 32]);
      cd_offset = rd64(&bytes_[z64 + 48]);
    }
    uint64_t p = cd_offset;
    for (uint64_t e = 0; e < count; ++e) {
      // Each entry is at least 46 bytes, so a huge count from the file stops at the file's end.
      if (!in_bounds(p, 46, n) || rd32(&bytes_[p]) != 0x02014b50) {
        corrupt("zip directory entry " + std::to_string(e) + " of " + std::to_string(count) +
                " is missing or lies outside the file");
      }
      const uint16_t flags = rd16(&bytes_[p + 8]), method = rd16(&bytes_[p + 10]);
      uint64_t csize = rd32(&bytes_[p + 20]), usize = rd32(&bytes_[p + 24]);
      const uint16_t name_len = rd16(&bytes_[p + 28]), extra_len = rd16(&bytes_[p + 30]),
                     comment_len = rd16(&bytes_[p + 32]);
      uint64_t local = rd32(&bytes_[p + 42]);
      if (!in_bounds(p + 46, uint64_t{name_len} + extra_len, n))
        corrupt("zip directory entry " + std::to_string(e) + " runs past the end of the file");
      std::string name(reinterpret_cast<const char*>(&bytes_[p + 46]), name_len);
      // Extra fields, each inside the entry's extra area. The zip64 one (id 1) holds the fields
      // that are 0xffffffff above, in the order usize, csize, offset.
      const uint64_t extra_end = p + 46 + name_len + extra_len;
      for (uint64_t x = p + 46 + name_len; x + 4 <= extra_end;) {
        const uint16_t id = rd16(&bytes_[x]), len = rd16(&bytes_[x + 2]);
        if (len > extra_end - x - 4)
          corrupt("zip record '" + printable(name) + "' has a malformed extra field");
        uint64_t q = x + 4;
        const uint64_t end = q + len;
        if (id == 1) {
          for (uint64_t* field : {&usize, &csize, &local}) {
            if (*field != 0xffffffffu) continue;
            if (!in_bounds(q, 8, end))
              corrupt("zip record '" + printable(name) + "' has a short zip64 extra field");
            *field = rd64(&bytes_[q]);
            q += 8;
          }
        }
        x = end;
      }
      if (method != 0)
        fail("record '" + printable(name) + "' is compressed; torch.save writes stored records");
      if (flags & 1) fail("record '" + printable(name) + "' is encrypted; torch.save never is");
      if (csize != usize) {
        corrupt("stored zip record '" + printable(name) + "' has a compressed size (" +
                std::to_string(csize) + ") other than its size (" + std::to_string(usize) + ")");
      }
      if (!in_bounds(local, 30, n) || rd32(&bytes_[local]) != 0x04034b50)
        corrupt("zip record '" + printable(name) +
                "' has no local header where the directory says");
      // local + 30 <= n, so this sum of small numbers cannot overflow.
      const uint64_t data = local + 30 + rd16(&bytes_[local + 26]) + rd16(&bytes_[local + 28]);
      if (!in_bounds(data, usize, n)) {
        corrupt("record '" + printable(name) + "' (" + std::to_string(usize) +
                " bytes) runs past the end of the file");
      }
      if (!entries_.emplace(name, ZipEntry{data, usize}).second)
        corrupt("it has two zip records named '" + printable(name) + "'");
      p += 46 + uint64_t{name_len} + extra_len + comment_len;
    }
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw InvalidInputError(path_ + ": " + what);
  }
  /// fail() with the advice for a damaged file.
  [[noreturn]] void corrupt(const std::string& what) const { fail(what + "; " + kDamaged); }
  const std::unordered_map<std::string, ZipEntry>& entries() const { return entries_; }
  /// The record's bytes (bounds checked when the directory was read).
  std::string read(const std::string& name) const {
    auto it = entries_.find(name);
    if (it == entries_.end()) corrupt("record '" + printable(name) + "' is missing");
    return std::string(reinterpret_cast<const char*>(bytes_ + it->second.data_offset),
                       it->second.size);
  }
  bool has(const std::string& name) const { return entries_.count(name) > 0; }

 private:
  const uint8_t* bytes_;
  std::string path_;
  std::unordered_map<std::string, ZipEntry> entries_;
};

// ------------------------------------------------------------------------------------------
// Unpickler for what torch.save emits (protocol 2; a few protocol 3/4 opcodes for robustness).

struct PyValue;
// Values are owned by the Unpickler's arena: a crafted pickle may nest them deeply or make
// cycles (a list appended to itself through the memo) without recursion or leaks on destruction.
using PyRef = PyValue*;

struct PyValue {
  enum Kind {
    kNone,
    kBool,
    kInt,
    kFloat,
    kStr,
    kBytes,
    kTuple,
    kList,
    kDict,
    kGlobal,
    kStorage,
    kTensor
  };
  Kind kind = kNone;
  int64_t i = 0;
  double f = 0;
  std::string s;                                      // str, bytes, global "module.name"
  std::vector<PyRef> items;                           // tuple, list
  std::vector<std::pair<PyRef, PyRef>> dict;          // dict in insertion order
  TensorDType dtype = TensorDType::kFloat32;          // storage
  std::shared_ptr<const std::vector<uint8_t>> bytes;  // storage
  std::unique_ptr<ArchiveTensor> tensor;              // tensor
};

class Unpickler {
 public:
  Unpickler(const std::string& data, const ZipReader& zip, std::string prefix, std::string path)
      : data_(data), zip_(zip), prefix_(std::move(prefix)), path_(std::move(path)) {}

  /// The pickled object; valid as long as the Unpickler.
  PyRef run() {
    while (true) {
      const uint8_t op = byte();
      switch (op) {
        case 0x80:
          byte();
          break;  // PROTO
        case 0x95:
          take(8);
          break;  // FRAME
        case '.':
          return pop();  // STOP
        case '(':
          marks_.push_back(stack_.size());
          break;  // MARK
        case ')':
          push(make(PyValue::kTuple));
          break;
        case ']':
          push(make(PyValue::kList));
          break;
        case '}':
          push(make(PyValue::kDict));
          break;
        case 'N':
          push(make(PyValue::kNone));
          break;
        case 0x88:
        case 0x89: {  // NEWTRUE / NEWFALSE
          PyRef v = make(PyValue::kBool);
          v->i = op == 0x88;
          push(v);
          break;
        }
        case 'J':
          push_int(static_cast<int32_t>(rd32(take(4))));
          break;
        case 'K':
          push_int(byte());
          break;
        case 'M':
          push_int(rd16(take(2)));
          break;
        case 0x8a: {  // LONG1: little-endian two's complement of n bytes
          const uint8_t n = byte();
          const uint8_t* p = take(n);
          if (n > 8) fail("an integer in data.pkl has more than 64 bits");
          uint64_t u = 0;
          for (int k = n - 1; k >= 0; --k) u = (u << 8) | p[k];
          if (n > 0 && n < 8 && (p[n - 1] & 0x80)) u |= ~uint64_t{0} << (8 * n);  // sign-extend
          push_int(static_cast<int64_t>(u));
          break;
        }
        case 'G': {  // BINFLOAT, big endian
          const uint8_t* p = take(8);
          uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | p[k];
          PyRef v = make(PyValue::kFloat);
          std::memcpy(&v->f, &bits, 8);
          push(v);
          break;
        }
        case 'X':
          push_str(rd32(take(4)), PyValue::kStr);
          break;
        case 0x8c:
          push_str(byte(), PyValue::kStr);
          break;
        case 0x8d:
          push_str(rd64(take(8)), PyValue::kStr);
          break;
        case 'B':
          push_str(rd32(take(4)), PyValue::kBytes);
          break;
        case 'C':
          push_str(byte(), PyValue::kBytes);
          break;
        case 0x8e:
          push_str(rd64(take(8)), PyValue::kBytes);
          break;
        case 'c': {  // GLOBAL module\nname\n
          PyRef v = make(PyValue::kGlobal);
          const std::string module = line();  // two statements: operand order is unspecified
          v->s = module + "." + line();
          push(v);
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          PyRef name = pop(), module = pop();
          if (name->kind != PyValue::kStr || module->kind != PyValue::kStr)
            corrupt("a global's module or name in data.pkl is not a string");
          PyRef v = make(PyValue::kGlobal);
          v->s = module->s + "." + name->s;
          push(v);
          break;
        }
        case 'q':
          memo_[byte()] = top();
          break;
        case 'r':
          memo_[rd32(take(4))] = top();
          break;
        case 0x94:
          memo_[memo_.size()] = top();
          break;
        case 'h':
          push_memo(byte());
          break;
        case 'j':
          push_memo(rd32(take(4)));
          break;
        case 't': {
          PyRef v = make(PyValue::kTuple);
          v->items = pop_to_mark();
          push(v);
          break;
        }
        case 0x85:
        case 0x86:
        case 0x87: {
          const int n = op - 0x84;
          PyRef v = make(PyValue::kTuple);
          v->items.resize(n);
          for (int k = n - 1; k >= 0; --k) v->items[k] = pop();
          push(v);
          break;
        }
        case 'a': {
          PyRef x = pop();
          list_top()->items.push_back(x);
          break;
        }
        case 'e': {
          std::vector<PyRef> xs = pop_to_mark();
          PyRef l = list_top();
          l->items.insert(l->items.end(), xs.begin(), xs.end());
          break;
        }
        case 's': {
          PyRef value = pop(), key = pop();
          dict_top()->dict.emplace_back(key, value);
          break;
        }
        case 'u': {
          std::vector<PyRef> xs = pop_to_mark();
          if (xs.size() % 2) corrupt("a SETITEMS in data.pkl has a key without a value");
          PyRef d = dict_top();
          for (size_t k = 0; k < xs.size(); k += 2) d->dict.emplace_back(xs[k], xs[k + 1]);
          break;
        }
        case 'R':
        case 0x81: {  // REDUCE / NEWOBJ
          PyRef args = pop(), fn = pop();
          push(call(fn, args));
          break;
        }
        case 'Q':
          push(persistent_load(pop()));
          break;  // BINPERSID
        case 'b':
          pop();
          top();  // the object being built stays
          break;  // BUILD: state (OrderedDict._metadata) is not needed
        default: {
          char buf[8];
          std::snprintf(buf, sizeof buf, "0x%02x", op);
          fail(std::string("unsupported pickle opcode ") + buf + " at byte " +
               std::to_string(pos_ - 1) +
               " of data.pkl; texsal reads state_dict checkpoints written by torch.save");
        }
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InvalidInputError(path_ + ": " + what);
  }
  [[noreturn]] void corrupt(const std::string& what) const { fail(what + "; " + kDamaged); }
  PyRef make(PyValue::Kind k) {
    if (arena_.size() >= kMaxPickleObjects) {
      fail("data.pkl creates more than " + std::to_string(kMaxPickleObjects) +
           " objects, far more than a state_dict; texsal reads state_dict checkpoints "
           "(torch.save(model.state_dict()))");
    }
    arena_.push_back(std::make_unique<PyValue>());
    arena_.back()->kind = k;
    return arena_.back().get();
  }
  void push(PyRef v) { stack_.push_back(v); }
  uint8_t byte() { return *take(1); }
  const uint8_t* take(uint64_t n) {
    if (!in_bounds(pos_, n, data_.size()))
      corrupt("data.pkl ends inside an item at byte " + std::to_string(pos_));
    const uint8_t* p = reinterpret_cast<const uint8_t*>(data_.data()) + pos_;
    pos_ += n;
    return p;
  }
  std::string line() {
    const size_t e = data_.find('\n', pos_);
    if (e == std::string::npos) corrupt("data.pkl ends inside a global name");
    std::string s = data_.substr(pos_, e - pos_);
    pos_ = e + 1;
    return s;
  }
  void push_int(int64_t v) {
    PyRef x = make(PyValue::kInt);
    x->i = v;
    push(x);
  }
  void push_str(uint64_t n, PyValue::Kind k) {
    PyRef x = make(k);
    const uint8_t* p = take(n);  // checks n against what is left before anything is allocated
    x->s.assign(reinterpret_cast<const char*>(p), n);
    push(x);
  }
  void push_memo(uint64_t k) {
    auto it = memo_.find(k);
    if (it == memo_.end())
      corrupt("data.pkl refers to memo entry " + std::to_string(k) + ", which was never stored");
    push(it->second);
  }
  PyRef top() {
    if (stack_.empty()) corrupt("data.pkl takes a value from an empty stack");
    return stack_.back();
  }
  PyRef pop() {
    PyRef v = top();
    if (!marks_.empty() && marks_.back() >= stack_.size())
      corrupt("data.pkl takes a value from below a mark");
    stack_.pop_back();
    return v;
  }
  std::vector<PyRef> pop_to_mark() {
    if (marks_.empty()) corrupt("data.pkl closes a mark it never opened");
    const size_t m = marks_.back();
    marks_.pop_back();
    if (m > stack_.size()) corrupt("data.pkl takes a value from below a mark");
    std::vector<PyRef> xs(stack_.begin() + static_cast<std::ptrdiff_t>(m), stack_.end());
    stack_.resize(m);
    return xs;
  }
  PyRef list_top() {
    PyRef l = top();
    if (l->kind != PyValue::kList) corrupt("data.pkl appends to something that is not a list");
    return l;
  }
  PyRef dict_top() {
    PyRef d = top();
    if (d->kind != PyValue::kDict) corrupt("data.pkl sets an item of something that is not a dict");
    return d;
  }
  int64_t as_int(const PyRef& v, const char* what) const {
    if (v->kind != PyValue::kInt && v->kind != PyValue::kBool)
      corrupt(std::string("a tensor's ") + what + " in data.pkl is not an integer");
    return v->i;
  }
  std::vector<int64_t> int_tuple(const PyRef& v, const char* what) const {
    if (v->kind != PyValue::kTuple)
      corrupt(std::string("a tensor's ") + what + " in data.pkl are not a tuple");
    std::vector<int64_t> out;
    for (const PyRef& x : v->items) out.push_back(as_int(x, what));
    return out;
  }

  // ('storage', torch.<Type>Storage, key, location, numel) -> the storage of record data/<key>.
  PyRef persistent_load(const PyRef& pid) {
    if (pid->kind != PyValue::kTuple || pid->items.size() < 5 ||
        pid->items[0]->kind != PyValue::kStr || pid->items[0]->s != "storage" ||
        pid->items[2]->kind != PyValue::kStr) {
      fail(
          "data.pkl refers to an object outside it that is not a storage; texsal reads "
          "state_dict checkpoints (torch.save(model.state_dict()))");
    }
    const std::string& type = pid->items[1]->s;  // "torch.FloatStorage"
    const std::string& key = pid->items[2]->s;
    PyRef v = make(PyValue::kStorage);
    bool known = false;
    for (const auto& [name, dtype] : kStorageTypes) {
      if (pid->items[1]->kind == PyValue::kGlobal && type == std::string("torch.") + name) {
        v->dtype = dtype;
        known = true;
      }
    }
    if (!known) {
      fail("unsupported storage type '" + printable(type) +
           "'; texsal reads float, double, half, integer and bool tensors");
    }
    const std::string record = prefix_ + "data/" + key;
    auto it = storages_.find(key);
    if (it == storages_.end()) {
      std::string raw = zip_.read(record);
      it = storages_
               .emplace(key, std::make_shared<const std::vector<uint8_t>>(raw.begin(), raw.end()))
               .first;
    }
    const int64_t numel = as_int(pid->items[4], "storage size");
    uint64_t bytes = 0;
    if (numel < 0 || !checked_mul(static_cast<uint64_t>(numel), dtype_size(v->dtype), bytes) ||
        it->second->size() < bytes) {
      corrupt("storage record '" + printable(record) + "' has " +
              std::to_string(it->second->size()) + " bytes, not the " + std::to_string(numel) +
              " " + dtype_name(v->dtype) + " elements data.pkl gives it");
    }
    v->bytes = it->second;
    return v;
  }

  PyRef call(const PyRef& fn, const PyRef& args) {
    if (fn->kind != PyValue::kGlobal) corrupt("data.pkl calls something that is not a function");
    const std::string& name = fn->s;
    if (name == "collections.OrderedDict" || name == "builtins.dict") return make(PyValue::kDict);
    if (name == "torch._utils._rebuild_tensor_v2" || name == "torch._utils._rebuild_tensor") {
      if (args->kind != PyValue::kTuple || args->items.size() < 4 ||
          args->items[0]->kind != PyValue::kStorage) {
        corrupt("a tensor in data.pkl is not (storage, offset, sizes, strides, ...)");
      }
      // The view is checked against its storage (ArchiveTensor::view_problem) once its name is
      // known, in read_torch_state_dict.
      PyRef t = make(PyValue::kTensor);
      const PyRef& st = args->items[0];
      t->tensor = std::make_unique<ArchiveTensor>();
      t->tensor->dtype = st->dtype;
      t->tensor->storage = st->bytes;
      t->tensor->storage_offset = as_int(args->items[1], "storage offset");
      t->tensor->shape = int_tuple(args->items[2], "sizes");
      t->tensor->strides = int_tuple(args->items[3], "strides");
      return t;
    }
    if (name == "torch.jit._pickle.restore_type_tag") {  // torch::pickle_save's typed containers
      if (args->kind != PyValue::kTuple || args->items.empty())
        corrupt("a type tag in data.pkl has no value");
      return args->items[0];
    }
    if (name == "torch._utils._rebuild_parameter") {
      if (args->kind != PyValue::kTuple || args->items.empty())
        corrupt("a parameter in data.pkl has no tensor");
      return args->items[0];
    }
    fail("unsupported object '" + printable(name) +
         "' in the checkpoint; texsal reads state_dict checkpoints "
         "(torch.save(model.state_dict()))");
  }

  const std::string& data_;
  const ZipReader& zip_;
  std::string prefix_;
  std::string path_;
  size_t pos_ = 0;
  std::vector<std::unique_ptr<PyValue>> arena_;
  std::vector<PyRef> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, PyRef> memo_;
  std::unordered_map<std::string, std::shared_ptr<const std::vector<uint8_t>>> storages_;
};

// ------------------------------------------------------------------------------------------
// Writing.

uint32_t crc32(const std::string& s) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xffffffffu;
  for (unsigned char ch : s) c = table[(c ^ ch) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

void put16(std::string& b, uint32_t v) {
  b.push_back(static_cast<char>(v & 0xff));
  b.push_back(static_cast<char>((v >> 8) & 0xff));
}
void put32(std::string& b, uint32_t v) {
  put16(b, v & 0xffff);
  put16(b, v >> 16);
}

class ZipWriter {
 public:
  void add(const std::string& name, const std::string& data) {
    // Align record data to 64 bytes with an "FB" padding extra field, as torch's writer does.
    const size_t header = 30 + name.size();
    size_t pad = (64 - (out_.size() + header + 4) % 64) % 64;
    const uint32_t crc = crc32(data);
    Entry e{name, static_cast<uint32_t>(out_.size()), crc, static_cast<uint32_t>(data.size())};
    put32(out_, 0x04034b50);
    put16(out_, 20);
    put16(out_, 0);
    put16(out_, 0);
    put16(out_, 0);
    put16(out_, 0x21);
    put32(out_, crc);
    put32(out_, e.size);
    put32(out_, e.size);
    put16(out_, static_cast<uint32_t>(name.size()));
    put16(out_, static_cast<uint32_t>(4 + pad));
    out_ += name;
    put16(out_, 0x4246);
    put16(out_, static_cast<uint32_t>(pad));
    out_.append(pad, 'Z');
    out_ += data;
    entries_.push_back(e);
  }
  std::string finish() {
    const uint32_t cd = static_cast<uint32_t>(out_.size());
    for (const Entry& e : entries_) {
      put32(out_, 0x02014b50);
      put16(out_, 20);
      put16(out_, 20);
      put16(out_, 0);
      put16(out_, 0);
      put16(out_, 0);
      put16(out_, 0x21);
      put32(out_, e.crc);
      put32(out_, e.size);
      put32(out_, e.size);
      put16(out_, static_cast<uint32_t>(e.name.size()));
      put16(out_, 0);
      put16(out_, 0);
      put16(out_, 0);
      put16(out_, 0);
      put32(out_, 0);
      put32(out_, e.offset);
      out_ += e.name;
    }
    const uint32_t cd_size = static_cast<uint32_t>(out_.size()) - cd;
    put32(out_, 0x06054b50);
    put16(out_, 0);
    put16(out_, 0);
    put16(out_, static_cast<uint32_t>(entries_.size()));
    put16(out_, static_cast<uint32_t>(entries_.size()));
    put32(out_, cd_size);
    put32(out_, cd);
    put16(out_, 0);
    return std::move(out_);
  }

 private:
  struct Entry {
    std::string name;
    uint32_t offset, crc, size;
  };
  std::string out_;
  std::vector<Entry> entries_;
};

void pickle_str(std::string& p, const std::string& s) {
  p.push_back('X');
  put32(p, static_cast<uint32_t>(s.size()));
  p += s;
}
void pickle_int(std::string& p, int64_t v) {
  if (v >= INT32_MIN && v <= INT32_MAX) {
    p.push_back('J');
    put32(p, static_cast<uint32_t>(static_cast<int32_t>(v)));
  } else {
    p.push_back('\x8a');
    p.push_back(8);
    for (int k = 0; k < 8; ++k)
      p.push_back(static_cast<char>((static_cast<uint64_t>(v) >> (8 * k)) & 0xff));
  }
}
void pickle_int_tuple(std::string& p, const std::vector<int64_t>& v) {
  if (v.empty()) {
    p.push_back(')');
    return;
  }
  p.push_back('(');
  for (int64_t x : v) pickle_int(p, x);
  p.push_back('t');
}

const char* storage_name(TensorDType d) {
  for (const auto& [name, dtype] : kStorageTypes)
    if (dtype == d) return name;
  return "FloatStorage";
}

}  // namespace

int64_t ArchiveTensor::numel() const {
  int64_t n = 1;
  for (int64_t s : shape) {
    if (s < 0 || !checked_mul(n, s, n)) {
      throw InvalidInputError("tensor '" + printable(name) + "' has sizes " + dims_str(shape) +
                              " that are negative or whose product overflows int64");
    }
  }
  return n;
}

bool ArchiveTensor::is_contiguous() const {
  if (numel() == 0) return true;  // then every partial product below is at most numel()
  int64_t expected = 1;
  for (size_t d = shape.size(); d-- > 0;) {
    if (shape[d] != 1 && strides[d] != expected) return false;
    expected *= shape[d];
  }
  return true;
}

std::string ArchiveTensor::view_problem() const {
  if (strides.size() != shape.size()) {
    return "has " + std::to_string(shape.size()) + " sizes but " + std::to_string(strides.size()) +
           " strides";
  }
  int64_t n = 1;
  for (size_t d = 0; d < shape.size(); ++d) {
    if (shape[d] < 0) return "has a negative size: " + dims_str(shape);
    if (strides[d] < 0) return "has a negative stride: " + dims_str(strides);
    if (!checked_mul(n, shape[d], n))
      return "has sizes " + dims_str(shape) + " whose product overflows int64";
  }
  if (storage_offset < 0)
    return "has a negative storage offset (" + std::to_string(storage_offset) + ")";
  if (n == 0) return "";  // no element is read
  // The last element's offset, storage_offset + sum (size - 1) * stride, in elements.
  int64_t last = storage_offset;
  for (size_t d = 0; d < shape.size(); ++d) {
    int64_t reach = 0;
    if (!checked_mul(shape[d] - 1, strides[d], reach) || !checked_add(last, reach, last)) {
      return "has sizes " + dims_str(shape) + " and strides " + dims_str(strides) +
             " whose element offsets overflow int64";
    }
  }
  const uint64_t esize = dtype_size(dtype);
  const uint64_t have = storage ? storage->size() : 0;
  uint64_t end = 0;
  if (!checked_mul(static_cast<uint64_t>(last) + 1, esize, end) || end > have) {
    return "reaches element " + std::to_string(last) + " (storage offset " +
           std::to_string(storage_offset) + ", sizes " + dims_str(shape) + ", strides " +
           dims_str(strides) + ") of a storage of " + std::to_string(have / esize) + " " +
           dtype_name(dtype) + " elements";
  }
  return "";
}

std::vector<float> ArchiveTensor::to_float() const {
  check_view(*this);
  std::vector<float> out;
  if (dtype == TensorDType::kFloat32 && is_contiguous()) {  // the common case: one copy
    out.resize(static_cast<size_t>(numel()));
    if (!out.empty()) {
      std::memcpy(out.data(), storage->data() + static_cast<size_t>(storage_offset) * 4,
                  out.size() * 4);
    }
    return out;
  }
  out.reserve(static_cast<size_t>(numel()));
  for_each_offset(*this, [&](size_t off) {
    out.push_back(static_cast<float>(element_as_double(storage->data() + off, dtype)));
  });
  return out;
}

std::vector<int64_t> ArchiveTensor::to_int64() const {
  check_view(*this);
  std::vector<int64_t> out;
  out.reserve(static_cast<size_t>(numel()));
  for_each_offset(*this, [&](size_t off) {
    if (dtype == TensorDType::kInt64) {
      int64_t v;
      std::memcpy(&v, storage->data() + off, 8);
      out.push_back(v);
    } else {
      // Saturating: a float outside int64's range (or NaN) converts without UB.
      const double x = element_as_double(storage->data() + off, dtype);
      out.push_back(x != x                        ? 0
                    : x >= 9.2233720368547758e18  ? INT64_MAX
                    : x <= -9.2233720368547758e18 ? INT64_MIN
                                                  : static_cast<int64_t>(x));
    }
  });
  return out;
}

const ArchiveTensor* StateDict::find(const std::string& name) const {
  for (const ArchiveTensor& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

StateDict read_torch_state_dict(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  return read_torch_state_dict(bytes.data(), bytes.size(), path);
}

StateDict read_torch_state_dict(const uint8_t* data, size_t size, const std::string& path) {
  ZipReader zip(data, size, path);
  // The archive folder is the first component of the data.pkl record's name.
  std::string prefix;
  bool found = false;
  for (const auto& [name, entry] : zip.entries()) {
    const size_t slash = name.find('/');
    if (slash != std::string::npos && name.substr(slash + 1) == "data.pkl") {
      if (found) {
        zip.corrupt("has two data.pkl records ('" + printable(prefix) + "data.pkl' and '" +
                    printable(name) + "'), torch.save writes one");
      }
      prefix = name.substr(0, slash + 1);
      found = true;
    }
  }
  if (!found) {
    const bool torchscript = zip.entries().count("constants.pkl") > 0;
    zip.fail(std::string("has no data.pkl record") +
             (torchscript ? "" : "; it is not a torch.save checkpoint"));
  }
  for (const auto& [name, entry] : zip.entries()) {
    if (name.rfind(prefix + "code/", 0) == 0 || name == prefix + "constants.pkl") {
      zip.fail(
          "is a TorchScript module, not a state_dict; save model.state_dict() with torch.save");
    }
  }
  const std::string pkl = zip.read(prefix + "data.pkl");
  Unpickler unpickler(pkl, zip, prefix, path);
  PyRef root = unpickler.run();
  if (root->kind != PyValue::kDict) {
    throw InvalidInputError(path +
                            ": the checkpoint holds a pickled object, not a state_dict; save "
                            "model.state_dict() with torch.save");
  }
  // A training checkpoint {"state_dict": {...}, "epoch": ...}: take the nested state dict.
  for (const auto& [key, value] : root->dict) {
    if (key->kind == PyValue::kStr && value->kind == PyValue::kDict &&
        (key->s == "state_dict" || key->s == "model_state_dict" || key->s == "model")) {
      root = value;
      break;
    }
  }
  StateDict out;
  std::unordered_set<std::string> names;
  for (const auto& [key, value] : root->dict) {
    if (key->kind != PyValue::kStr)
      throw InvalidInputError(path + ": a state_dict key is not a string");
    if (value->kind != PyValue::kTensor) {
      throw InvalidInputError(path + ": state_dict entry '" + printable(key->s) +
                              "' is not a tensor");
    }
    if (!names.insert(key->s).second) {
      throw InvalidInputError(path + ": state_dict has two entries named '" + printable(key->s) +
                              "'; " + kDamaged);
    }
    ArchiveTensor t = *value->tensor;
    t.name = key->s;
    const std::string problem = t.view_problem();
    if (!problem.empty()) {
      throw InvalidInputError(path + ": tensor '" + printable(t.name) + "' " + problem + "; " +
                              kDamaged);
    }
    const int64_t n = t.numel(),
                  stored = static_cast<int64_t>(t.storage->size() / dtype_size(t.dtype));
    if (n > stored && n > kMaxOverlappingElements) {
      throw InvalidInputError(
          path + ": tensor '" + printable(t.name) + "' views " + std::to_string(n) +
          " elements of a storage of " + std::to_string(stored) +
          " (an overlapping view this large is not a state_dict's); " + kDamaged);
    }
    out.tensors.push_back(std::move(t));
  }
  for (const auto& [name, entry] : zip.entries()) {
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rel = name.substr(prefix.size());
    if (rel == "data.pkl" || rel == "version" || rel == "byteorder" || rel.rfind("data/", 0) == 0 ||
        rel.rfind(".data/", 0) == 0) {
      continue;
    }
    out.extra_records[rel] = zip.read(name);
  }
  return out;
}

void write_torch_state_dict(const std::string& path, const StateDict& dict) {
  std::string pkl = "\x80\x02";
  pkl += "ccollections\nOrderedDict\n)R";
  pkl.push_back('(');
  ZipWriter zip;
  std::vector<std::string> storages;
  for (size_t k = 0; k < dict.tensors.size(); ++k) {
    const ArchiveTensor& t = dict.tensors[k];
    check_view(t);
    // Contiguous copy of the tensor's elements.
    std::string bytes;
    const size_t esize = dtype_size(t.dtype);
    bytes.reserve(static_cast<size_t>(t.numel()) * esize);
    for_each_offset(t, [&](size_t off) {
      bytes.append(reinterpret_cast<const char*>(t.storage->data() + off), esize);
    });
    std::vector<int64_t> strides(t.shape.size());
    int64_t s = 1;
    for (size_t d = t.shape.size(); d-- > 0;) {
      strides[d] = s;
      s *= t.shape[d];
    }
    pickle_str(pkl, t.name);
    pkl += "ctorch._utils\n_rebuild_tensor_v2\n";
    pkl += "((";
    pickle_str(pkl, "storage");
    pkl += std::string("ctorch\n") + storage_name(t.dtype) + "\n";
    pickle_str(pkl, std::to_string(k));
    pickle_str(pkl, "cpu");
    pickle_int(pkl, t.numel());
    pkl += "tQ";
    pickle_int(pkl, 0);
    pickle_int_tuple(pkl, t.shape);
    pickle_int_tuple(pkl, strides);
    pkl += "\x89";
    pkl += "ccollections\nOrderedDict\n)R";
    pkl += "tR";
    storages.push_back(std::move(bytes));
  }
  pkl += "u.";
  zip.add("archive/data.pkl", pkl);
  for (size_t k = 0; k < storages.size(); ++k)
    zip.add("archive/data/" + std::to_string(k), storages[k]);
  for (const auto& [name, data] : dict.extra_records) zip.add("archive/" + name, data);
  zip.add("archive/version", "3\n");
  const std::string bytes = zip.finish();
  write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace texsal
