// The real-time landing-zone detector (thesis 4.4.2, Figure 4.15; docs/LZ.md).
#include "umwelt/lz/detector.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "umwelt/error.hpp"
#include "umwelt/grid_ops.hpp"

namespace umwelt::lz {
namespace {

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::invalid_argument, "lz::AreaDetector: " + why); }

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

const DetectorOptions& checked(const DetectorOptions& o) {
  if (!(o.size > 0) || !(o.patch > 0) || !std::isfinite(o.size) || !std::isfinite(o.patch))
    fail("area size " + std::to_string(o.size) + " m and patch " + std::to_string(o.patch) + " m must be positive");
  const double n = o.size / o.patch;
  if (std::abs(n - std::round(n)) > 1e-9 || n > 1000)
    fail("the area (" + std::to_string(o.size) + " m) must be a whole number of patches of " + std::to_string(o.patch) +
         " m, at most 1000 a side");
  if (!std::isfinite(o.x0) || !std::isfinite(o.y0) || !std::isfinite(o.ground_z))
    fail("the area's corner and ground height must be finite");
  if (o.max_batch == 0) fail("max_batch must be at least 1");
  return o;
}

// One grid over every patch's window: from the first window's low corner to the last one's high corner.
maps::VoxelBox area_box(const DetectorOptions& o, std::size_t n) {
  const maps::VoxelBox first = o.window.box(o.x0 + o.patch / 2, o.y0 + o.patch / 2, o.ground_z);
  const maps::VoxelBox last = o.window.box(o.x0 + (double(n) - 0.5) * o.patch, o.y0 + (double(n) - 0.5) * o.patch, o.ground_z);
  maps::VoxelBox b;
  b.lo = first.lo;
  for (std::size_t a = 0; a < 3; ++a) b.size[a] = static_cast<std::uint32_t>(last.hi(int(a)) - first.lo[a]);
  return b;
}

maps::VoxelGrid make_grid(Context& ctx, const DetectorOptions& o) {
  const std::size_t n = static_cast<std::size_t>(std::llround(o.size / o.patch));
  const maps::VoxelBox b = area_box(o, n);
  const double r = o.window.resolution;
  // The centre voxel of the box is lo + dims / 2 (VoxelGrid's rule); its middle is unambiguous in floor().
  const maps::WorldPoint centre{(b.lo[0] + b.size[0] / 2 + 0.5) * r, (b.lo[1] + b.size[1] / 2 + 0.5) * r,
                                (b.lo[2] + b.size[2] / 2 + 0.5) * r};
  return maps::VoxelGrid(ctx, centre, static_cast<float>(r), b.size, maps::counter_channels(true, true));
}

}  // namespace

AreaDetector::AreaDetector(Context& ctx, nn::Graph network, const DetectorOptions& options)
    : ctx_(&ctx), opt_(checked(options)), classifier_(ctx, std::move(network)), grid_(make_grid(ctx, opt_)) {
  if (classifier_.patch_size() != opt_.window.size)
    fail("the network takes patches of " + std::to_string(classifier_.patch_size()) + "^3 voxels, the window is " +
         std::to_string(opt_.window.size) + "^3");
  if (classifier_.classes() != 2)
    fail("the network gives " + std::to_string(classifier_.classes()) + " classes; a landing-zone detector gives 2 (unsafe, safe)");
  nx_ = ny_ = static_cast<std::size_t>(std::llround(opt_.size / opt_.patch));
  safety_.assign(nx_ * ny_, std::numeric_limits<float>::quiet_NaN());
  evaluations_.assign(nx_ * ny_, 0);
}

std::array<double, 2> AreaDetector::centre(std::size_t i, std::size_t j) const {
  return {opt_.x0 + (double(i) + 0.5) * opt_.patch, opt_.y0 + (double(j) + 0.5) * opt_.patch};
}

AreaDetector::ScanReport AreaDetector::insert_scan(std::span<const double> points, std::span<const double> origins) {
  if (points.size() % 3 != 0 || origins.size() != points.size())
    fail(std::to_string(points.size()) + " point and " + std::to_string(origins.size()) +
         " origin coordinates must be equal x, y, z triples (one origin per point)");
  const auto t0 = std::chrono::steady_clock::now();
  ScanReport r;
  r.rays = points.size() / 3;
  if (r.rays == 0) return r;  // e.g. a frame whose every point was dropped when read
  const maps::VoxelGrid::ScanStats s = grid_.insert_scan(points, origins, opt_.rays);
  r.dropped = s[ops::kDroppedNonFinite] + s[ops::kDroppedFar] + s[ops::kDroppedZero] + s[ops::kDroppedShort];
  r.cast_ms = ms_since(t0);
  // The patches whose window a ray crossed: the ray's part inside the grid's height,
  // as an x-y bounding box, against each window's footprint (conservative: a box
  // that only touches a window's corner re-evaluates it too).
  const double res = opt_.window.resolution, half = opt_.window.extent() / 2;
  const maps::VoxelBox roi = grid_.roi();
  const double zlo = roi.lo[2] * res, zhi = roi.hi(2) * res;
  std::vector<char> changed(nx_ * ny_, 0);
  for (std::size_t k = 0; k < r.rays; ++k) {
    const double* p = &points[3 * k];
    const double* o = &origins[3 * k];
    if (!std::isfinite(p[0] + p[1] + p[2] + o[0] + o[1] + o[2])) continue;
    const double dz = p[2] - o[2];
    double t0r = 0, t1r = 1;
    if (std::abs(dz) > 1e-12) {
      double ta = (zlo - o[2]) / dz, tb = (zhi - o[2]) / dz;
      if (ta > tb) std::swap(ta, tb);
      t0r = std::max(0.0, ta), t1r = std::min(1.0, tb);
    } else if (o[2] < zlo || o[2] >= zhi) {
      continue;
    }
    if (t0r > t1r) continue;
    const double xa = o[0] + t0r * (p[0] - o[0]), xb = o[0] + t1r * (p[0] - o[0]);
    const double ya = o[1] + t0r * (p[1] - o[1]), yb = o[1] + t1r * (p[1] - o[1]);
    // Window (i, j) covers centre +- half: i from the lowest to the highest centre within reach.
    const auto first = [&](double lo, double origin) {
      return static_cast<long>(std::max(0.0, std::ceil((lo - half - origin) / opt_.patch - 0.5)));
    };
    const auto last = [&](double hi, double origin, std::size_t n) {
      return static_cast<long>(std::min(double(n) - 1, std::floor((hi + half - origin) / opt_.patch - 0.5)));
    };
    const long i0 = first(std::min(xa, xb), opt_.x0), i1 = last(std::max(xa, xb), opt_.x0, nx_);
    const long j0 = first(std::min(ya, yb), opt_.y0), j1 = last(std::max(ya, yb), opt_.y0, ny_);
    for (long j = j0; j <= j1; ++j)
      for (long i = i0; i <= i1; ++i) changed[std::size_t(j) * nx_ + std::size_t(i)] = 1;
  }
  std::vector<std::size_t> todo;
  for (std::size_t q = 0; q < changed.size(); ++q)
    if (changed[q]) todo.push_back(q);
  const ScanReport c = classify(todo);
  r.patches_evaluated = c.patches_evaluated;
  r.classify_ms = c.classify_ms;
  return r;
}

AreaDetector::ScanReport AreaDetector::evaluate_all() {
  std::vector<std::size_t> all(nx_ * ny_);
  for (std::size_t q = 0; q < all.size(); ++q) all[q] = q;
  return classify(all);
}

AreaDetector::ScanReport AreaDetector::classify(const std::vector<std::size_t>& patches) {
  const auto t0 = std::chrono::steady_clock::now();
  ScanReport r;
  const std::size_t s = opt_.window.size;
  const bool logodds = opt_.model == ops::OccupancyModel::binary_logodds;
  const Tensor& source = grid_.channel(logodds ? "log_odds" : "hits");
  const bool density = opt_.model == ops::OccupancyModel::density;
  for (std::size_t at = 0; at < patches.size(); at += opt_.max_batch) {
    const std::size_t n = std::min(opt_.max_batch, patches.size() - at);
    if (batch_grid_.shape() != Shape{n, s, s, s}) {
      batch_grid_ = ctx_->tensor(source.dtype(), {n, s, s, s});
      batch_passes_ = density ? ctx_->tensor(DType::u32, {n, s, s, s}) : Tensor{};
    }
    for (std::size_t b = 0; b < n; ++b) {
      const std::size_t q = patches[at + b];
      const auto c = centre(q % nx_, q / nx_);
      const maps::VoxelBox w = opt_.window.box(c[0], c[1], opt_.ground_z);
      const ops::GridCoord lo{w.lo[0] - grid_.origin()[0], w.lo[1] - grid_.origin()[1], w.lo[2] - grid_.origin()[2]};
      ops::grid_read(*ctx_, grid_.geometry(), source, lo, batch_grid_.slice(0, b, b + 1));
      if (density) ops::grid_read(*ctx_, grid_.geometry(), grid_.channel("passes"), lo, batch_passes_.slice(0, b, b + 1));
    }
    const Tensor p = classifier_.classify_on_device(opt_.model, batch_grid_, batch_passes_);
    const std::vector<float> probs = p.download<float>();
    for (std::size_t b = 0; b < n; ++b) {
      safety_[patches[at + b]] = probs[2 * b + 1];
      ++evaluations_[patches[at + b]];
    }
    r.patches_evaluated += n;
  }
  r.classify_ms = ms_since(t0);
  return r;
}

AreaDetector::Best AreaDetector::best() const {
  Best b;
  for (std::size_t q = 0; q < safety_.size(); ++q)
    if (!std::isnan(safety_[q]) && (std::isnan(b.p) || safety_[q] > b.p)) b = {q % nx_, q / nx_, safety_[q]};
  return b;
}

}  // namespace umwelt::lz
