#include "texsal/nn/torch_archive.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <unordered_map>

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

// Visits the elements of a strided tensor in C order, giving byte offsets into the storage.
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

class ZipReader {
 public:
  ZipReader(std::vector<uint8_t> bytes, std::string path)
      : bytes_(std::move(bytes)), path_(std::move(path)) {
    const size_t n = bytes_.size();
    if (n < 22) fail("too short to be a zip archive (truncated?)");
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
      if (z64 + 56 > n || rd32(&bytes_[z64]) != 0x06064b50) fail("bad zip64 directory");
      count = rd64(&bytes_[z64 + 32]);
      cd_offset = rd64(&bytes_[z64 + 48]);
    }
    size_t p = cd_offset;
    for (uint64_t e = 0; e < count; ++e) {
      if (p + 46 > n || rd32(&bytes_[p]) != 0x02014b50) fail("corrupt zip directory (truncated?)");
      const uint16_t method = rd16(&bytes_[p + 10]);
      uint64_t csize = rd32(&bytes_[p + 20]), usize = rd32(&bytes_[p + 24]);
      const uint16_t name_len = rd16(&bytes_[p + 28]), extra_len = rd16(&bytes_[p + 30]),
                     comment_len = rd16(&bytes_[p + 32]);
      uint64_t local = rd32(&bytes_[p + 42]);
      if (p + 46 + name_len + extra_len > n) fail("corrupt zip directory");
      std::string name(reinterpret_cast<const char*>(&bytes_[p + 46]), name_len);
      // zip64 extra field: the 0xffffffff fields follow in order usize, csize, offset.
      for (size_t x = p + 46 + name_len; x + 4 <= p + 46 + name_len + extra_len;) {
        const uint16_t id = rd16(&bytes_[x]), len = rd16(&bytes_[x + 2]);
        if (id == 1) {
          size_t q = x + 4;
          if (usize == 0xffffffffu && q + 8 <= x + 4 + len) {
            usize = rd64(&bytes_[q]);
            q += 8;
          }
          if (csize == 0xffffffffu && q + 8 <= x + 4 + len) {
            csize = rd64(&bytes_[q]);
            q += 8;
          }
          if (local == 0xffffffffu && q + 8 <= x + 4 + len) {
            local = rd64(&bytes_[q]);
          }
        }
        x += 4 + len;
      }
      if (method != 0)
        fail("record '" + name + "' is compressed; torch.save writes stored records");
      if (local + 30 > n || rd32(&bytes_[local]) != 0x04034b50)
        fail("corrupt zip record '" + name + "'");
      const uint64_t data = local + 30 + rd16(&bytes_[local + 26]) + rd16(&bytes_[local + 28]);
      if (data + usize > n)
        fail("record '" + name + "' runs past the end of the file (truncated?)");
      (void)csize;
      entries_[name] = {data, usize};
      p += 46 + name_len + extra_len + comment_len;
    }
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw InvalidInputError(path_ + ": " + what);
  }
  const std::unordered_map<std::string, ZipEntry>& entries() const { return entries_; }
  std::string read(const std::string& name) const {
    auto it = entries_.find(name);
    if (it == entries_.end()) fail("missing record '" + name + "'");
    return std::string(reinterpret_cast<const char*>(&bytes_[it->second.data_offset]),
                       it->second.size);
  }
  bool has(const std::string& name) const { return entries_.count(name) > 0; }

 private:
  std::vector<uint8_t> bytes_;
  std::string path_;
  std::unordered_map<std::string, ZipEntry> entries_;
};

// ------------------------------------------------------------------------------------------
// Unpickler for what torch.save emits (protocol 2; a few protocol 3/4 opcodes for robustness).

struct PyValue;
using PyRef = std::shared_ptr<PyValue>;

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
  ArchiveTensor tensor;
};

PyRef make(PyValue::Kind k) {
  auto v = std::make_shared<PyValue>();
  v->kind = k;
  return v;
}

class Unpickler {
 public:
  Unpickler(const std::string& data, const ZipReader& zip, std::string prefix, std::string path)
      : data_(data), zip_(zip), prefix_(std::move(prefix)), path_(std::move(path)) {}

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
          stack_.push_back(make(PyValue::kTuple));
          break;
        case ']':
          stack_.push_back(make(PyValue::kList));
          break;
        case '}':
          stack_.push_back(make(PyValue::kDict));
          break;
        case 'N':
          stack_.push_back(make(PyValue::kNone));
          break;
        case 0x88:
        case 0x89: {  // NEWTRUE / NEWFALSE
          auto v = make(PyValue::kBool);
          v->i = op == 0x88;
          stack_.push_back(v);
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
        case 0x8a: {  // LONG1
          const uint8_t n = byte();
          const uint8_t* p = take(n);
          if (n > 8) fail("integer too large");
          int64_t v = 0;
          for (int k = n - 1; k >= 0; --k) v = (v << 8) | p[k];
          if (n > 0 && n < 8 && (p[n - 1] & 0x80)) v -= int64_t{1} << (8 * n);
          push_int(v);
          break;
        }
        case 'G': {  // BINFLOAT, big endian
          const uint8_t* p = take(8);
          uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | p[k];
          auto v = make(PyValue::kFloat);
          std::memcpy(&v->f, &bits, 8);
          stack_.push_back(v);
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
        case 'c': {  // GLOBAL module\nname\n
          auto v = make(PyValue::kGlobal);
          const std::string module = line();  // two statements: operand order is unspecified
          v->s = module + "." + line();
          stack_.push_back(v);
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          PyRef name = pop(), module = pop();
          auto v = make(PyValue::kGlobal);
          v->s = module->s + "." + name->s;
          stack_.push_back(v);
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
          auto v = make(PyValue::kTuple);
          v->items = pop_to_mark();
          stack_.push_back(v);
          break;
        }
        case 0x85:
        case 0x86:
        case 0x87: {
          const int n = op - 0x84;
          auto v = make(PyValue::kTuple);
          v->items.resize(n);
          for (int k = n - 1; k >= 0; --k) v->items[k] = pop();
          stack_.push_back(v);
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
          if (xs.size() % 2) fail("odd SETITEMS");
          PyRef d = dict_top();
          for (size_t k = 0; k < xs.size(); k += 2) d->dict.emplace_back(xs[k], xs[k + 1]);
          break;
        }
        case 'R':
        case 0x81: {  // REDUCE / NEWOBJ
          PyRef args = pop(), fn = pop();
          stack_.push_back(call(fn, args));
          break;
        }
        case 'Q':
          stack_.push_back(persistent_load(pop()));
          break;  // BINPERSID
        case 'b':
          pop();
          break;  // BUILD: state (OrderedDict._metadata) is not needed
        default: {
          char buf[8];
          std::snprintf(buf, sizeof buf, "0x%02x", op);
          fail(std::string("unsupported pickle opcode ") + buf + " at byte " +
               std::to_string(pos_ - 1) +
               "; texsal reads state_dict checkpoints written by torch.save");
        }
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InvalidInputError(path_ + ": " + what);
  }
  uint8_t byte() { return *take(1); }
  const uint8_t* take(uint64_t n) {
    if (pos_ + n > data_.size()) fail("data.pkl ends early (truncated checkpoint?)");
    const uint8_t* p = reinterpret_cast<const uint8_t*>(data_.data()) + pos_;
    pos_ += n;
    return p;
  }
  std::string line() {
    const size_t e = data_.find('\n', pos_);
    if (e == std::string::npos) fail("data.pkl ends early (truncated checkpoint?)");
    std::string s = data_.substr(pos_, e - pos_);
    pos_ = e + 1;
    return s;
  }
  void push_int(int64_t v) {
    auto x = make(PyValue::kInt);
    x->i = v;
    stack_.push_back(x);
  }
  void push_str(uint64_t n, PyValue::Kind k) {
    auto x = make(k);
    x->s.assign(reinterpret_cast<const char*>(take(n)), n);
    stack_.push_back(x);
  }
  void push_memo(uint64_t k) {
    auto it = memo_.find(k);
    if (it == memo_.end()) fail("bad memo reference in data.pkl");
    stack_.push_back(it->second);
  }
  PyRef top() {
    if (stack_.empty()) fail("malformed data.pkl (empty stack)");
    return stack_.back();
  }
  PyRef pop() {
    PyRef v = top();
    stack_.pop_back();
    if (!marks_.empty() && marks_.back() > stack_.size()) fail("malformed data.pkl (mark)");
    return v;
  }
  std::vector<PyRef> pop_to_mark() {
    if (marks_.empty()) fail("malformed data.pkl (no mark)");
    const size_t m = marks_.back();
    marks_.pop_back();
    if (m > stack_.size()) fail("malformed data.pkl (mark)");
    std::vector<PyRef> xs(stack_.begin() + static_cast<std::ptrdiff_t>(m), stack_.end());
    stack_.resize(m);
    return xs;
  }
  PyRef list_top() {
    PyRef l = top();
    if (l->kind != PyValue::kList) fail("malformed data.pkl (append to a non-list)");
    return l;
  }
  PyRef dict_top() {
    PyRef d = top();
    if (d->kind != PyValue::kDict) fail("malformed data.pkl (setitem on a non-dict)");
    return d;
  }
  static int64_t as_int(const PyRef& v, const Unpickler& self) {
    if (!v || (v->kind != PyValue::kInt && v->kind != PyValue::kBool))
      self.fail("expected an integer");
    return v->i;
  }
  std::vector<int64_t> int_tuple(const PyRef& v) const {
    if (!v || v->kind != PyValue::kTuple) fail("expected a tuple of sizes");
    std::vector<int64_t> out;
    for (const PyRef& x : v->items) out.push_back(as_int(x, *this));
    return out;
  }

  PyRef persistent_load(const PyRef& pid) {
    if (pid->kind != PyValue::kTuple || pid->items.size() < 5 || pid->items[0]->s != "storage") {
      fail("unsupported persistent id in data.pkl");
    }
    const std::string& type = pid->items[1]->s;  // "torch.FloatStorage"
    const std::string key = pid->items[2]->s;
    auto v = make(PyValue::kStorage);
    bool known = false;
    for (const auto& [name, dtype] : kStorageTypes) {
      if (type == std::string("torch.") + name) {
        v->dtype = dtype;
        known = true;
      }
    }
    if (!known) fail("unsupported storage type '" + type + "'");
    auto it = storages_.find(key);
    if (it == storages_.end()) {
      const std::string record = prefix_ + "data/" + key;
      std::string raw = zip_.read(record);
      const int64_t numel = as_int(pid->items[4], *this);
      if (static_cast<uint64_t>(raw.size()) < static_cast<uint64_t>(numel) * dtype_size(v->dtype)) {
        fail("storage record '" + record + "' is shorter than its " + std::to_string(numel) +
             " elements");
      }
      it = storages_
               .emplace(key, std::make_shared<const std::vector<uint8_t>>(raw.begin(), raw.end()))
               .first;
    }
    v->bytes = it->second;
    return v;
  }

  PyRef call(const PyRef& fn, const PyRef& args) {
    if (fn->kind != PyValue::kGlobal) fail("malformed data.pkl (call of a non-global)");
    const std::string& name = fn->s;
    if (name == "collections.OrderedDict" || name == "builtins.dict") return make(PyValue::kDict);
    if (name == "torch._utils._rebuild_tensor_v2" || name == "torch._utils._rebuild_tensor") {
      if (args->kind != PyValue::kTuple || args->items.size() < 4 ||
          args->items[0]->kind != PyValue::kStorage) {
        fail("malformed tensor in data.pkl");
      }
      auto t = make(PyValue::kTensor);
      const PyRef& st = args->items[0];
      t->tensor.dtype = st->dtype;
      t->tensor.storage = st->bytes;
      t->tensor.storage_offset = as_int(args->items[1], *this);
      t->tensor.shape = int_tuple(args->items[2]);
      t->tensor.strides = int_tuple(args->items[3]);
      if (t->tensor.shape.size() != t->tensor.strides.size())
        fail("tensor sizes and strides differ in rank");
      // Bounds: the largest element offset must lie inside the storage.
      int64_t last = t->tensor.storage_offset;
      for (size_t d = 0; d < t->tensor.shape.size(); ++d) {
        if (t->tensor.shape[d] < 0 || t->tensor.strides[d] < 0)
          fail("negative tensor size or stride");
        if (t->tensor.shape[d] == 0) last = -1;
        if (last >= 0) last += (t->tensor.shape[d] - 1) * t->tensor.strides[d];
      }
      if (last >= 0 &&
          static_cast<uint64_t>(last + 1) * dtype_size(st->dtype) > st->bytes->size()) {
        fail("a tensor reaches past the end of its storage");
      }
      return t;
    }
    if (name == "torch.jit._pickle.restore_type_tag") {  // torch::pickle_save's typed containers
      if (args->kind != PyValue::kTuple || args->items.empty()) fail("malformed type tag");
      return args->items[0];
    }
    if (name == "torch._utils._rebuild_parameter") {
      if (args->kind != PyValue::kTuple || args->items.empty()) fail("malformed parameter");
      return args->items[0];
    }
    fail("unsupported object '" + name +
         "' in the checkpoint; texsal reads state_dict checkpoints "
         "(torch.save(model.state_dict()))");
  }

  const std::string& data_;
  const ZipReader& zip_;
  std::string prefix_;
  std::string path_;
  size_t pos_ = 0;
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
  for (int64_t s : shape) n *= s;
  return n;
}

bool ArchiveTensor::is_contiguous() const {
  int64_t expected = 1;
  for (size_t d = shape.size(); d-- > 0;) {
    if (shape[d] != 1 && strides[d] != expected) return false;
    expected *= shape[d];
  }
  return true;
}

std::vector<float> ArchiveTensor::to_float() const {
  std::vector<float> out;
  if (dtype == TensorDType::kFloat32 && is_contiguous()) {  // the common case: one copy
    out.resize(static_cast<size_t>(numel()));
    if (!out.empty()) std::memcpy(out.data(), storage->data() + storage_offset * 4, out.size() * 4);
    return out;
  }
  out.reserve(static_cast<size_t>(numel()));
  for_each_offset(*this, [&](size_t off) {
    out.push_back(static_cast<float>(element_as_double(storage->data() + off, dtype)));
  });
  return out;
}

std::vector<int64_t> ArchiveTensor::to_int64() const {
  std::vector<int64_t> out;
  out.reserve(static_cast<size_t>(numel()));
  for_each_offset(*this, [&](size_t off) {
    if (dtype == TensorDType::kInt64) {
      int64_t v;
      std::memcpy(&v, storage->data() + off, 8);
      out.push_back(v);
    } else {
      out.push_back(static_cast<int64_t>(element_as_double(storage->data() + off, dtype)));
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
  ZipReader zip(read_file_bytes(path), path);
  // The archive folder is the first component of the data.pkl record's name.
  std::string prefix;
  bool found = false;
  for (const auto& [name, entry] : zip.entries()) {
    const size_t slash = name.find('/');
    if (slash != std::string::npos && name.substr(slash + 1) == "data.pkl") {
      prefix = name.substr(0, slash + 1);
      found = true;
      break;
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
  for (const auto& [key, value] : root->dict) {
    if (key->kind != PyValue::kStr)
      throw InvalidInputError(path + ": a state_dict key is not a string");
    if (value->kind != PyValue::kTensor) {
      throw InvalidInputError(path + ": state_dict entry '" + key->s + "' is not a tensor");
    }
    ArchiveTensor t = value->tensor;
    t.name = key->s;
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
