// The reactive arc planner (pipelines/trail, thesis 5.3.4): one plan over the issue's
// 400 x 400 label map of 0.25 m cells (31 arcs x 7 copies x 80 samples; the goal:
// <= 1 ms), next to a peer in the same run: a plain loop scoring the same arcs without the
// precomputed library (each sample's point from sin/cos where it is needed, the rewards
// summed as they come). Both pick the same arc (checked). Prints medians and the ratio;
// the planner is single-threaded, so this is one core.
//
//   build/bench/umwelt_bench_trail_planner
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "support.hpp"
#include "umwelt/trail/planner.hpp"

namespace {
using Clock = std::chrono::steady_clock;
using namespace umwelt;
constexpr double kPi = 3.14159265358979323846;

std::map<std::string, std::vector<double>>& seconds() {
  static std::map<std::string, std::vector<double>> s;
  return s;
}

// A winding trail through grass with clutter (rocks, shrubs), the vehicle on it at the centre.
struct Scene {
  std::vector<std::uint32_t> labels;
  trail::LabelGridView view;
  double x = 0.1, y = 0, yaw = 0.2;
  Scene() : labels(400u * 400u) {
    std::uint32_t seed = 7;
    for (std::uint32_t j = 0; j < 400; ++j)
      for (std::uint32_t i = 0; i < 400; ++i) {
        const double wx = -50 + (i + 0.5) * 0.25, wy = -50 + (j + 0.5) * 0.25;
        const double centre = 4 * std::sin(2 * kPi * wx / 60);
        std::uint32_t l = std::abs(wy - centre) <= 1.6 ? (int(std::floor(wx / 15)) % 2 ? 2u : 0u) : 1u;
        seed = seed * 1664525u + 1013904223u;
        if ((seed >> 24) < 6) l = (seed >> 8) % 2 ? 4u : 5u;  // ~2% clutter
        if (wx > 30) l = trail::kUnknownLabel;                 // not yet seen
        labels[std::size_t(j) * 400 + i] = l;
      }
    view = {labels, 400, 400, 0.25, -50, -50};
  }
};
const Scene& scene() {
  static const Scene s;
  return s;
}
const trail::ArcPlanner& planner() {
  static const trail::ArcPlanner p;
  return p;
}

// The peer: the same score (planner.hpp), every point computed in the loop.
trail::Plan plain_plan(const trail::PlannerConfig& c, const std::vector<float>& reward, const trail::LabelGridView& m,
                       double x, double y, double yaw) {
  trail::Plan out{0, -1, {}};
  const int n = int(std::lround(c.length / c.sample_step));
  for (double wd = c.yaw_rate_min_deg; wd <= c.yaw_rate_max_deg + 1e-9; wd += c.yaw_rate_step_deg) {
    const double w = wd * kPi / 180;
    double score = 0;
    for (int j = 0; j < c.shifts; ++j) {
      const double d = (j - (c.shifts - 1) / 2.0) * c.vehicle_width / (c.shifts - 1);
      for (int k = 1; k <= n; ++k) {
        const double s = c.length * k / n, th = w * s / c.speed;
        const double px = w == 0 ? s : std::sin(th) * c.speed / w, py = w == 0 ? 0 : (1 - std::cos(th)) * c.speed / w;
        const double vx = px - d * std::sin(th), vy = py + d * std::cos(th);
        const double wx = x + std::cos(yaw) * vx - std::sin(yaw) * vy, wy = y + std::sin(yaw) * vx + std::cos(yaw) * vy;
        const double gx = std::floor((wx - m.x0) / m.resolution), gy = std::floor((wy - m.y0) / m.resolution);
        if (gx < 0 || gy < 0 || gx >= m.cells_x || gy >= m.cells_y) continue;
        const std::uint32_t l = m.labels[std::size_t(gy) * m.cells_x + std::size_t(gx)];
        if (l < reward.size()) score += reward[l];
      }
    }
    out.arcs.push_back({wd, score});
    // A tolerance: this sum's order differs from the planner's label counts.
    if (score > out.score + 1e-6 || (std::abs(score - out.score) <= 1e-6 && std::abs(wd) < std::abs(out.yaw_rate_deg)))
      out.yaw_rate_deg = wd, out.score = score;
  }
  return out;
}

void bench_plan(benchmark::State& state) {
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const trail::Plan p = planner().plan(scene().view, scene().x, scene().y, scene().yaw);
    benchmark::DoNotOptimize(p.score);
    seconds()["plan"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
}

void bench_plain(benchmark::State& state) {
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const trail::Plan p = plain_plan(planner().config(), planner().config().reward, scene().view, scene().x, scene().y,
                                     scene().yaw);
    benchmark::DoNotOptimize(p.score);
    seconds()["plain"].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("trail/plan_400x400", bench_plan)->Iterations(200)->Unit(benchmark::kMicrosecond)->UseRealTime();
  benchmark::RegisterBenchmark("peer/plain_loop", bench_plain)->Iterations(200)->Unit(benchmark::kMicrosecond)->UseRealTime();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  using umwelt::bench::median;
  const trail::Plan a = planner().plan(scene().view, scene().x, scene().y, scene().yaw);
  const trail::Plan b = plain_plan(planner().config(), planner().config().reward, scene().view, scene().x, scene().y,
                                   scene().yaw);
  const std::size_t points = planner().library().size() * planner().library()[0].size();
  std::printf("\n== trail planner, one core (%s); medians ==\n", umwelt::bench::cpu_name().c_str());
  std::printf("library: %zu arcs x %d copies x %zu samples = %zu map lookups; chosen %+.0f deg/s (score %.1f), plain "
              "loop %+.0f deg/s (%.1f)%s\n",
              planner().library().size(), planner().config().shifts, planner().samples_per_copy(), points,
              a.yaw_rate_deg, a.score, b.yaw_rate_deg, b.score, a.yaw_rate_deg == b.yaw_rate_deg ? "" : "  MISMATCH");
  if (!seconds()["plan"].empty()) {
    const double plan = median(seconds()["plan"]);
    std::printf("plan over 400x400 cells of 0.25 m: %.1f us (goal <= 1000 us)\n", plan * 1e6);
    if (!seconds()["plain"].empty())
      std::printf("peer plain loop, same scoring without precomputation: %.1f us -> plain / plan = %.2fx\n",
                  median(seconds()["plain"]) * 1e6, median(seconds()["plain"]) / plan);
  }
  benchmark::Shutdown();
  return a.yaw_rate_deg == b.yaw_rate_deg ? 0 : 1;
}
