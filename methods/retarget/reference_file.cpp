#include "methods/retarget/reference_file.h"

#include <cmath>
#include <map>

#include "methods/motion/npy.h"
#include "sim/util/error.h"

namespace rfb::retarget {
namespace {

motion::NpyArray Bools(const RowMatrix& values, std::vector<std::int64_t> shape) {
  motion::NpyArray array;
  array.dtype = motion::NpyDType::kBool;
  array.shape = std::move(shape);
  for (Eigen::Index r = 0; r < values.rows(); ++r)
    for (Eigen::Index c = 0; c < values.cols(); ++c) array.ints.push_back(values(r, c) != 0.0 ? 1 : 0);
  return array;
}

}  // namespace

motion::NpyArray NamesArray(const std::vector<std::string>& names) {
  motion::NpyArray array;
  array.dtype = motion::NpyDType::kUnicode;
  array.shape = {static_cast<std::int64_t>(names.size())};
  array.strings = names;
  return array;
}

std::vector<std::string> NamesFromBytes(const std::vector<long long>& bytes) {
  std::vector<std::string> names(1);
  for (long long b : bytes) {
    if (b == '\n')
      names.emplace_back();
    else
      names.back() += static_cast<char>(b);
  }
  if (names.size() == 1 && names[0].empty()) names.clear();
  return names;
}

std::vector<std::string> NamesFromNpy(const motion::NpyArray& array, const std::string& where) {
  if (array.shape.size() == 1 && array.dtype == motion::NpyDType::kUnicode) return array.strings;
  if (array.shape.size() == 1 && array.dtype == motion::NpyDType::kUInt8)
    return NamesFromBytes(std::vector<long long>(array.ints.begin(), array.ints.end()));
  std::string descr = motion::NpyDescr(array.dtype);
  if (array.dtype == motion::NpyDType::kUnicode) descr += "{n}";
  ThrowInputError(where, 0, "expected the names as a 1-d '<U' string array (or the older 1-d uint8 text, one name per line), got " +
                                std::to_string(array.shape.size()) + "-d '" + descr + "'");
}

void WriteReferenceNpz(const std::string& path, const ReferenceMotion& ref) {
  using motion::NpyDType;
  using motion::NpyFromMatrix;
  const std::int64_t T = ref.num_frames();
  const std::int64_t B = static_cast<std::int64_t>(ref.body_names.size());
  std::map<std::string, motion::NpyArray> arrays;
  motion::NpyArray fps;
  const bool whole = std::abs(ref.fps - std::round(ref.fps)) < 1e-12;
  fps.dtype = whole ? NpyDType::kInt64 : NpyDType::kFloat64;
  fps.shape = {1};
  if (whole)
    fps.ints = {static_cast<std::int64_t>(std::llround(ref.fps))};
  else
    fps.floats = {ref.fps};
  arrays["fps"] = fps;
  arrays["joint_pos"] = NpyFromMatrix(ref.joint_pos, NpyDType::kFloat32);
  arrays["joint_vel"] = NpyFromMatrix(ref.joint_vel, NpyDType::kFloat32);
  arrays["body_pos_w"] = NpyFromMatrix(ref.body_pos_w, NpyDType::kFloat32, {T, B, 3});
  arrays["body_quat_w"] = NpyFromMatrix(ref.body_quat_w, NpyDType::kFloat32, {T, B, 4});
  arrays["body_lin_vel_w"] = NpyFromMatrix(ref.body_lin_vel_w, NpyDType::kFloat32, {T, B, 3});
  arrays["body_ang_vel_w"] = NpyFromMatrix(ref.body_ang_vel_w, NpyDType::kFloat32, {T, B, 3});
  arrays["joint_names"] = NamesArray(ref.joint_names);
  arrays["body_names"] = NamesArray(ref.body_names);
  arrays["qpos"] = NpyFromMatrix(ref.qpos, NpyDType::kFloat64);
  RowMatrix contact(T, 2), converged(T, 1);
  for (std::int64_t t = 0; t < T; ++t) {
    contact(t, 0) = ref.foot_contact(t, 0);
    contact(t, 1) = ref.foot_contact(t, 1);
    converged(t, 0) = ref.frames[t].converged;
  }
  arrays["foot_contact"] = Bools(contact, {T, 2});
  arrays["ik_converged"] = Bools(converged, {T});
  motion::WriteNpz(path, arrays);
}

}  // namespace rfb::retarget
