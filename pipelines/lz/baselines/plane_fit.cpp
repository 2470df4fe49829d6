// Baseline 1: residuals of a robust plane fit (thesis 4.4.2, after Scherer).
//
// IRLS rather than RANSAC: it is deterministic without a seed, uses every point in
// every step (no sample count to tune), and the ground is the majority of a patch's
// points, so its breakdown point is enough; the clipped residuals of the score bound
// what the remaining outliers cost.
#include <algorithm>
#include <cmath>

#include "geometry.hpp"
#include "umwelt/error.hpp"
#include "umwelt/lz_baselines/baselines.hpp"

namespace umwelt::lz_baselines {
namespace {

constexpr double kClip = 0.1;        // m: a residual counts at most this much (thesis)
constexpr double kMinScale = 0.005;  // m: the residual scale never goes below (a perfect plane)
constexpr double kCauchy = 2.385;    // the Cauchy weight's tuning constant (95 % efficiency)
constexpr int kIterations = 20;

struct Plane {
  std::array<double, 3> c{}, n{0, 0, 1};
};

Plane fit(const Point* p, std::size_t count, const std::vector<double>& w) {
  detail::Moments m;
  for (std::size_t i = 0; i < count; ++i) m.add(p[i].x, p[i].y, p[i].z, w.empty() ? 1 : w[i]);
  Plane pl;
  pl.c = m.centroid();
  pl.n = detail::eigen_symmetric(m.covariance()).v[2];  // the smallest eigenvalue's vector
  return pl;
}

double residual(const Plane& pl, const Point& q) {
  return std::abs(pl.n[0] * (q.x - pl.c[0]) + pl.n[1] * (q.y - pl.c[1]) + pl.n[2] * (q.z - pl.c[2]));
}

}  // namespace

Baseline::~Baseline() = default;

DatasetParts PlaneFit::parts(const std::string& model) const { return {false, true, model}; }

float PlaneFit::score_points(const Point* p, std::size_t count) {
  if (count < 3) return 0;  // no plane to speak of: nothing sticks out of it
  Plane pl = fit(p, count, {});
  std::vector<double> r(count), w(count), sorted;
  for (int it = 0; it < kIterations; ++it) {
    for (std::size_t i = 0; i < count; ++i) r[i] = residual(pl, p[i]);
    sorted = r;
    std::nth_element(sorted.begin(), sorted.begin() + count / 2, sorted.end());
    const double scale = std::max(1.4826 * sorted[count / 2], kMinScale);  // the MAD about 0
    for (std::size_t i = 0; i < count; ++i) {
      const double u = r[i] / (kCauchy * scale);
      w[i] = 1 / (1 + u * u);
    }
    const Plane next = fit(p, count, w);
    const double turn = 1 - std::abs(next.n[0] * pl.n[0] + next.n[1] * pl.n[1] + next.n[2] * pl.n[2]);
    const double shift = std::abs(pl.n[0] * (next.c[0] - pl.c[0]) + pl.n[1] * (next.c[1] - pl.c[1]) +
                                  pl.n[2] * (next.c[2] - pl.c[2]));
    pl = next;
    if (turn < 1e-10 && shift < 1e-6) break;
  }
  double sum = 0;
  for (std::size_t i = 0; i < count; ++i) sum += std::min(residual(pl, p[i]), kClip);
  return float(-sum);
}

std::vector<float> PlaneFit::score(const Dataset& data) const {
  if (data.point_begin.size() != data.patches + 1)
    throw Error(ErrorCode::invalid_argument, data.dir + ": the plane fit needs the points (points.npy)");
  std::vector<float> s(data.patches);
  for (std::size_t i = 0; i < data.patches; ++i)
    s[i] = score_points(data.points.data() + data.point_begin[i], data.point_begin[i + 1] - data.point_begin[i]);
  return s;
}

}  // namespace umwelt::lz_baselines
