// The checkpoint reader (torch_archive.h) on malformed files: every one raises InvalidInputError
// with one line naming the file and the problem, through the library and through
// `texsal predict --weights`, never a signal. The malformed archives are built here from a
// well-formed one (a state dict pickled as torch.save writes it, zipped with stored records), so
// that each differs from a readable file in one field.
#include "texsal/nn/torch_archive.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/nn/network_config.h"

namespace texsal {
namespace {

// ---- Pickle pieces, as torch.save (protocol 2) and texsal's writer emit them.

std::string le(uint64_t v, int bytes) {
  std::string s;
  for (int k = 0; k < bytes; ++k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
  return s;
}
std::string J(int32_t v) {  // BININT
  return "J" + le(static_cast<uint32_t>(v), 4);
}
std::string L8(int64_t v) {  // LONG1 of 8 bytes
  return std::string("\x8a\x08", 2) + le(static_cast<uint64_t>(v), 8);
}
std::string X(const std::string& s) {  // BINUNICODE
  return "X" + le(s.size(), 4) + s;
}
std::string tuple(const std::vector<std::string>& xs) {
  if (xs.empty()) return ")";
  std::string s = "(";
  for (const std::string& x : xs) s += x;
  return s + "t";
}

/// One tensor of a pickled state dict, each field as pickle opcodes.
struct PickledTensor {
  std::string storage_type = "FloatStorage";
  std::string key = "0";
  std::string numel = J(6);
  std::string offset = J(0);
  std::string sizes = tuple({J(2), J(3)});
  std::string strides = tuple({J(3), J(1)});
};

/// data.pkl of OrderedDict{"module.w": tensor}, opcode for opcode as torch.save writes it.
std::string state_dict_pkl(const PickledTensor& t) {
  return std::string("\x80\x02", 2) + "ccollections\nOrderedDict\n)R(" + X("module.w") +
         "ctorch._utils\n_rebuild_tensor_v2\n((" + X("storage") + "ctorch\n" + t.storage_type +
         "\n" + X(t.key) + X("cpu") + t.numel + "tQ" + t.offset + t.sizes + t.strides + "\x89" +
         "ccollections\nOrderedDict\n)RtRu.";
}

uint32_t crc32(const std::string& s) {
  uint32_t c = 0xffffffffu;
  for (unsigned char ch : s) {
    c ^= ch;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xffffffffu;
}

struct Record {
  std::string name, data;
};

/// A zip archive of stored records, as torch.save writes it (without the alignment padding).
/// `method` is written into every record (0 = stored).
std::string zip(const std::vector<Record>& records, uint16_t method = 0) {
  std::string out, cd;
  for (const Record& r : records) {
    const std::string sizes = le(crc32(r.data), 4) + le(r.data.size(), 4) + le(r.data.size(), 4);
    const std::string common = le(0, 2) + le(method, 2) + le(0, 4) + sizes + le(r.name.size(), 2);
    cd += le(0x02014b50, 4) + le(20, 2) + le(20, 2) + common + le(0, 2) + le(0, 2) + le(0, 2) +
          le(0, 2) + le(0, 4) + le(out.size(), 4) + r.name;
    out += le(0x04034b50, 4) + le(20, 2) + common + le(0, 2) + r.name + r.data;
  }
  const size_t cd_offset = out.size();
  out += cd;
  out += le(0x06054b50, 4) + le(0, 4) + le(records.size(), 2) + le(records.size(), 2) +
         le(cd.size(), 4) + le(cd_offset, 4) + le(0, 2);
  return out;
}

/// The six float32 values 0..5 (24 bytes).
std::string floats_0_to_5() {
  std::string s;
  for (int i = 0; i < 6; ++i) {
    const float v = static_cast<float>(i);
    s.append(reinterpret_cast<const char*>(&v), 4);
  }
  return s;
}

std::string checkpoint(const PickledTensor& t, const std::string& storage = floats_0_to_5()) {
  return zip({{"archive/data.pkl", state_dict_pkl(t)},
              {"archive/data/0", storage},
              {"archive/version", "3\n"}});
}
std::string checkpoint_with_pkl(const std::string& pkl) {
  return zip(
      {{"archive/data.pkl", pkl}, {"archive/data/0", floats_0_to_5()}, {"archive/version", "3\n"}});
}

StateDict read(const std::string& bytes, const std::string& name = "bad.pt") {
  return read_torch_state_dict(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), name);
}

/// The message of the InvalidInputError that reading `bytes` throws ("" and a test failure if
/// it throws something else or nothing).
std::string read_error(const std::string& bytes, const std::string& name = "bad.pt") {
  try {
    const StateDict d = read(bytes, name);
    for (const ArchiveTensor& t : d.tensors) (void)t.to_float();
    ADD_FAILURE() << name << ": read without an error";
  } catch (const InvalidInputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << name << ": not an InvalidInputError: " << e.what();
  }
  return "";
}

void put32(std::string& b, size_t at, uint32_t v) {
  b.replace(at, 4, le(v, 4));
}
size_t eocd_of(const std::string& b) {
  return b.size() - 22;
}
size_t cd_of(const std::string& b) {
  const size_t e = eocd_of(b);
  uint32_t v = 0;
  for (int k = 4; k-- > 0;) v = (v << 8) | static_cast<unsigned char>(b[e + 16 + k]);
  return v;
}

/// A malformed checkpoint and what its error message must say.
struct Bad {
  std::string name;
  std::string bytes;
  std::string says;
};

/// One malformed checkpoint per hole the reader closes.
std::vector<Bad> bad_checkpoints() {
  std::vector<Bad> bad;
  auto tensor = [&](const std::string& name, PickledTensor t, const std::string& says,
                    const std::string& storage = floats_0_to_5()) {
    bad.push_back({name, checkpoint(t, storage), says});
  };
  PickledTensor t;
  t.offset = J(-1);
  tensor("negative_offset", t, "tensor 'module.w' has a negative storage offset (-1)");
  t = {};
  t.offset = J(1);  // 6 elements from offset 1 of 6
  tensor("offset_one_past", t, "reaches element 6 (storage offset 1, sizes [2,3], strides [3,1])");
  t.offset = J(0x7fffffff);
  tensor("huge_offset", t, "reaches element 2147483652 (storage offset 2147483647");
  t.offset = L8(INT64_MAX - 2);  // + 5 for the last element overflows
  tensor("offset_overflows", t, "whose element offsets overflow int64");
  t = {};
  t.sizes = tuple({J(-2), J(3)});
  tensor("negative_size", t, "has a negative size: [-2,3]");
  t = {};
  t.strides = tuple({J(-3), J(1)});
  tensor("negative_stride", t, "has a negative stride: [-3,1]");
  t = {};
  t.sizes = tuple({L8(int64_t{1} << 40), L8(int64_t{1} << 40)});
  tensor("numel_overflows", t, "sizes [1099511627776,1099511627776] whose product overflows int64");
  t = {};
  t.sizes = tuple({J(3)});
  t.strides = tuple({L8(int64_t{1} << 62)});  // 2 * 2^62 overflows
  tensor("stride_overflows", t, "strides [4611686018427387904] whose element offsets overflow");
  t = {};
  t.strides = tuple({J(1)});
  tensor("rank_mismatch", t, "has 2 sizes but 1 strides");
  t = {};
  t.sizes = tuple({L8(int64_t{1} << 40)});
  t.strides = tuple({J(0)});
  tensor("huge_stride0_view", t, "views 1099511627776 elements of a storage of 6");
  t = {};
  t.numel = L8(int64_t{1} << 62);  // * 4 bytes overflows
  tensor("storage_numel_overflows", t,
         "storage record 'archive/data/0' has 24 bytes, not the 4611686018427387904 float32");
  t.numel = J(-1);
  tensor("storage_numel_negative", t, "has 24 bytes, not the -1 float32 elements");
  t = {};
  tensor("short_storage", t, "storage record 'archive/data/0' has 20 bytes, not the 6 float32",
         floats_0_to_5().substr(0, 20));
  t.storage_type = "DoubleStorage";  // 6 doubles need 48 bytes
  tensor("storage_dtype_mismatch", t, "has 24 bytes, not the 6 float64 elements");
  t = {};
  t.key = "7";
  tensor("missing_storage", t, "record 'archive/data/7' is missing");
  t = {};
  t.storage_type = "ComplexFloatStorage";
  tensor("unknown_storage_type", t, "unsupported storage type 'torch.ComplexFloatStorage'");

  // data.pkl itself.
  const std::string good_pkl = state_dict_pkl({});
  bad.push_back({"truncated_pickle", checkpoint_with_pkl(good_pkl.substr(0, good_pkl.size() / 2)),
                 "data.pkl ends inside"});
  bad.push_back({"pickle_without_stop",
                 checkpoint_with_pkl(good_pkl.substr(0, good_pkl.size() - 1)), "data.pkl ends"});
  std::string garbage = "\x80\x02";
  std::mt19937 rng(7);
  for (int i = 0; i < 64; ++i) garbage.push_back(static_cast<char>(rng() % 256));
  bad.push_back({"garbage_pickle", checkpoint_with_pkl(garbage), "data.pkl"});
  bad.push_back({"unknown_opcode", checkpoint_with_pkl(std::string("\x80\x02\xff.", 4)),
                 "unsupported pickle opcode 0xff at byte 2 of data.pkl"});
  bad.push_back({"stack_underflow", checkpoint_with_pkl(std::string("\x80\x02.", 3)),
                 "data.pkl takes a value from an empty stack"});
  bad.push_back({"pop_below_mark", checkpoint_with_pkl(std::string("\x80\x02}N(Ns.", 8)),
                 "data.pkl takes a value from below a mark"});
  bad.push_back({"memo_out_of_range", checkpoint_with_pkl(std::string("\x80\x02Nq\x00h\x05.", 8)),
                 "data.pkl refers to memo entry 5, which was never stored"});
  bad.push_back(
      {"huge_binunicode8",
       checkpoint_with_pkl(std::string("\x80\x02\x8d", 3) + le(~uint64_t{0} - 4, 8) + "."),
       "data.pkl ends inside an item at byte 11"});
  bad.push_back({"huge_binunicode",
                 checkpoint_with_pkl(std::string("\x80\x02X", 3) + le(0xffffffffu, 4) + "."),
                 "data.pkl ends inside an item at byte 7"});
  bad.push_back({"huge_binbytes",
                 checkpoint_with_pkl(std::string("\x80\x02"
                                                 "B",
                                                 3) +
                                     le(0xfffffff0u, 4) + "."),
                 "data.pkl ends inside an item"});
  // A global whose name holds an escape sequence is quoted, on one line.
  bad.push_back({"control_chars_in_global",
                 checkpoint_with_pkl(std::string("\x80\x02"
                                                 "cos\nsys\x1b[2Jtem\n)R.",
                                                 20)),
                 "unsupported object 'os.sys\\x1b[2Jtem'"});
  // 100000 nested tuples and a list holding itself: neither recursion nor leaks, just not a dict.
  bad.push_back({"deep_nesting",
                 checkpoint_with_pkl("\x80\x02N" + std::string(100000, '\x85') + "."),
                 "the checkpoint holds a pickled object, not a state_dict"});
  bad.push_back({"self_append",
                 checkpoint_with_pkl(std::string("\x80\x02]q\x00h\x00"
                                                 "a.",
                                                 9)),
                 "the checkpoint holds a pickled object, not a state_dict"});
  bad.push_back({"duplicate_key",
                 checkpoint_with_pkl(std::string("\x80\x02}(", 4) +
                                     state_dict_pkl({}).substr(30, good_pkl.size() - 32) +
                                     state_dict_pkl({}).substr(30, good_pkl.size() - 32) + "u."),
                 "state_dict has two entries named 'module.w'"});

  // The zip structure.
  const std::string good = checkpoint({});
  bad.push_back({"empty_file", "", "is too short to be a zip archive"});
  for (size_t cut : {size_t{21}, size_t{100}, good.size() / 2, good.size() - 1}) {
    bad.push_back({"cut_at_" + std::to_string(cut), good.substr(0, cut), "truncated"});
  }
  std::string b = good;
  put32(b, eocd_of(b) + 16, 0x7fffff00);  // directory offset past the end
  bad.push_back({"directory_outside", b, "zip directory entry 0 of 3 is missing or lies outside"});
  b = good;
  put32(b, cd_of(b) + 20, 0x7ffffff0);  // data.pkl's sizes run past the end
  put32(b, cd_of(b) + 24, 0x7ffffff0);
  bad.push_back({"record_past_end", b, "record 'archive/data.pkl' (2147483632 bytes) runs past"});
  b = good;
  put32(b, cd_of(b) + 20, 0xffffffffu);  // stored but csize != usize
  bad.push_back({"sizes_disagree", b, "has a compressed size (4294967295) other than its size"});
  b = good;
  put32(b, cd_of(b) + 42, 0xfffffff0u);  // local header offset past the end
  bad.push_back({"local_header_outside", b,
                 "zip record 'archive/data.pkl' has no local header where the directory says"});
  b = good;
  // A zip64 locator whose end-of-directory offset wraps when 56 is added.
  const size_t e = eocd_of(b);
  b = b.substr(0, e) + le(0x07064b50, 4) + le(0, 4) + le(~uint64_t{0} - 8, 8) + le(1, 4) +
      b.substr(e);
  put32(b, b.size() - 22 + 16, 0xffffffffu);
  bad.push_back({"zip64_offset_wraps", b, "zip64 end of directory record is missing or lies"});
  bad.push_back({"compressed_record",
                 zip({{"archive/data.pkl", state_dict_pkl({})}, {"archive/data/0", "x"}}, 8),
                 "record 'archive/data.pkl' is compressed; torch.save writes stored records"});
  bad.push_back({"duplicate_record",
                 zip({{"archive/data.pkl", state_dict_pkl({})},
                      {"archive/data/0", floats_0_to_5()},
                      {"archive/data/0", floats_0_to_5()}}),
                 "has two zip records named 'archive/data/0'"});
  bad.push_back({"two_data_pkl",
                 zip({{"a/data.pkl", state_dict_pkl({})}, {"b/data.pkl", state_dict_pkl({})}}),
                 "has two data.pkl records"});
  bad.push_back({"no_data_pkl", zip({{"archive/data/0", floats_0_to_5()}}),
                 "has no data.pkl record; it is not a torch.save checkpoint"});
  return bad;
}

TEST(CheckpointReader, TheWellFormedBaseReadsWithItsValues) {
  // The malformed files below differ from these in one field: these must read.
  const StateDict d = read(checkpoint({}));
  ASSERT_EQ(d.tensors.size(), 1u);
  EXPECT_EQ(d.tensors[0].name, "module.w");
  EXPECT_EQ(d.tensors[0].shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(d.tensors[0].to_float(), (std::vector<float>{0, 1, 2, 3, 4, 5}));

  PickledTensor transposed;  // a non-contiguous view: (3, 2) with strides (1, 3)
  transposed.sizes = tuple({J(3), J(2)});
  transposed.strides = tuple({J(1), J(3)});
  const StateDict t = read(checkpoint(transposed));
  EXPECT_FALSE(t.tensors[0].is_contiguous());
  EXPECT_EQ(t.tensors[0].to_float(), (std::vector<float>{0, 3, 1, 4, 2, 5}));
  EXPECT_EQ(t.tensors[0].to_int64(), (std::vector<int64_t>{0, 3, 1, 4, 2, 5}));

  PickledTensor tail;  // the last element exactly: offset 5 of 6, one element
  tail.offset = J(5);
  tail.sizes = tuple({J(1)});
  tail.strides = tuple({J(1)});
  EXPECT_EQ(read(checkpoint(tail)).tensors[0].to_float(), (std::vector<float>{5}));

  PickledTensor broadcast;  // stride 0 (an expand()): 4 copies of element 2
  broadcast.offset = J(2);
  broadcast.sizes = tuple({J(4)});
  broadcast.strides = tuple({J(0)});
  EXPECT_EQ(read(checkpoint(broadcast)).tensors[0].to_float(), (std::vector<float>{2, 2, 2, 2}));

  PickledTensor empty;  // no element: offset and strides are not used
  empty.offset = J(1000);
  empty.sizes = tuple({J(0), L8(int64_t{1} << 40)});
  empty.strides = tuple({J(1), J(1)});
  EXPECT_TRUE(read(checkpoint(empty)).tensors[0].to_float().empty());
}

TEST(CheckpointReader, ATrainingCheckpointYieldsItsNestedStateDict) {
  // {"epoch": 3, "state_dict": OrderedDict{...}}: the state dict inside is the one read.
  const std::string pkl = state_dict_pkl({});
  const std::string inner = pkl.substr(2, pkl.size() - 3);  // without PROTO and STOP
  const StateDict d = read(checkpoint_with_pkl(std::string("\x80\x02}(", 4) + X("epoch") + J(3) +
                                               X("state_dict") + inner + "u."));
  ASSERT_EQ(d.tensors.size(), 1u);
  EXPECT_EQ(d.tensors[0].name, "module.w");
  EXPECT_EQ(d.tensors[0].to_float()[4], 4.f);
}

TEST(CheckpointReader, APickleOfMillionsOfObjectsIsRefused) {
  // 2^20 + 1 Nones: more objects than any state dict, refused before memory runs out.
  const std::string pkl = "\x80\x02" + std::string((1 << 20) + 1, 'N') + ".";
  EXPECT_NE(read_error(checkpoint_with_pkl(pkl)).find("data.pkl creates more than 1048576 objects"),
            std::string::npos);
}

TEST(CheckpointReader, TheFuzzSeedsAreValidCheckpoints) {
  // fuzz/seeds/checkpoint, written by fuzz/make_checkpoint_seeds.cpp with texsal's writer (and
  // checked by Python's zipfile and pickletools).
  const std::string dir = std::string(TEXSAL_SOURCE_DIR) + "/fuzz/seeds/checkpoint/";
  const StateDict m = read_torch_state_dict(dir + "module_prefix.pt");
  ASSERT_EQ(m.tensors.size(), 3u);
  EXPECT_EQ(m.tensors[0].name, "module.conv.weight");
  EXPECT_EQ(m.tensors[0].shape, (std::vector<int64_t>{4, 3, 1}));
  EXPECT_EQ(m.tensors[0].to_float()[11], 1.75f);  // 0.25 * 11 - 1
  EXPECT_EQ(m.tensors[2].dtype, TensorDType::kInt64);
  EXPECT_TRUE(m.tensors[2].shape.empty());
  EXPECT_EQ(read_torch_state_dict(dir + "dtypes.pt").tensors.size(), 8u);
  const StateDict t = read_torch_state_dict(dir + "transposed.pt");
  ASSERT_EQ(t.tensors.size(), 1u);
  EXPECT_EQ(t.tensors[0].dtype, TensorDType::kFloat64);
  EXPECT_FALSE(t.tensors[0].is_contiguous());
  EXPECT_EQ(t.tensors[0].to_float(), (std::vector<float>{-2, -0.5f, -1.5f, 0, -1, 0.5f}));
  EXPECT_EQ(read_torch_state_dict(dir + "extra_record.pt").extra_records.count("texsal.json"), 1u);
  // zip64 form: sizes and offsets from the zip64 extra fields and end of directory record.
  const StateDict z = read_torch_state_dict(dir + "zip64.pt");
  ASSERT_EQ(z.tensors.size(), 1u);
  EXPECT_EQ(z.tensors[0].to_float(), (std::vector<float>{-1, -0.75f, -0.5f, -0.25f, 0, 0.25f}));
}

TEST(CheckpointReader, EveryMalformedFileThrowsOneLineNamingFileAndProblem) {
  for (const Bad& b : bad_checkpoints()) {
    const std::string msg = read_error(b.bytes, b.name + ".pt");
    EXPECT_EQ(msg.rfind(b.name + ".pt: ", 0), 0u) << b.name << ": " << msg;
    EXPECT_NE(msg.find(b.says), std::string::npos) << b.name << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << b.name << ": " << msg;
  }
}

TEST(CheckpointReader, DamagedFilesSayHowToFixThem) {
  const std::string msg = read_error(checkpoint_with_pkl(std::string("\x80\x02.", 3)));
  EXPECT_NE(msg.find("download it again, or re-save it with torch.save(model.state_dict())"),
            std::string::npos)
      << msg;
}

TEST(CheckpointReader, EveryPrefixOfAValidFileIsAnError) {
  // Cut at every byte: each prefix is refused cleanly (no crash, no other exception).
  const std::string good = checkpoint({});
  for (size_t n = 0; n < good.size(); ++n) {
    EXPECT_NE(read_error(good.substr(0, n)), "") << "cut at " << n;
  }
  // And every prefix of data.pkl inside an otherwise valid archive.
  const std::string pkl = state_dict_pkl({});
  for (size_t n = 0; n < pkl.size(); ++n) {
    EXPECT_NE(read_error(checkpoint_with_pkl(pkl.substr(0, n))).find("data.pkl"), std::string::npos)
        << "data.pkl cut at " << n;
  }
}

TEST(CheckpointReader, ThePublishedCheckpointCutShortIsAnError) {
  const std::string bytes = test::read_text(test::reference_file("weights.pt"));
  ASSERT_GT(bytes.size(), 1000000u);
  EXPECT_EQ(read(bytes, "weights.pt").tensors.size(), 188u);
  for (size_t cut : {size_t{0}, size_t{30}, size_t{4096}, bytes.size() / 2, bytes.size() - 22,
                     bytes.size() - 1}) {
    const std::string msg = read_error(bytes.substr(0, cut), "weights.pt");
    EXPECT_NE(msg.find("weights.pt: "), std::string::npos) << cut << ": " << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << cut << ": " << msg;
  }
}

TEST(CheckpointReader, TensorsBuiltInMemoryAreCheckedToo) {
  ArchiveTensor t;
  t.name = "w";
  t.shape = {2};
  t.strides = {1};
  t.storage_offset = -4;
  t.storage = std::make_shared<const std::vector<uint8_t>>(8);
  EXPECT_NE(t.view_problem().find("negative storage offset (-4)"), std::string::npos);
  EXPECT_THROW(t.to_float(), InvalidInputError);
  EXPECT_THROW(t.to_int64(), InvalidInputError);
  EXPECT_THROW(write_torch_state_dict(test::temp_dir("ckpt") + "/w.pt", StateDict{{t}, {}}),
               InvalidInputError);
  t.storage_offset = 0;
  EXPECT_EQ(t.view_problem(), "");
  t.shape = {int64_t{1} << 62, 4};
  t.strides = {4, 1};
  EXPECT_THROW(t.numel(), InvalidInputError);
}

TEST(CheckpointReader, PredictRefusesEachMalformedFileWithOneLineAndExitCode1) {
  const std::string dir = test::temp_dir("ckpt-cli");
  const std::string mesh = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  // A representative of each kind (each run starts texsal-nn and LibTorch).
  const std::vector<std::string> picked = {
      "negative_offset", "huge_offset",     "numel_overflows",  "stride_overflows",
      "short_storage",   "missing_storage", "truncated_pickle", "garbage_pickle",
      "deep_nesting",    "cut_at_100",      "record_past_end",  "zip64_offset_wraps"};
  int ran = 0;
  for (const Bad& b : bad_checkpoints()) {
    if (std::find(picked.begin(), picked.end(), b.name) == picked.end()) continue;
    ++ran;
    const std::string weights = test::write_text(dir + "/" + b.name + ".pt", b.bytes);
    const std::string out = dir + "/" + b.name + ".csv";
    const test::RunResult r =
        test::run_texsal("predict '" + mesh + "' --weights '" + weights + "' -o '" + out + "'");
    EXPECT_EQ(r.exit_code, 1) << b.name << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << b.name << ": " << r.err;
    EXPECT_NE(r.err.find(weights + ": "), std::string::npos) << b.name << ": " << r.err;
    EXPECT_NE(r.err.find(b.says), std::string::npos) << b.name << ": " << r.err;
    EXPECT_FALSE(test::file_exists(out)) << b.name;
  }
  EXPECT_EQ(ran, static_cast<int>(picked.size()));
}

TEST(CheckpointReader, TheNetworkRecordOfACheckpointIsBoundedBeforeANetworkIsBuilt) {
  // texsal.json comes from the same untrusted file: sizes that would allocate gigabytes, or
  // values of the wrong type, are refused with one line naming the record.
  const std::string ctx = "w.pt: texsal.json";
  EXPECT_EQ(nn::NetworkConfig::from_json(R"({"num_kernel": 64})", ctx).num_kernel, 64);
  for (const char* bad : {R"({"num_kernel": 2000000000})", R"({"num_kernel": 0})",
                          R"({"width": 1e9})", R"({"depth": 100})", R"({"depth": "x"})",
                          R"({"stage": "colour"})", R"([1, 2])", R"({"bogus": 1})"}) {
    try {
      nn::NetworkConfig::from_json(bad, ctx);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InvalidInputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(ctx, 0), 0u) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace texsal
