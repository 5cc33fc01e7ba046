#include "methods/motion/npy.h"

#include <unistd.h>
#include <zip.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::motion {

static_assert(std::endian::native == std::endian::little,
              "the .npy reader copies little-endian data directly; port it for big-endian hosts");

namespace {

constexpr std::string_view kMagic = "\x93NUMPY";
constexpr std::size_t kPreludeV1 = 10;  // magic (6) + version (2) + uint16 header length
constexpr std::size_t kPreludeV2 = 12;  // magic (6) + version (2) + uint32 header length
constexpr std::size_t kAlignment = 64;

[[noreturn]] void Fail(const std::string& name, const std::string& message) { ThrowInputError(name, 0, message); }

struct DTypeInfo {
  NpyDType dtype;
  const char* descr;
  int item_size;
};

constexpr DTypeInfo kDTypes[] = {
    {NpyDType::kFloat32, "<f4", 4}, {NpyDType::kFloat64, "<f8", 8}, {NpyDType::kInt32, "<i4", 4},
    {NpyDType::kInt64, "<i8", 8},   {NpyDType::kUInt8, "|u1", 1},   {NpyDType::kInt8, "|i1", 1},
    {NpyDType::kBool, "|b1", 1},    {NpyDType::kUnicode, "<U", 4},
};

const DTypeInfo& Info(NpyDType dtype) {
  for (const auto& info : kDTypes)
    if (info.dtype == dtype) return info;
  throw std::logic_error("unknown NpyDType");
}

std::string SupportedList() {
  std::string out;
  for (const auto& info : kDTypes)
    out += (out.empty() ? "" : ", ") + std::string(info.descr) + (info.dtype == NpyDType::kUnicode ? "{n}" : "");
  return out;
}

// A dtype read from a header, with the bytes one element takes.
struct ParsedDType {
  NpyDType dtype;
  std::int64_t item_size;
};

ParsedDType DTypeFromDescr(const std::string& descr, const std::string& name) {
  for (const auto& info : kDTypes)
    if (info.dtype != NpyDType::kUnicode && descr == info.descr) return {info.dtype, info.item_size};
  // '<U{n}': n decimal digits, 1 <= n <= kNpyMaxUnicodeLength.
  if (descr.size() > 2 && descr.compare(0, 2, "<U") == 0 &&
      descr.find_first_not_of("0123456789", 2) == std::string::npos) {
    std::int64_t length = 0;
    for (std::size_t i = 2; i < descr.size(); ++i) {
      length = length * 10 + (descr[i] - '0');
      if (length > kNpyMaxUnicodeLength)
        Fail(name, "dtype '" + descr + "': string width too large (at most " + std::to_string(kNpyMaxUnicodeLength) +
                       " characters per element)");
    }
    if (length == 0) Fail(name, "unsupported dtype '<U0' (zero-width strings; numpy writes at least '<U1')");
    return {NpyDType::kUnicode, 4 * length};
  }
  std::string why;
  if (!descr.empty() && descr[0] == '>') why = " (big-endian data is not supported)";
  Fail(name, "unsupported dtype '" + descr + "'" + why + "; supported: " + SupportedList());
}

// --- UTF-8 <-> code points, for '<U' arrays.

bool IsValidCodePoint(std::uint32_t c) { return c <= 0x10FFFF && (c < 0xD800 || c > 0xDFFF); }

void AppendUtf8(std::string& out, std::uint32_t c) {
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  }
}

// The code points of well-formed UTF-8 text (no overlong forms, surrogates or values above
// U+10FFFF); false for anything else.
bool DecodeUtf8(std::string_view text, std::vector<std::uint32_t>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < text.size()) {
    const unsigned char lead = static_cast<unsigned char>(text[i]);
    int extra = 0;
    std::uint32_t c = 0, min = 0;
    if (lead < 0x80) {
      c = lead;
    } else if ((lead & 0xE0) == 0xC0) {
      extra = 1, c = lead & 0x1F, min = 0x80;
    } else if ((lead & 0xF0) == 0xE0) {
      extra = 2, c = lead & 0x0F, min = 0x800;
    } else if ((lead & 0xF8) == 0xF0) {
      extra = 3, c = lead & 0x07, min = 0x10000;
    } else {
      return false;
    }
    if (text.size() - i - 1 < static_cast<std::size_t>(extra)) return false;
    for (int k = 1; k <= extra; ++k) {
      const unsigned char next = static_cast<unsigned char>(text[i + k]);
      if ((next & 0xC0) != 0x80) return false;
      c = (c << 6) | (next & 0x3F);
    }
    if (c < min || !IsValidCodePoint(c)) return false;
    out.push_back(c);
    i += 1 + extra;
  }
  return true;
}

std::string HexCodePoint(std::uint32_t c) {
  char text[16];
  std::snprintf(text, sizeof(text), "U+%04X", static_cast<unsigned>(c));
  return text;
}

// --- A parser for the header, a Python dict literal such as
//     {'descr': '<f4', 'fortran_order': False, 'shape': (170, 263), }
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  struct Header {
    std::string descr;
    bool fortran_order = false;
    std::vector<std::int64_t> shape;
  };

  Header Parse() {
    Header header;
    bool have_descr = false, have_order = false, have_shape = false;
    Expect('{');
    while (true) {
      SkipSpace();
      if (Peek() == '}') {
        ++pos_;
        break;
      }
      const std::string key = ParseString();
      Expect(':');
      SkipSpace();
      if (key == "descr") {
        if (Peek() != '\'' && Peek() != '"')
          Fail(name_, "unsupported dtype: 'descr' is not a simple type string (structured dtypes are not supported)");
        header.descr = ParseString();
        have_descr = true;
      } else if (key == "fortran_order") {
        header.fortran_order = ParseBool();
        have_order = true;
      } else if (key == "shape") {
        header.shape = ParseShape();
        have_shape = true;
      } else {
        Fail(name_, "unexpected key '" + key + "' in the .npy header");
      }
      SkipSpace();
      if (Peek() == ',') {
        ++pos_;
      } else if (Peek() != '}') {
        Fail(name_, "malformed .npy header: expected ',' or '}' at offset " + std::to_string(pos_));
      }
    }
    SkipSpace();
    if (pos_ != text_.size()) Fail(name_, "malformed .npy header: text after the closing '}'");
    if (!have_descr || !have_order || !have_shape)
      Fail(name_, "malformed .npy header: expected the keys 'descr', 'fortran_order' and 'shape'");
    return header;
  }

 private:
  char Peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }

  void SkipSpace() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n' || text_[pos_] == '\r'))
      ++pos_;
  }

  void Expect(char c) {
    SkipSpace();
    if (Peek() != c) Fail(name_, std::string("malformed .npy header: expected '") + c + "' at offset " + std::to_string(pos_));
    ++pos_;
  }

  std::string ParseString() {
    SkipSpace();
    const char quote = Peek();
    if (quote != '\'' && quote != '"') Fail(name_, "malformed .npy header: expected a quoted string at offset " + std::to_string(pos_));
    ++pos_;
    std::string out;
    while (pos_ < text_.size() && text_[pos_] != quote) {
      if (text_[pos_] == '\\') Fail(name_, "malformed .npy header: escapes in strings are not supported");
      out += text_[pos_++];
    }
    if (pos_ >= text_.size()) Fail(name_, "malformed .npy header: unterminated string");
    ++pos_;
    return out;
  }

  bool ParseBool() {
    if (text_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (text_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    Fail(name_, "malformed .npy header: 'fortran_order' must be True or False");
  }

  std::vector<std::int64_t> ParseShape() {
    std::vector<std::int64_t> shape;
    Expect('(');
    while (true) {
      SkipSpace();
      if (Peek() == ')') {
        ++pos_;
        return shape;
      }
      if (Peek() < '0' || Peek() > '9') Fail(name_, "malformed .npy header: shape entries must be non-negative integers");
      std::int64_t value = 0;
      while (Peek() >= '0' && Peek() <= '9') {
        const int digit = Peek() - '0';
        if (value > (std::numeric_limits<std::int64_t>::max() - digit) / 10) Fail(name_, "shape entry too large");
        value = value * 10 + digit;
        ++pos_;
      }
      if (Peek() == 'L') ++pos_;  // Python 2 long literal, written by old numpy versions
      shape.push_back(value);
      SkipSpace();
      if (Peek() == ',') {
        ++pos_;
      } else if (Peek() != ')') {
        Fail(name_, "malformed .npy header: expected ',' or ')' in the shape");
      }
    }
  }

  std::string_view text_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

// Number of elements of `shape`, or -1 when a dimension is negative or the product of the non-zero
// dimensions exceeds `limit`. Like numpy, an empty array must still have a representable shape, so
// that every trailing width derived from it (MatrixFromNpy) is representable too.
std::int64_t CheckedProduct(const std::vector<std::int64_t>& shape, std::int64_t limit) {
  std::int64_t product = 1;
  bool empty = false;
  for (std::int64_t dim : shape) {
    if (dim < 0) return -1;
    if (dim == 0) {
      empty = true;
      continue;
    }
    if (product > limit / dim) return -1;
    product *= dim;
  }
  return empty ? 0 : product;
}

std::string ShapeText(const std::vector<std::int64_t>& shape) {
  std::string out = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    out += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) out += ",";
    if (i + 1 < shape.size()) out += " ";
  }
  return out + ")";
}

template <typename T>
T LoadLittleEndian(const char* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

// Decodes `data` (already checked to be n x item_size bytes) into the array's vector.
void DecodeData(std::string_view data, std::int64_t item_size, NpyArray& array, const std::string& name) {
  const std::int64_t n = array.NumElements();
  const char* p = data.data();
  switch (array.dtype) {
    case NpyDType::kUnicode: {
      const std::int64_t width = item_size / 4;  // code points per element
      array.strings.resize(n);
      for (std::int64_t i = 0; i < n; ++i) {
        const char* element = p + i * item_size;
        std::int64_t length = width;  // trailing NULs are padding, as numpy reads them
        while (length > 0 && LoadLittleEndian<std::uint32_t>(element + 4 * (length - 1)) == 0) --length;
        std::string& text = array.strings[i];
        for (std::int64_t k = 0; k < length; ++k) {
          const std::uint32_t c = LoadLittleEndian<std::uint32_t>(element + 4 * k);
          if (!IsValidCodePoint(c))
            Fail(name, "string element " + std::to_string(i) + ", character " + std::to_string(k) + ": invalid code point " +
                           HexCodePoint(c) + " (a surrogate or above U+10FFFF)");
          AppendUtf8(text, c);
        }
      }
      break;
    }
    case NpyDType::kFloat32:
      array.floats.resize(n);
      for (std::int64_t i = 0; i < n; ++i) array.floats[i] = LoadLittleEndian<float>(p + 4 * i);
      break;
    case NpyDType::kFloat64:
      array.floats.resize(n);
      for (std::int64_t i = 0; i < n; ++i) array.floats[i] = LoadLittleEndian<double>(p + 8 * i);
      break;
    case NpyDType::kInt32:
      array.ints.resize(n);
      for (std::int64_t i = 0; i < n; ++i) array.ints[i] = LoadLittleEndian<std::int32_t>(p + 4 * i);
      break;
    case NpyDType::kInt64:
      array.ints.resize(n);
      for (std::int64_t i = 0; i < n; ++i) array.ints[i] = LoadLittleEndian<std::int64_t>(p + 8 * i);
      break;
    case NpyDType::kUInt8:
      array.ints.resize(n);
      for (std::int64_t i = 0; i < n; ++i) array.ints[i] = static_cast<unsigned char>(p[i]);
      break;
    case NpyDType::kInt8:
      array.ints.resize(n);
      for (std::int64_t i = 0; i < n; ++i) array.ints[i] = static_cast<signed char>(p[i]);
      break;
    case NpyDType::kBool:
      array.ints.resize(n);
      for (std::int64_t i = 0; i < n; ++i) array.ints[i] = p[i] != 0 ? 1 : 0;
      break;
  }
}

template <typename T>
void StoreLittleEndian(char* p, T value) {
  std::memcpy(p, &value, sizeof(T));
}

template <typename T>
void AppendLittleEndian(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

// Integer value for an integer dtype, with a range check.
std::int64_t CheckedInteger(double value, NpyDType dtype) {
  double low = 0, high = 0;
  switch (dtype) {
    case NpyDType::kInt32: low = std::numeric_limits<std::int32_t>::min(); high = std::numeric_limits<std::int32_t>::max(); break;
    case NpyDType::kInt64: low = -9.2233720368547758e18; high = 9.2233720368547748e18; break;
    case NpyDType::kUInt8: low = 0; high = 255; break;
    case NpyDType::kInt8: low = -128; high = 127; break;
    case NpyDType::kBool: return value != 0.0 ? 1 : 0;
    default: throw std::logic_error("CheckedInteger on a float or string dtype");
  }
  const double rounded = std::nearbyint(value);
  if (!std::isfinite(value) || rounded < low || rounded > high)
    throw std::invalid_argument("value " + std::to_string(value) + " does not fit dtype " + NpyDescr(dtype));
  return static_cast<std::int64_t>(rounded);
}

}  // namespace

const char* NpyDescr(NpyDType dtype) { return Info(dtype).descr; }
int NpyItemSize(NpyDType dtype) { return Info(dtype).item_size; }
bool IsFloatingPoint(NpyDType dtype) { return dtype == NpyDType::kFloat32 || dtype == NpyDType::kFloat64; }

std::int64_t NpyArray::NumElements() const {
  const std::int64_t n = CheckedProduct(shape, std::numeric_limits<std::int64_t>::max());
  if (n < 0) throw std::invalid_argument("NpyArray: invalid shape " + ShapeText(shape));
  return n;
}

double NpyArray::ValueAsDouble(std::int64_t flat_index) const {
  if (dtype == NpyDType::kUnicode) ThrowInputError("npy array", 0, "expected a numeric array, got strings ('<U')");
  return IsFloatingPoint(dtype) ? floats.at(flat_index) : static_cast<double>(ints.at(flat_index));
}

NpyArray ParseNpy(std::string_view bytes, const std::string& name) {
  const std::size_t magic_len = std::min(bytes.size(), kMagic.size());
  if (bytes.substr(0, magic_len) != kMagic.substr(0, magic_len))
    Fail(name, "not a .npy file (bad magic string; expected \\x93NUMPY)");
  if (bytes.size() < kPreludeV1) Fail(name, "truncated .npy file: " + std::to_string(bytes.size()) + " bytes, no complete header");
  const int major = static_cast<unsigned char>(bytes[6]);
  const int minor = static_cast<unsigned char>(bytes[7]);
  if (major < 1 || major > 3 || minor != 0)
    Fail(name, "unsupported .npy format version " + std::to_string(major) + "." + std::to_string(minor) + " (expected 1.0, 2.0 or 3.0)");
  std::size_t header_start = kPreludeV1;
  std::uint64_t header_len = 0;
  if (major == 1) {
    header_len = LoadLittleEndian<std::uint16_t>(bytes.data() + 8);
  } else {
    if (bytes.size() < kPreludeV2) Fail(name, "truncated .npy file: " + std::to_string(bytes.size()) + " bytes, no complete header");
    header_len = LoadLittleEndian<std::uint32_t>(bytes.data() + 8);
    header_start = kPreludeV2;
  }
  if (header_len > bytes.size() - header_start)
    Fail(name, "truncated .npy file: header of " + std::to_string(header_len) + " bytes announced, " +
                   std::to_string(bytes.size() - header_start) + " present");
  const std::string_view header_text = bytes.substr(header_start, header_len);
  const HeaderParser::Header header = HeaderParser(header_text, name).Parse();

  NpyArray array;
  const ParsedDType parsed = DTypeFromDescr(header.descr, name);
  array.dtype = parsed.dtype;
  if (header.fortran_order) Fail(name, "expected C order (fortran_order is True)");
  array.shape = header.shape;

  const std::string_view data = bytes.substr(header_start + header_len);
  const std::int64_t item_size = parsed.item_size;  // >= 1 and <= 4 x kNpyMaxUnicodeLength
  const std::int64_t count = CheckedProduct(array.shape, std::numeric_limits<std::int64_t>::max() / item_size);
  if (count < 0) Fail(name, "shape " + ShapeText(array.shape) + " is too large");
  const std::uint64_t needed = static_cast<std::uint64_t>(count * item_size);
  if (data.size() < needed)
    Fail(name, "truncated .npy file: shape " + ShapeText(array.shape) + " of " + header.descr + " needs " +
                   std::to_string(needed) + " data bytes, " + std::to_string(data.size()) + " present");
  if (data.size() > needed)
    Fail(name, "shape/data size mismatch: shape " + ShapeText(array.shape) + " of " + header.descr + " needs " +
                   std::to_string(needed) + " data bytes, " + std::to_string(data.size()) + " present");
  DecodeData(data, item_size, array, name);
  return array;
}

NpyArray ReadNpy(const std::string& path) { return ParseNpy(ReadFileToString(path), path); }

std::string SerializeNpy(const NpyArray& array) {
  const std::int64_t n = array.NumElements();
  const bool floating = IsFloatingPoint(array.dtype);
  const bool text = array.dtype == NpyDType::kUnicode;
  const std::size_t stored = floating ? array.floats.size() : text ? array.strings.size() : array.ints.size();
  if (static_cast<std::int64_t>(stored) != n)
    throw std::invalid_argument("SerializeNpy: " + std::to_string(stored) + " values for shape " + ShapeText(array.shape));

  // Strings: the code points of each element, and the width of the longest (at least 1).
  std::vector<std::vector<std::uint32_t>> code_points(text ? n : 0);
  std::size_t item_size = static_cast<std::size_t>(NpyItemSize(array.dtype));
  std::string descr = NpyDescr(array.dtype);
  if (text) {
    std::size_t width = 1;
    for (std::int64_t i = 0; i < n; ++i) {
      if (!DecodeUtf8(array.strings[i], code_points[i]))
        throw std::invalid_argument("SerializeNpy: string element " + std::to_string(i) + " is not valid UTF-8");
      if (!code_points[i].empty() && code_points[i].back() == 0)
        throw std::invalid_argument("SerializeNpy: string element " + std::to_string(i) +
                                    " ends in a NUL character, which a '<U' array cannot keep (read as padding)");
      width = std::max(width, code_points[i].size());
    }
    if (width > static_cast<std::size_t>(kNpyMaxUnicodeLength) || (n > 0 && 4 * width > SIZE_MAX / 2 / static_cast<std::size_t>(n)))
      throw std::invalid_argument("SerializeNpy: strings of " + std::to_string(width) + " characters are too long for a '<U' array of " +
                                  std::to_string(n) + " elements");
    item_size = 4 * width;
    descr += std::to_string(width);
  }

  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + ShapeText(array.shape) + ", }";
  // Pad with spaces and a final newline so that the data starts on a 64-byte boundary.
  auto padded_length = [&](std::size_t prelude) {
    const std::size_t unpadded = prelude + header.size() + 1;
    return header.size() + (kAlignment - unpadded % kAlignment) % kAlignment + 1;
  };
  const std::size_t prelude = padded_length(kPreludeV1) <= 65535 ? kPreludeV1 : kPreludeV2;
  header.append(padded_length(prelude) - header.size() - 1, ' ');
  header += '\n';

  std::string out(kMagic);
  out += static_cast<char>(prelude == kPreludeV1 ? 1 : 2);
  out += '\0';
  if (prelude == kPreludeV1) {
    AppendLittleEndian(out, static_cast<std::uint16_t>(header.size()));
  } else {
    AppendLittleEndian(out, static_cast<std::uint32_t>(header.size()));
  }
  out += header;
  const std::size_t data_start = out.size();
  out.resize(data_start + static_cast<std::size_t>(n) * item_size);  // zero-filled: NUL padding for strings
  char* p = out.data() + data_start;
  for (std::int64_t i = 0; i < n; ++i) {
    switch (array.dtype) {
      case NpyDType::kUnicode:
        for (std::size_t k = 0; k < code_points[i].size(); ++k) StoreLittleEndian(p + i * item_size + 4 * k, code_points[i][k]);
        break;
      case NpyDType::kFloat32: StoreLittleEndian(p + 4 * i, static_cast<float>(array.floats[i])); break;
      case NpyDType::kFloat64: StoreLittleEndian(p + 8 * i, array.floats[i]); break;
      case NpyDType::kInt32: StoreLittleEndian(p + 4 * i, static_cast<std::int32_t>(array.ints[i])); break;
      case NpyDType::kInt64: StoreLittleEndian(p + 8 * i, array.ints[i]); break;
      case NpyDType::kUInt8: p[i] = static_cast<char>(static_cast<unsigned char>(array.ints[i])); break;
      case NpyDType::kInt8: p[i] = static_cast<char>(static_cast<signed char>(array.ints[i])); break;
      case NpyDType::kBool: p[i] = static_cast<char>(array.ints[i] != 0 ? 1 : 0); break;
    }
  }
  return out;
}

void WriteNpy(const std::string& path, const NpyArray& array) { WriteFileAtomically(path, SerializeNpy(array)); }

NpyArray NpyFromMatrix(const RowMatrixXd& matrix, NpyDType dtype, std::vector<std::int64_t> shape) {
  if (dtype == NpyDType::kUnicode) throw std::invalid_argument("NpyFromMatrix: a matrix has no string ('<U') form");
  NpyArray array;
  array.dtype = dtype;
  array.shape = shape.empty() ? std::vector<std::int64_t>{matrix.rows(), matrix.cols()} : std::move(shape);
  if (array.NumElements() != matrix.size())
    throw std::invalid_argument("NpyFromMatrix: shape " + ShapeText(array.shape) + " does not hold " +
                                std::to_string(matrix.size()) + " values");
  const double* data = matrix.data();  // row-major: C order
  if (IsFloatingPoint(dtype)) {
    array.floats.assign(data, data + matrix.size());
    if (dtype == NpyDType::kFloat32)
      for (double& v : array.floats) v = static_cast<float>(v);
  } else {
    array.ints.resize(matrix.size());
    for (Eigen::Index i = 0; i < matrix.size(); ++i) array.ints[i] = CheckedInteger(data[i], dtype);
  }
  return array;
}

NpyArray NpyFromVector(const Eigen::VectorXd& vector, NpyDType dtype) {
  RowMatrixXd row = vector.transpose();
  return NpyFromMatrix(row, dtype, {vector.size()});
}

RowMatrixXd MatrixFromNpy(const NpyArray& array, const std::string& name) {
  if (array.dtype == NpyDType::kUnicode) Fail(name, "expected a numeric array, got strings ('<U')");
  const std::int64_t n = array.NumElements();
  Eigen::Index rows = 1, cols = 1;
  if (array.shape.size() == 1) {
    cols = array.shape[0];
  } else if (array.shape.size() >= 2) {
    rows = array.shape[0];
    // The trailing width, also for an empty array (0 x 263 stays 0 x 263).
    const std::vector<std::int64_t> trailing(array.shape.begin() + 1, array.shape.end());
    const std::int64_t width = CheckedProduct(trailing, std::numeric_limits<Eigen::Index>::max());
    if (width < 0) throw std::invalid_argument("MatrixFromNpy: shape " + ShapeText(array.shape) + " is too large");
    cols = width;
  }
  RowMatrixXd matrix(rows, cols);
  for (std::int64_t i = 0; i < n; ++i) matrix.data()[i] = array.ValueAsDouble(i);
  return matrix;
}

// --- .npz through libzip ---------------------------------------------------------------------

namespace {

struct ZipCloser {
  void operator()(zip_t* archive) const {
    if (archive) zip_discard(archive);
  }
};

std::string ZipErrorText(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string text = zip_error_strerror(&error);
  zip_error_fini(&error);
  return text;
}

}  // namespace

std::map<std::string, NpyArray> ReadNpz(const std::string& path) {
  int error_code = 0;
  std::unique_ptr<zip_t, ZipCloser> archive(zip_open(path.c_str(), ZIP_RDONLY, &error_code));
  if (!archive) Fail(path, "cannot read as a .npz (zip) archive: " + ZipErrorText(error_code));
  std::map<std::string, NpyArray> arrays;
  const zip_int64_t count = zip_get_num_entries(archive.get(), 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t stat;
    zip_stat_init(&stat);
    if (zip_stat_index(archive.get(), i, 0, &stat) != 0 || !(stat.valid & ZIP_STAT_NAME) || !(stat.valid & ZIP_STAT_SIZE))
      Fail(path, "cannot read entry " + std::to_string(i) + " of the archive");
    const std::string member = stat.name;
    if (!member.empty() && member.back() == '/') continue;  // a directory entry
    const std::string where = path + ":" + member;
    if (member.size() < 5 || member.compare(member.size() - 4, 4, ".npy") != 0)
      Fail(where, "expected only .npy members in a .npz archive");
    zip_file_t* file = zip_fopen_index(archive.get(), i, 0);
    if (!file) Fail(where, std::string("cannot open member: ") + zip_strerror(archive.get()));
    std::string bytes(stat.size, '\0');
    const zip_int64_t got = bytes.empty() ? 0 : zip_fread(file, bytes.data(), stat.size);
    zip_fclose(file);
    if (got < 0 || static_cast<zip_uint64_t>(got) != stat.size) Fail(where, "cannot read member (corrupt archive?)");
    const std::string key = member.substr(0, member.size() - 4);
    if (arrays.count(key)) Fail(where, "duplicate member");
    arrays.emplace(key, ParseNpy(bytes, where));
  }
  return arrays;
}

void WriteNpz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool compress) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::vector<std::string> buffers;  // must outlive zip_close
  buffers.reserve(arrays.size());
  for (const auto& [key, array] : arrays) buffers.push_back(SerializeNpy(array));
  if (arrays.empty()) {  // libzip writes no file for an empty archive: an end record alone
    WriteFileAtomically(path, std::string("PK\x05\x06", 4) + std::string(18, '\0'));
    return;
  }
  try {
    int error_code = 0;
    std::unique_ptr<zip_t, ZipCloser> archive(zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error_code));
    if (!archive) throw std::runtime_error("cannot create " + tmp + ": " + ZipErrorText(error_code));
    std::size_t i = 0;
    for (const auto& entry : arrays) {
      const std::string& bytes = buffers[i++];
      zip_source_t* source = zip_source_buffer(archive.get(), bytes.data(), bytes.size(), 0);
      if (!source) throw std::runtime_error(std::string("zip_source_buffer: ") + zip_strerror(archive.get()));
      const zip_int64_t index = zip_file_add(archive.get(), (entry.first + ".npy").c_str(), source, ZIP_FL_ENC_UTF_8);
      if (index < 0) {
        zip_source_free(source);
        throw std::runtime_error("cannot add " + entry.first + ".npy: " + zip_strerror(archive.get()));
      }
      zip_set_file_compression(archive.get(), index, compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
      // A fixed timestamp keeps the archive bytes identical for identical arrays.
      zip_file_set_mtime(archive.get(), index, 946684800 /* 2000-01-01 */, 0);
    }
    if (zip_close(archive.get()) != 0) throw std::runtime_error("cannot write " + tmp + ": " + zip_strerror(archive.get()));
    archive.release();  // zip_close freed it
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

}  // namespace rfb::motion
