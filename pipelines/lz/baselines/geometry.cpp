#include "geometry.hpp"

#include <Eigen/Eigenvalues>

namespace umwelt::lz_baselines::detail {

void Moments::add(double x, double y, double z, double weight) {
  w += weight;
  s[0] += weight * x, s[1] += weight * y, s[2] += weight * z;
  ss[0] += weight * x * x, ss[1] += weight * x * y, ss[2] += weight * x * z;
  ss[3] += weight * y * y, ss[4] += weight * y * z, ss[5] += weight * z * z;
}

void Moments::add(const Moments& o) {
  w += o.w;
  for (int i = 0; i < 3; ++i) s[i] += o.s[i];
  for (int i = 0; i < 6; ++i) ss[i] += o.ss[i];
}

std::array<double, 3> Moments::centroid() const {
  if (w <= 0) return {0, 0, 0};
  return {s[0] / w, s[1] / w, s[2] / w};
}

std::array<double, 9> Moments::covariance() const {
  if (w <= 0) return {};
  const auto c = centroid();
  const double xx = ss[0] / w - c[0] * c[0], xy = ss[1] / w - c[0] * c[1], xz = ss[2] / w - c[0] * c[2];
  const double yy = ss[3] / w - c[1] * c[1], yz = ss[4] / w - c[1] * c[2], zz = ss[5] / w - c[2] * c[2];
  return {xx, xy, xz, xy, yy, yz, xz, yz, zz};
}

SymmetricEigen eigen_symmetric(const std::array<double, 9>& m) {
  const Eigen::Matrix3d a = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.data());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(a);  // eigenvalues ascending
  SymmetricEigen e;
  for (int k = 0; k < 3; ++k) {
    e.l[std::size_t(k)] = solver.eigenvalues()[2 - k];
    for (int r = 0; r < 3; ++r) e.v[std::size_t(k)][std::size_t(r)] = solver.eigenvectors()(r, 2 - k);
  }
  return e;
}

}  // namespace umwelt::lz_baselines::detail
