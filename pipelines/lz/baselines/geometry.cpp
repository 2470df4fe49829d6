#include "geometry.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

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

Eigen3 eigen_symmetric(const std::array<double, 9>& m) {
  double a[3][3] = {{m[0], m[1], m[2]}, {m[3], m[4], m[5]}, {m[6], m[7], m[8]}};
  double v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-30 * diag || off == 0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {  // a = J^T a J, columns p, q then rows p, q
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  std::array<int, 3> order{0, 1, 2};
  std::sort(order.begin(), order.end(), [&a](int i, int j) { return a[i][i] > a[j][j]; });
  Eigen3 e;
  for (int k = 0; k < 3; ++k) {
    e.l[k] = a[order[k]][order[k]];
    for (int r = 0; r < 3; ++r) e.v[k][r] = v[r][order[k]];
  }
  return e;
}

}  // namespace umwelt::lz_baselines::detail
