// .npy / .npz reading and writing: round trips for every dtype, the header layout numpy uses,
// and a clear InputError naming the file for each kind of bad input.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "methods/motion/npy.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

// Hand-made .npy bytes: version major.0, a header dict, raw data (no padding rules enforced).
std::string MakeNpy(int major, const std::string& dict, const std::string& data) {
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(major);
  out += '\0';
  const std::string header = dict + "\n";
  if (major == 1) {
    const std::uint16_t n = static_cast<std::uint16_t>(header.size());
    out.append(reinterpret_cast<const char*>(&n), 2);
  } else {
    const std::uint32_t n = static_cast<std::uint32_t>(header.size());
    out.append(reinterpret_cast<const char*>(&n), 4);
  }
  return out + header + data;
}

template <typename T>
std::string Raw(std::initializer_list<T> values) {
  std::string out;
  for (T v : values) out.append(reinterpret_cast<const char*>(&v), sizeof(T));
  return out;
}

// Expects ParseNpy to throw an InputError whose message contains the name and `fragment`.
void ExpectParseError(const std::string& bytes, const std::string& fragment) {
  try {
    ParseNpy(bytes, "bad.npy");
    FAIL() << "no error; expected one containing '" << fragment << "'";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("bad.npy"), std::string::npos) << message;
    EXPECT_NE(message.find(fragment), std::string::npos) << message;
  }
}

NpyArray FloatArray(NpyDType dtype, std::vector<std::int64_t> shape, std::vector<double> values) {
  NpyArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.floats = std::move(values);
  return a;
}

NpyArray IntArray(NpyDType dtype, std::vector<std::int64_t> shape, std::vector<std::int64_t> values) {
  NpyArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.ints = std::move(values);
  return a;
}

void ExpectSameArray(const NpyArray& a, const NpyArray& b) {
  EXPECT_EQ(a.dtype, b.dtype);
  EXPECT_EQ(a.shape, b.shape);
  EXPECT_EQ(a.floats, b.floats);
  EXPECT_EQ(a.ints, b.ints);
  EXPECT_EQ(a.strings, b.strings);
}

NpyArray StringArray(std::vector<std::int64_t> shape, std::vector<std::string> values) {
  NpyArray a;
  a.dtype = NpyDType::kUnicode;
  a.shape = std::move(shape);
  a.strings = std::move(values);
  return a;
}

TEST(NpyFormat, RoundTripsEveryDtypeThroughAFile) {
  const std::string dir = test::TempDir();
  const std::vector<NpyArray> arrays = {
      FloatArray(NpyDType::kFloat32, {2, 3}, {0.5, -1.25, 3.0, 1e-3f, 65504.0, -0.0}),
      FloatArray(NpyDType::kFloat64, {3}, {3.141592653589793, -2.718281828459045, 1e300}),
      IntArray(NpyDType::kInt32, {2, 2}, {-2147483647 - 1, 2147483647, 0, -7}),
      IntArray(NpyDType::kInt64, {1, 2, 2}, {INT64_MIN, INT64_MAX, 12345678901234LL, -1}),
      IntArray(NpyDType::kUInt8, {4}, {0, 1, 128, 255}),
      IntArray(NpyDType::kInt8, {4}, {-128, -1, 0, 127}),
      IntArray(NpyDType::kBool, {2}, {1, 0}),
  };
  for (const NpyArray& array : arrays) {
    const std::string path = dir + "/a.npy";
    WriteNpy(path, array);
    const NpyArray back = ReadNpy(path);
    SCOPED_TRACE(NpyDescr(array.dtype));
    ExpectSameArray(array, back);
  }
}

TEST(NpyFormat, ScalarsAndEmptyAxes) {
  const NpyArray scalar = FloatArray(NpyDType::kFloat64, {}, {42.5});
  ExpectSameArray(scalar, ParseNpy(SerializeNpy(scalar), "scalar"));
  EXPECT_EQ(MatrixFromNpy(scalar).size(), 1);

  const NpyArray empty = FloatArray(NpyDType::kFloat32, {0, 263}, {});
  const NpyArray back = ParseNpy(SerializeNpy(empty), "empty");
  ExpectSameArray(empty, back);
  EXPECT_EQ(MatrixFromNpy(back).rows(), 0);
  EXPECT_EQ(MatrixFromNpy(back).cols(), 263);
}

TEST(NpyFormat, HeaderIsNumpyStyleAndDataIs64ByteAligned) {
  const NpyArray a = FloatArray(NpyDType::kFloat32, {170, 22, 3}, std::vector<double>(170 * 66, 1.0));
  const std::string bytes = SerializeNpy(a);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  std::uint16_t header_len;
  std::memcpy(&header_len, bytes.data() + 8, 2);
  EXPECT_EQ((10 + header_len) % 64, 0);
  EXPECT_EQ(bytes[10 + header_len - 1], '\n');
  EXPECT_NE(bytes.find("{'descr': '<f4', 'fortran_order': False, 'shape': (170, 22, 3), }"), std::string::npos);
  EXPECT_EQ(bytes.size(), 10u + header_len + 170 * 66 * 4);

  const NpyArray one_d = FloatArray(NpyDType::kFloat64, {3}, {1, 2, 3});
  EXPECT_NE(SerializeNpy(one_d).find("'shape': (3,)"), std::string::npos);
}

TEST(NpyFormat, WritesVersion2WhenTheHeaderDoesNotFitVersion1) {
  NpyArray a;
  a.dtype = NpyDType::kFloat64;
  a.shape.assign(30000, 1);  // "1, " x 30000: a header of about 90 kB
  a.floats = {7.0};
  const std::string bytes = SerializeNpy(a);
  EXPECT_EQ(bytes[6], '\x02');
  std::uint32_t header_len;
  std::memcpy(&header_len, bytes.data() + 8, 4);
  EXPECT_GT(header_len, 65535u);
  EXPECT_EQ((12 + header_len) % 64, 0u);
  ExpectSameArray(a, ParseNpy(bytes, "big-header"));
}

TEST(NpyFormat, ReadsVersions2And3AndOldStyleShapes) {
  const std::string data = Raw<double>({1.5, 2.5});
  for (int major : {1, 2, 3}) {
    const NpyArray a = ParseNpy(MakeNpy(major, "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", data), "v");
    EXPECT_EQ(a.shape, std::vector<std::int64_t>{2});
    EXPECT_EQ(a.floats, (std::vector<double>{1.5, 2.5}));
  }
  // Python 2 long literals, double quotes, no trailing comma, keys in another order.
  const NpyArray b = ParseNpy(MakeNpy(1, "{\"shape\": (1L, 2L), \"fortran_order\": False, \"descr\": \"<i4\"}", Raw<std::int32_t>({3, -4})), "v");
  EXPECT_EQ(b.shape, (std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(b.ints, (std::vector<std::int64_t>{3, -4}));
}

TEST(NpyFormat, ReadsTheRealSampleMean) {
  RFB_REQUIRE_EXTERNAL(path, "data/humanml3d_sample/Mean.npy");
  const NpyArray mean = ReadNpy(path);
  EXPECT_EQ(mean.dtype, NpyDType::kFloat32);
  EXPECT_EQ(mean.shape, std::vector<std::int64_t>{263});
  // Byte-identical re-serialisation: same header and data layout as numpy's own writer.
  EXPECT_EQ(SerializeNpy(mean), ReadFileToString(path));
}

TEST(NpyFormat, BadInputsAreInputErrorsNamingTheFile) {
  const std::string good_header = "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }";
  const std::string good = MakeNpy(1, good_header, Raw<double>({1, 2}));
  ExpectParseError(good.substr(0, good.size() - 3), "truncated");
  ExpectParseError(good.substr(0, 9), "truncated");
  ExpectParseError(good.substr(0, 30), "truncated");
  ExpectParseError(std::string("\x93NUMPX", 6) + good.substr(6), "bad magic");
  ExpectParseError("PK\x03\x04 not an npy", "bad magic");
  ExpectParseError("", "truncated");
  ExpectParseError(good + "xx", "size mismatch");
  ExpectParseError(MakeNpy(1, "{'descr': '>f8', 'fortran_order': False, 'shape': (2,), }", Raw<double>({1, 2})), "unsupported dtype '>f8'");
  ExpectParseError(MakeNpy(1, "{'descr': '|S4', 'fortran_order': False, 'shape': (1,), }", std::string(4, 'a')), "unsupported dtype '|S4'");
  ExpectParseError(MakeNpy(1, "{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", std::string(8, '\0')), "unsupported dtype '|O'");
  ExpectParseError(MakeNpy(1, "{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (1,), }", std::string(4, '\0')), "unsupported dtype");
  ExpectParseError(MakeNpy(1, "{'descr': '<f8', 'fortran_order': True, 'shape': (2,), }", Raw<double>({1, 2})), "expected C order");
  ExpectParseError(MakeNpy(4, good_header, Raw<double>({1, 2})), "version 4.0");
  ExpectParseError(MakeNpy(1, "{'descr': '<f8', 'shape': (2,), }", Raw<double>({1, 2})), "expected the keys");
  ExpectParseError(MakeNpy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (-2,), }", ""), "non-negative");
  ExpectParseError(MakeNpy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999, 99999999999), }", ""), "too large");
  // An empty array whose other dimensions overflow (a fuzzer find): rejected like numpy does.
  ExpectParseError(MakeNpy(1, "{'descr': '<i8', 'fortran_order': False, 'shape': (0, 99999999999, 99999999999), }", ""), "too large");

  // Through the file reader: the path is in the message.
  const std::string dir = test::TempDir();
  const std::string path = dir + "/cut.npy";
  WriteFileAtomically(path, good.substr(0, good.size() - 1));
  try {
    ReadNpy(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadNpy(dir + "/missing.npy"), InputError);
}

// --- '<U' string arrays.

// UTF-32LE bytes of three '<U5' elements, written out: "hüfte" (ü = U+00FC, 5 characters, no
// padding), "knee" (one NUL code point of padding), "" (all padding).
const std::string kHuefteKneeEmpty = std::string("h\0\0\0\xFC\0\0\0f\0\0\0t\0\0\0e\0\0\0", 20) +
                                     std::string("k\0\0\0n\0\0\0e\0\0\0e\0\0\0\0\0\0\0", 20) + std::string(20, '\0');

TEST(NpyStrings, ParsesAHandBuiltU5File) {
  const std::string dict = "{'descr': '<U5', 'fortran_order': False, 'shape': (3,), }";
  // numpy's layout for np.save(f, np.array(["hüfte", "knee", ""])): a 1.0 header padded with
  // spaces and a newline to 128 bytes (data 64-byte aligned), then the 60 data bytes.
  const std::string header = dict + std::string(117 - dict.size(), ' ') + "\n";
  const std::string file = std::string("\x93NUMPY\x01\x00\x76\x00", 10) + header + kHuefteKneeEmpty;
  ASSERT_EQ(file.size(), 128u + 60u);
  const NpyArray a = ParseNpy(file, "names.npy");
  EXPECT_EQ(a.dtype, NpyDType::kUnicode);
  EXPECT_EQ(a.shape, std::vector<std::int64_t>{3});
  EXPECT_EQ(a.strings, (std::vector<std::string>{"h\xC3\xBC" "fte", "knee", ""}));  // UTF-8
  EXPECT_TRUE(a.ints.empty());
  EXPECT_TRUE(a.floats.empty());
  // Writing the strings back gives the same bytes: width 5 from the longest, NUL padding.
  EXPECT_EQ(SerializeNpy(a), file);
}

TEST(NpyStrings, KeepsEmbeddedNulsAndDropsOnlyTrailingOnes) {
  // "a\0b" in '<U4': a, NUL, b, NUL padding.
  const NpyArray a = ParseNpy(MakeNpy(1, "{'descr': '<U4', 'fortran_order': False, 'shape': (1,), }",
                                      std::string("a\0\0\0\0\0\0\0b\0\0\0\0\0\0\0", 16)),
                              "nul.npy");
  EXPECT_EQ(a.strings, std::vector<std::string>{std::string("a\0b", 3)});
  EXPECT_EQ(ParseNpy(SerializeNpy(a), "again").strings, a.strings);
}

TEST(NpyStrings, RoundTripsThroughFilesAndNpz) {
  const std::string dir = test::TempDir();
  // 2-d (2, 3), ASCII, Latin-1, CJK (3-byte UTF-8) and a character beyond the BMP (4 bytes).
  const NpyArray names = StringArray({2, 3}, {"left_hip_pitch_joint", "h\xC3\xBC" "fte", "", "\xE8\x86\x9D",
                                              "\xF0\x9F\xA6\xBF leg", "x"});
  WriteNpy(dir + "/names.npy", names);
  const NpyArray back = ReadNpy(dir + "/names.npy");
  ExpectSameArray(names, back);
  const std::string bytes = ReadFileToString(dir + "/names.npy");
  EXPECT_NE(bytes.find("{'descr': '<U20', 'fortran_order': False, 'shape': (2, 3), }"), std::string::npos);
  EXPECT_EQ(bytes.size(), 128u + 6 * 20 * 4);
  // U+1F9BF as one UTF-32LE code point, not a surrogate pair.
  EXPECT_NE(bytes.find(std::string("\xBF\xF9\x01\x00 \0\0\0l\0\0\0", 12)), std::string::npos);

  // Scalars, empty arrays and all-empty strings: at least '<U1', as numpy writes.
  const NpyArray scalar = StringArray({}, {"pelvis"});
  ExpectSameArray(scalar, ParseNpy(SerializeNpy(scalar), "scalar"));
  const NpyArray none = StringArray({0}, {});
  EXPECT_NE(SerializeNpy(none).find("'<U1'"), std::string::npos);
  ExpectSameArray(none, ParseNpy(SerializeNpy(none), "none"));
  const NpyArray blanks = StringArray({2}, {"", ""});
  EXPECT_NE(SerializeNpy(blanks).find("'<U1'"), std::string::npos);
  ExpectSameArray(blanks, ParseNpy(SerializeNpy(blanks), "blanks"));

  std::map<std::string, NpyArray> arrays;
  arrays["names"] = names;
  arrays["fps"] = IntArray(NpyDType::kInt64, {1}, {50});
  WriteNpz(dir + "/mixed.npz", arrays, true);
  const auto npz = ReadNpz(dir + "/mixed.npz");
  ExpectSameArray(names, npz.at("names"));
}

TEST(NpyStrings, BadStringDataIsAnInputError) {
  auto u = [](const std::string& descr, const std::string& shape, const std::string& data) {
    return MakeNpy(1, "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }", data);
  };
  ExpectParseError(u(">U4", "(1,)", std::string(16, '\0')), "unsupported dtype '>U4' (big-endian");
  ExpectParseError(u("|U4", "(1,)", std::string(16, '\0')), "unsupported dtype '|U4'");
  ExpectParseError(u("<U", "(1,)", ""), "unsupported dtype '<U'");
  ExpectParseError(u("<U4x", "(1,)", std::string(16, '\0')), "unsupported dtype '<U4x'");
  ExpectParseError(u("<U0", "(1,)", ""), "'<U0'");
  // Data sizes that are not elements x 4 x width.
  ExpectParseError(u("<U2", "(1,)", std::string(7, '\0')), "truncated");
  ExpectParseError(u("<U2", "(1,)", std::string(9, '\0')), "size mismatch");
  ExpectParseError(u("<U5", "(3,)", kHuefteKneeEmpty.substr(0, 59)), "needs 60 data bytes");
  // Code points that are no characters: above U+10FFFF, a surrogate; the element is named.
  ExpectParseError(u("<U2", "(2,)", Raw<std::uint32_t>({'a', 0, 'b', 0x110000})), "element 1, character 1: invalid code point U+110000");
  ExpectParseError(u("<U1", "(1,)", Raw<std::uint32_t>({0xD800})), "invalid code point U+D800");
  ExpectParseError(u("<U1", "(1,)", Raw<std::uint32_t>({0xFFFFFFFF})), "invalid code point U+FFFFFFFF");
  // Absurd widths and sizes: an error, not an allocation or an overflow.
  ExpectParseError(u("<U99999999999", "(1,)", ""), "too large");
  ExpectParseError(u("<U99999999999999999999999999", "(1,)", ""), "too large");
  ExpectParseError(u("<U536870912", "(0,)", ""), "too large");
  ExpectParseError(u("<U536870911", "(99999999999,)", ""), "too large");
  ExpectParseError(u("<U536870911", "(0, 4294967296, 4294967296)", ""), "too large");
  // The widest accepted width still parses when no element is present.
  EXPECT_TRUE(ParseNpy(u("<U536870911", "(0, 2)", ""), "empty").strings.empty());
}

TEST(NpyStrings, TextIsNoNumberAndBadStringsAreNotWritten) {
  const NpyArray names = StringArray({2}, {"a", "b"});
  try {
    MatrixFromNpy(names, "motion.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("motion.npy: expected a numeric array, got strings"), std::string::npos) << e.what();
  }
  EXPECT_THROW(names.ValueAsDouble(0), InputError);
  EXPECT_THROW(NpyFromMatrix(RowMatrixXd::Zero(1, 2), NpyDType::kUnicode), std::invalid_argument);
  EXPECT_THROW(SerializeNpy(StringArray({3}, {"a", "b"})), std::invalid_argument);             // 2 values, 3 elements
  EXPECT_THROW(SerializeNpy(StringArray({1}, {"\xC3"})), std::invalid_argument);               // cut UTF-8
  EXPECT_THROW(SerializeNpy(StringArray({1}, {"\xED\xA0\x80"})), std::invalid_argument);       // a surrogate
  EXPECT_THROW(SerializeNpy(StringArray({1}, {"\xC1\x81"})), std::invalid_argument);            // overlong 'A'
  EXPECT_THROW(SerializeNpy(StringArray({1}, {std::string("ab\0", 3)})), std::invalid_argument);  // trailing NUL
}

TEST(NpyFormat, MatrixConversions) {
  RowMatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  const NpyArray a = NpyFromMatrix(m, NpyDType::kInt64, {2, 1, 3});
  EXPECT_EQ(a.ints, (std::vector<std::int64_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(MatrixFromNpy(a), m);
  EXPECT_THROW(NpyFromMatrix(m, NpyDType::kFloat32, {4}), std::invalid_argument);
  RowMatrixXd too_big(1, 1);
  too_big << 300;
  EXPECT_THROW(NpyFromMatrix(too_big, NpyDType::kUInt8), std::invalid_argument);
  const NpyArray f = NpyFromMatrix(m * 0.1, NpyDType::kFloat32);
  EXPECT_EQ(f.floats[0], static_cast<double>(0.1f));  // rounded to float32 on the way in
}

TEST(NpzFormat, RoundTripsStoredAndDeflatedMembers) {
  const std::string dir = test::TempDir();
  std::map<std::string, NpyArray> arrays;
  arrays["joints"] = FloatArray(NpyDType::kFloat32, {2, 2, 3}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
  arrays["fps"] = FloatArray(NpyDType::kFloat64, {}, {20.0});
  arrays["ids"] = IntArray(NpyDType::kInt64, {3}, {1, 2, 3});
  for (bool compress : {false, true}) {
    const std::string path = dir + (compress ? "/deflated.npz" : "/stored.npz");
    WriteNpz(path, arrays, compress);
    const auto back = ReadNpz(path);
    ASSERT_EQ(back.size(), arrays.size());
    for (const auto& [key, array] : arrays) ExpectSameArray(array, back.at(key));
  }
  // Deterministic bytes for identical input.
  WriteNpz(dir + "/again.npz", arrays, true);
  EXPECT_EQ(ReadFileToString(dir + "/deflated.npz"), ReadFileToString(dir + "/again.npz"));
  // An empty archive is still a valid file.
  WriteNpz(dir + "/empty.npz", {}, true);
  EXPECT_TRUE(ReadNpz(dir + "/empty.npz").empty());
  // No temporary files left behind.
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
}

TEST(NpzFormat, BadArchivesAreInputErrors) {
  const std::string dir = test::TempDir();
  WriteFileAtomically(dir + "/not_a_zip.npz", "hello");
  try {
    ReadNpz(dir + "/not_a_zip.npz");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not_a_zip.npz"), std::string::npos) << e.what();
  }
  // A member with a broken .npy inside: the error names archive and member.
  std::map<std::string, NpyArray> arrays;
  arrays["x"] = FloatArray(NpyDType::kFloat64, {2}, {1, 2});
  WriteNpz(dir + "/ok.npz", arrays, false);
  std::string bytes = ReadFileToString(dir + "/ok.npz");
  const std::size_t at = bytes.find("'<f8'");
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at, 5, "'>f8'");  // stored member: the header is visible; the CRC now fails
  WriteFileAtomically(dir + "/broken.npz", bytes);
  try {
    ReadNpz(dir + "/broken.npz");
    FAIL();
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("broken.npz:x.npy"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace rfb::motion
