#pragma once
// Small geometry of the baselines (private): moments of point sets and the
// eigen-decomposition of their 3x3 covariance.
#include <array>
#include <cstddef>

namespace umwelt::lz_baselines::detail {

// Sums of a (weighted) point set: enough for its centroid and covariance; adds up.
struct Moments {
  double w = 0;
  std::array<double, 3> s{};   // sum w p
  std::array<double, 6> ss{};  // sum w p p^T: xx, xy, xz, yy, yz, zz
  void add(double x, double y, double z, double weight = 1);
  void add(const Moments& o);
  std::array<double, 3> centroid() const;
  // Row-major 3x3 covariance (divided by w).
  std::array<double, 9> covariance() const;
};

// Eigen-decomposition of a symmetric 3x3 matrix (Eigen's SelfAdjointEigenSolver):
// values l[0] >= l[1] >= l[2], unit vectors v[k] for l[k] (their signs arbitrary).
struct SymmetricEigen {
  std::array<double, 3> l{};
  std::array<std::array<double, 3>, 3> v{};
};
SymmetricEigen eigen_symmetric(const std::array<double, 9>& a);

}  // namespace umwelt::lz_baselines::detail
