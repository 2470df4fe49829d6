// Scrolling the 400^3 / 0.25 m counter grid (hits + passes, u32) by one voxel
// on the cpu backend, along each axis, against memset of the same slab bytes
// (the speed of light: the entered slab has to be written once) in the same
// run. Goal: a 1-voxel scroll under 1 ms. Prints medians and the ratios.
//
// Second peer: memset of the cache lines an x slab touches. Bricks are 8
// voxels wide in x, so a 1-voxel x slab writes 4 bytes of every 32 and touches
// every line of 2500 bricks per channel (10 MB for the 1.3 MB of voxels);
// y and z slabs touch whole 32-byte rows / 256-byte layers. scroll_x8 moves 8
// voxels along x for the same lines (scroll_to's slack amortises this way).
// Third peer, the floor for this layout: a plain single-threaded loop that
// zeroes the same slab voxels of both channels in place (mapped, through
// GridGeometry::index) — what a hand-written clear of the brick grid costs.
//
//   build/bench/umwelt_bench_maps
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "support.hpp"
#include "umwelt/maps/vdb_store.hpp"
#include "umwelt/maps/voxel_grid.hpp"
#include "umwelt/umwelt.hpp"

namespace {
using namespace umwelt;
using Clock = std::chrono::steady_clock;

constexpr std::uint32_t kDim = 400;
constexpr std::size_t kSlabBytes = std::size_t{kDim} * kDim * 4 * 2;  // one voxel layer of two u32 channels
constexpr std::size_t kXLineBytes = kSlabBytes * 8;                      // the bricks an x slab cuts through

std::map<std::string, std::vector<double>>& seconds() {
  static std::map<std::string, std::vector<double>> s;
  return s;
}

Context& cpu_context() {
  static std::unique_ptr<Context> ctx;
  if (!ctx) {
    ContextOptions o;
    o.backend = "cpu";
    o.threads = bench::threads_from_env();
    ctx = std::make_unique<Context>(o);
  }
  return *ctx;
}

maps::VoxelGrid& grid() {
  static std::unique_ptr<maps::VoxelGrid> g;
  if (!g) {
    g = std::make_unique<maps::VoxelGrid>(cpu_context(), maps::WorldPoint{0, 0, 40}, 0.25f,
                                          std::array<std::uint32_t, 3>{kDim, kDim, kDim});
    cpu_context().finish();
  }
  return *g;
}

const char* const kScrollNames[4] = {"scroll_x", "scroll_y", "scroll_z", "scroll_x8"};

void bench_scroll(benchmark::State& state, int axis) {
  maps::VoxelGrid& g = grid();
  for (auto _ : state) {
    // Always forward: each iteration clears another physical layer, cold in
    // the cache as it is when a vehicle drives on (back and forth would keep
    // re-clearing two layers that stay cached).
    std::int32_t d[3] = {0, 0, 0};
    d[axis % 3] = axis == 3 ? 8 : 1;
    const auto t0 = Clock::now();
    g.scroll(d[0], d[1], d[2]);
    cpu_context().finish();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    state.SetIterationTime(s);
    seconds()[kScrollNames[axis]].push_back(s);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * kSlabBytes));
}

// With a VdbStore attached: the x slab that leaves is read back and stored,
// the one that enters is looked up (the store is filled with the grid's
// content first, so half the slabs it returns hold data).
void bench_scroll_store(benchmark::State& state) {
  Context& ctx = cpu_context();
  maps::VoxelGrid g(ctx, {0.f, 0.f, 40.f}, 0.25f, {kDim, kDim, kDim});
  maps::VdbStore store(0.25f);
  {
    maps::DenseBlock b;
    b.box = g.roi();
    b.box.size[0] = 16;
    b.bits.assign(b.box.count(), 0u);
    for (std::size_t i = 0; i < b.bits.size(); i += 3) b.bits[i] = static_cast<std::uint32_t>(i);
    store.store("hits", b);
  }
  g.set_store(&store);
  int step = 0;
  for (auto _ : state) {
    const std::int32_t d = (step++ / 8) % 2 ? 1 : -1;  // sweeps of 8 across the stored region
    const auto t0 = Clock::now();
    g.scroll(d, 0, 0);
    ctx.finish();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    state.SetIterationTime(s);
    seconds()["scroll_x_store"].push_back(s);
  }
}

const char* const kPlainNames[3] = {"plain_x", "plain_y", "plain_z"};

void bench_plain(benchmark::State& state, int axis) {
  maps::VoxelGrid& g = grid();
  const GridGeometry geom = g.geometry();
  const Mapping hits = g.channel("hits").buffer().map(), passes = g.channel("passes").buffer().map();
  std::uint32_t* chans[2] = {hits.as<std::uint32_t>().data(), passes.as<std::uint32_t>().data()};
  std::uint32_t layer = 0;
  for (auto _ : state) {
    layer = (layer + 7) % kDim;  // another layer each time (as scrolling on)
    const auto t0 = Clock::now();
    for (std::uint32_t* c : chans)
      for (std::uint32_t v = 0; v < kDim; ++v)
        for (std::uint32_t u = 0; u < kDim; ++u) {
          const std::size_t i = axis == 0 ? geom.index(layer, u, v) : axis == 1 ? geom.index(u, layer, v)
                                                                              : geom.index(u, v, layer);
          c[i] = 0u;
        }
    benchmark::ClobberMemory();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    state.SetIterationTime(s);
    seconds()[kPlainNames[axis]].push_back(s);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * kSlabBytes));
}

void bench_memset(benchmark::State& state, std::size_t bytes) {
  const std::string name = bytes == kSlabBytes ? "memset_slab" : "memset_lines";
  std::vector<unsigned char> slab(bytes, 1);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::memset(slab.data(), 0, slab.size());
    benchmark::DoNotOptimize(slab.data());
    benchmark::ClobberMemory();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    state.SetIterationTime(s);
    seconds()[name].push_back(s);
    slab[0] = 1;
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const char* const* names = kScrollNames;
  for (int a = 0; a < 4; ++a)
    benchmark::RegisterBenchmark(names[a], bench_scroll, a)->Iterations(200)->UseManualTime()->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("scroll_x_store", bench_scroll_store)->Iterations(32)->UseManualTime()->Unit(benchmark::kMillisecond);
  for (int a = 0; a < 3; ++a)
    benchmark::RegisterBenchmark(kPlainNames[a], bench_plain, a)->Iterations(50)->UseManualTime()->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("memset_slab", bench_memset, kSlabBytes)->Iterations(200)->UseManualTime()->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("memset_lines", bench_memset, kXLineBytes)->Iterations(200)->UseManualTime()->Unit(benchmark::kMicrosecond);
  benchmark::RunSpecifiedBenchmarks();

  const double peer = bench::median(seconds()["memset_slab"]);
  const double lines = bench::median(seconds()["memset_lines"]);
  std::printf("\n== 1-voxel scroll of a 400^3 grid, hits + passes u32 (%.1f MiB), cpu backend, %d threads, %s ==\n",
              static_cast<double>(grid().bytes()) / (1 << 20), bench::threads_from_env(), bench::cpu_name().c_str());
  std::printf("memset of the slab bytes (%.2f MB): %.1f us; of the lines an x slab touches (%.2f MB): %.1f us\n",
              kSlabBytes / 1e6, peer * 1e6, kXLineBytes / 1e6, lines * 1e6);
  std::printf("%-10s %12s %16s %16s %16s\n", "op", "median us", "/ memset_slab", "/ memset_lines", "/ plain loop");
  for (int a = 0; a < 3; ++a)
    std::printf("%-10s %12.1f   (plain single-thread loop over the same slab voxels)\n", kPlainNames[a],
                bench::median(seconds()[kPlainNames[a]]) * 1e6);
  for (int a = 0; a < 4; ++a) {
    const char* n = names[a];
    const double s = bench::median(seconds()[n]);
    if (s == 0 || peer == 0 || lines == 0) continue;
    // scroll_x8 is shown against the 1-layer loop: both touch the same cache lines.
    const double plain = bench::median(seconds()[kPlainNames[a % 3]]);
    std::printf("%-10s %12.1f %15.1fx %15.2fx %15.2fx%s\n", n, s * 1e6, s / peer, s / lines, plain > 0 ? s / plain : 0.0,
                s < 1e-3 ? "" : "  (goal < 1 ms missed)");
  }
  if (const double st = bench::median(seconds()["scroll_x_store"]); st > 0)
    std::printf("scroll_x with a VdbStore (slab out to the store, slab in from it): %.1f ms\n", st * 1e3);
  benchmark::Shutdown();
  return 0;
}
