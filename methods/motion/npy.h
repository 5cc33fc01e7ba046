// NumPy .npy and .npz files: reading, writing and parsing from memory.
//
// Supported (read and write): little-endian float32/float64 ('<f4', '<f8'), int32/int64
// ('<i4', '<i8'), the one-byte types uint8, int8 and bool ('|u1', '|i1', '|b1'), and
// little-endian fixed-width unicode strings ('<U{n}', n >= 1 characters per element, stored as
// UTF-32LE code points padded with NULs, numpy's str arrays); C order, any shape (including 0-d
// scalars and zero-length axes), format versions 1.0, 2.0 and 3.0.
// Everything else is an InputError naming the file: a truncated file, a bad magic string, a
// big-endian or other dtype ('>f8', '>U4', '|S8', '|O', structured dtypes), zero-width strings
// ('<U0', which numpy itself never writes for an array: it widens them to '<U1'), a string
// element with an invalid code point (a surrogate or above U+10FFFF), fortran_order True
// ("file: expected C order"), or a data size that does not match the shape.
//
// Strings are held as UTF-8. Like numpy, reading strips an element's trailing NULs (embedded
// ones stay), and writing uses the width of the longest element in code points (at least 1).
//
// Writing is atomic (sim/util/atomic_file.h) and produces a version 1.0 header (2.0 when the
// header does not fit 65535 bytes) padded so that the data starts on a 64-byte boundary, as
// numpy does. .npz files are zip archives of .npy members ("name.npy"), stored or deflated,
// read and written with libzip.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace rfb::motion {

enum class NpyDType { kFloat32, kFloat64, kInt32, kInt64, kUInt8, kInt8, kBool, kUnicode };

// "<f4", "<f8", "<i4", "<i8", "|u1", "|i1", "|b1"; for kUnicode the prefix "<U" (the width
// {n} belongs to each array's data, see SerializeNpy).
const char* NpyDescr(NpyDType dtype);
int NpyItemSize(NpyDType dtype);  // bytes; for kUnicode bytes per character (4)
bool IsFloatingPoint(NpyDType dtype);

// The longest '<U{n}' width read or written: 4 x n bytes per element stays within an int32.
constexpr std::int64_t kNpyMaxUnicodeLength = 536870911;

// A dense array in C (row-major) order. Floating-point data lives in `floats`, integer and
// bool data in `ints` (bool as 0/1), string data ('<U') in `strings` (UTF-8, one per element);
// the other vectors are empty.
struct NpyArray {
  NpyDType dtype = NpyDType::kFloat64;
  std::vector<std::int64_t> shape;  // empty for a 0-d scalar
  std::vector<double> floats;
  std::vector<std::int64_t> ints;
  std::vector<std::string> strings;

  std::int64_t NumElements() const;  // product of shape (1 for a scalar)
  // A numeric element as a double; an InputError for a string array (no numeric value).
  double ValueAsDouble(std::int64_t flat_index) const;
};

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Parses .npy bytes already in memory; `name` is used in error messages (a file name).
NpyArray ParseNpy(std::string_view bytes, const std::string& name);
NpyArray ReadNpy(const std::string& path);

// The .npy bytes of `array` (checks that the data size matches the shape). A string array is
// written as '<U{n}' with n the longest element's length in code points (at least 1); its
// elements must be valid UTF-8 and must not end in a NUL character (which the fixed-width form
// cannot keep), else std::invalid_argument.
std::string SerializeNpy(const NpyArray& array);
void WriteNpy(const std::string& path, const NpyArray& array);

// An array of the given dtype and shape from a row-major matrix whose element count matches
// the shape (e.g. frames x 66 joints written as shape {frames, 22, 3}). Empty shape = the
// matrix's own {rows, cols}. Values are rounded to the dtype (float32, or integers); kUnicode is
// std::invalid_argument.
NpyArray NpyFromMatrix(const RowMatrixXd& matrix, NpyDType dtype, std::vector<std::int64_t> shape = {});
NpyArray NpyFromVector(const Eigen::VectorXd& vector, NpyDType dtype);

// The array as a matrix: 1-d -> 1 x n, 2-d -> rows x cols, k-d -> shape[0] x (product of the
// rest). A 0-d scalar is 1 x 1. A string array is an InputError ("name: expected a numeric
// array, got strings ('<U')"): it came from a file that holds text where numbers belong.
RowMatrixXd MatrixFromNpy(const NpyArray& array, const std::string& name = "npy array");

// .npz: member name without ".npy" -> array. Reading accepts stored and deflated members.
std::map<std::string, NpyArray> ReadNpz(const std::string& path);
void WriteNpz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool compress = true);

}  // namespace rfb::motion
