// NumPy .npy and .npz files: reading, writing and parsing from memory.
//
// Supported (read and write): little-endian float32/float64 ('<f4', '<f8'), int32/int64
// ('<i4', '<i8'), and the one-byte types uint8, int8 and bool ('|u1', '|i1', '|b1'), C order,
// any shape (including 0-d scalars and zero-length axes), format versions 1.0, 2.0 and 3.0.
// Everything else is an InputError naming the file: a truncated file, a bad magic string, a
// big-endian or non-numeric dtype ('>f8', '<U8', '|O', structured dtypes), fortran_order True
// ("file: expected C order"), or a data size that does not match the shape.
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

enum class NpyDType { kFloat32, kFloat64, kInt32, kInt64, kUInt8, kInt8, kBool };

// "<f4", "<f8", "<i4", "<i8", "|u1", "|i1", "|b1".
const char* NpyDescr(NpyDType dtype);
int NpyItemSize(NpyDType dtype);  // bytes
bool IsFloatingPoint(NpyDType dtype);

// A dense array in C (row-major) order. Floating-point data lives in `floats`, integer and
// bool data in `ints` (bool as 0/1); the other vector is empty.
struct NpyArray {
  NpyDType dtype = NpyDType::kFloat64;
  std::vector<std::int64_t> shape;  // empty for a 0-d scalar
  std::vector<double> floats;
  std::vector<std::int64_t> ints;

  std::int64_t NumElements() const;  // product of shape (1 for a scalar)
  double ValueAsDouble(std::int64_t flat_index) const;
};

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Parses .npy bytes already in memory; `name` is used in error messages (a file name).
NpyArray ParseNpy(std::string_view bytes, const std::string& name);
NpyArray ReadNpy(const std::string& path);

// The .npy bytes of `array` (checks that the data size matches the shape).
std::string SerializeNpy(const NpyArray& array);
void WriteNpy(const std::string& path, const NpyArray& array);

// An array of the given dtype and shape from a row-major matrix whose element count matches
// the shape (e.g. frames x 66 joints written as shape {frames, 22, 3}). Empty shape = the
// matrix's own {rows, cols}. Values are rounded to the dtype (float32, or integers).
NpyArray NpyFromMatrix(const RowMatrixXd& matrix, NpyDType dtype, std::vector<std::int64_t> shape = {});
NpyArray NpyFromVector(const Eigen::VectorXd& vector, NpyDType dtype);

// The array as a matrix: 1-d -> 1 x n, 2-d -> rows x cols, k-d -> shape[0] x (product of the
// rest). A 0-d scalar is 1 x 1.
RowMatrixXd MatrixFromNpy(const NpyArray& array);

// .npz: member name without ".npy" -> array. Reading accepts stored and deflated members.
std::map<std::string, NpyArray> ReadNpz(const std::string& path);
void WriteNpz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool compress = true);

}  // namespace rfb::motion
