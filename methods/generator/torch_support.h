// Conversions between Eigen and torch tensors and the sinusoidal positions that the generator's
// networks share. Included only by the generator's .cpp files (it brings in libtorch).
#pragma once

#include <torch/torch.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace rfb::generator::torch_support {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline torch::Tensor FromEigen(const Eigen::VectorXd& v) {
  torch::Tensor t = torch::empty({static_cast<std::int64_t>(v.size())}, torch::kDouble);
  std::copy_n(v.data(), v.size(), t.data_ptr<double>());
  return t;
}
inline Eigen::VectorXd VectorFromTensor(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kDouble).contiguous().view({-1});
  Eigen::VectorXd v(c.size(0));
  std::copy_n(c.data_ptr<double>(), c.size(0), v.data());
  return v;
}
inline Eigen::MatrixXd MatrixFromTensor(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kDouble).contiguous();
  RowMatrixXd m(c.size(0), c.size(1));
  std::copy_n(c.data_ptr<double>(), m.size(), m.data());
  return m;
}
// A double matrix as a float tensor (rows x cols).
inline torch::Tensor RowsToTensor(const Eigen::Ref<const RowMatrixXd>& m) {
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat);
  float* out = t.data_ptr<float>();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) *out++ = static_cast<float>(m(r, c));
  return t;
}

// Sinusoidal positions (T x d), as in "Attention is all you need".
inline torch::Tensor Positions(std::int64_t frames, std::int64_t d) {
  const torch::Tensor position = torch::arange(frames, torch::kFloat).unsqueeze(1);
  const torch::Tensor rate =
      torch::exp(torch::arange(0, d, 2, torch::kFloat) * (-std::log(10000.0) / static_cast<double>(d)));
  torch::Tensor pe = torch::zeros({frames, d});
  pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, 2)},
                torch::sin(position * rate));
  pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(1, torch::indexing::None, 2)},
                torch::cos(position * rate).index({torch::indexing::Slice(), torch::indexing::Slice(0, d / 2)}));
  return pe;
}

}  // namespace rfb::generator::torch_support
