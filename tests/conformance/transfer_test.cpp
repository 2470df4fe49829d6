// Queued (non-blocking) uploads and downloads on every backend: ordered with
// the dispatches around them, correct through the Vulkan staging ring when it
// wraps and grows, and checked like the blocking ones.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <functional>
#include <numeric>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

class Transfer : public BackendTest {};

std::vector<float> iota_floats(std::size_t n, float start) {
  std::vector<float> v(n);
  std::iota(v.begin(), v.end(), start);
  return v;
}

// upload_async -> kernel -> download_async gives what the blocking calls give.
TEST_P(Transfer, QueuedPathEqualsBlockingPath) {
  const std::size_t n = 50000;
  const std::vector<float> x = iota_floats(n, -100.f);
  Tensor a = ctx().tensor(DType::f32, {n}), b = ctx().tensor(DType::f32, {n});

  a.upload(x);
  ops::scale_shift(ctx(), a, b, 0.5f, 3.f);
  const std::vector<float> blocking = b.download<float>();

  ops::fill(ctx(), a, 0.f);
  ops::fill(ctx(), b, 0.f);
  std::vector<float> queued;
  Event up = a.upload_async(x);
  ops::scale_shift(ctx(), a, b, 0.5f, 3.f);
  Event down = b.download_async(queued);
  down.wait();
  EXPECT_TRUE(up.done());
  EXPECT_TRUE(down.done());
  ASSERT_EQ(queued.size(), n);
  EXPECT_TRUE(all_same(queued, blocking));
  EXPECT_EQ(queued[0], -47.f);
  EXPECT_EQ(queued[n - 1], 0.5f * float(n - 1 - 100) + 3.f);
}

// Each upload goes into the buffer a queued add still reads, each download
// reads an accumulator later adds change: every transfer must act at its own
// place in the queue (on UMA devices too, where memory is shared).
TEST_P(Transfer, InterleavedWithDispatchesActInQueueOrder) {
  const std::size_t n = 4096;
  const int steps = 40;
  Tensor acc = ctx().tensor(DType::f32, {n}), term = ctx().tensor(DType::f32, {n});
  ops::fill(ctx(), acc, 0.f);
  std::vector<std::vector<float>> terms(steps), partial(steps);
  std::vector<Event> events;
  for (int i = 0; i < steps; ++i) {
    terms[static_cast<std::size_t>(i)] = std::vector<float>(n, float(i + 1));
    events.push_back(term.upload_async(terms[static_cast<std::size_t>(i)]));
    ops::add(ctx(), acc, term, acc);
    events.push_back(acc.download_async(partial[static_cast<std::size_t>(i)]));
  }
  ctx().finish();
  for (const auto& e : events) EXPECT_TRUE(e.done());
  for (int i = 0; i < steps; ++i) {
    const float want = float((i + 1) * (i + 2) / 2);  // 1 + 2 + ... + (i + 1)
    ASSERT_TRUE(all_same(partial[static_cast<std::size_t>(i)], std::vector<float>(n, want))) << "step " << i;
  }
}

// A download of a buffer a queued kernel writes sees that kernel's result,
// and not the result of a kernel queued after it.
TEST_P(Transfer, DownloadSeesTheKernelBeforeItAndNotTheOneAfter) {
  const std::size_t n = 1 << 18;
  Tensor t = ctx().tensor(DType::f32, {n});
  ops::fill(ctx(), t, 7.f);
  std::vector<float> first, second;
  Event e1 = t.download_async(first);
  ops::scale_shift(ctx(), t, t, 2.f, 1.f);
  Event e2 = t.download_async(second);
  e2.wait();
  e1.wait();
  EXPECT_TRUE(all_same(first, std::vector<float>(n, 7.f)));
  EXPECT_TRUE(all_same(second, std::vector<float>(n, 15.f)));
}

// More data in flight than the staging ring holds at its largest (64 MiB),
// in parts of different sizes, one larger than a ring part (16 MiB), with no
// wait in between: the ring wraps, grows and waits for its oldest user.
TEST_P(Transfer, ManyTransfersInFlightBeyondTheStagingRing) {
  const std::size_t mib = std::size_t{1} << 20;
  std::vector<std::size_t> sizes = {20 * mib + 12, 3, 1 * mib + 4};
  while (std::accumulate(sizes.begin(), sizes.end(), std::size_t{0}) < 72 * mib) sizes.push_back(2 * mib + 36);
  const std::size_t total = std::accumulate(sizes.begin(), sizes.end(), std::size_t{0});
  std::vector<std::uint8_t> src(total), dst(total, 0);
  std::uint64_t x = 1;  // an LCG's top bytes: no period a misplaced part could hide behind
  for (auto& byte : src) byte = static_cast<std::uint8_t>((x = x * 6364136223846793005ull + 1442695040888963407ull) >> 56);
  Buffer buf = ctx().alloc(total);
  std::vector<Event> ups, downs;
  std::size_t at = 0;
  for (std::size_t s : sizes) {
    ups.push_back(buf.upload_async(src.data() + at, s, at));
    at += s;
  }
  at = 0;
  for (std::size_t s : sizes) {
    downs.push_back(buf.download_async(dst.data() + at, s, at));
    at += s;
  }
  for (const auto& e : downs) e.wait();
  for (const auto& e : ups) EXPECT_TRUE(e.done());
  ASSERT_EQ(std::memcmp(src.data(), dst.data(), total), 0);
}

TEST_P(Transfer, OffsetsAndOddSizes) {
  Buffer b = ctx().alloc(64);
  std::vector<std::uint8_t> zeros(64, 0), bytes = {1, 2, 3}, back(7, 0xee);
  b.upload(zeros.data(), 64);
  Event e = b.upload_async(bytes.data(), 3, 5);
  b.download_async(back.data(), 7, 3).wait();
  EXPECT_TRUE(e.done());
  EXPECT_EQ(back, (std::vector<std::uint8_t>{0, 0, 1, 2, 3, 0, 0}));
  // The last byte of the buffer, and a tensor view that starts inside it.
  const std::uint8_t last = 0x5a;
  b.upload_async(&last, 1, 63);
  EXPECT_EQ(b.download_as<std::uint8_t>(60, 4), (std::vector<std::uint8_t>{0, 0, 0, 0x5a}));
  Tensor view = Tensor(ctx().alloc(40), DType::i32, {6}, 4);
  const std::vector<std::int32_t> v = {-1, 2, -3, 4, -5, 6};
  view.upload_async(v);
  std::vector<std::int32_t> out;
  view.download_async(out).wait();
  EXPECT_EQ(out, v);
  std::array<std::int32_t, 6> fixed{};
  view.download_async(std::span<std::int32_t>(fixed)).wait();
  EXPECT_TRUE(std::equal(fixed.begin(), fixed.end(), v.begin()));
  EXPECT_THROW(view.download_async(std::span<std::int32_t>(fixed).first(5)), Error);
  EXPECT_EQ(view.buffer().download_as<std::int32_t>(4, 6), v);
}

TEST_P(Transfer, ZeroBytesIsAnAlreadyCompleteEvent) {
  Buffer b = ctx().alloc(16);
  float x = 1.f;
  Event up = b.upload_async(&x, 0, 16);  // at the very end: still in range
  Event down = b.download_async(nullptr, 0);
  EXPECT_TRUE(up.done());
  EXPECT_TRUE(down.done());
  EXPECT_EQ(up.dispatch_count(), 0u);
  EXPECT_EQ(down.device_ns(), 0u);
  EXPECT_THROW(b.upload_async(&x, 0, 17), Error);
}

void expect_error_naming(const std::function<void()>& f, const std::vector<std::string>& words) {
  try {
    f();
    ADD_FAILURE() << "no Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
    for (const auto& w : words) EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what() << " lacks " << w;
  }
}

TEST_P(Transfer, OutOfRangeIsAnErrorNamingBothSizes) {
  Buffer b = ctx().alloc(64);
  std::vector<float> host(32);
  expect_error_naming([&] { b.upload_async(host.data(), 80); }, {"upload_async", "80 bytes", "64-byte buffer"});
  expect_error_naming([&] { b.download_async(host.data(), 8, 60); },
                      {"download_async", "8 bytes", "offset 60", "64-byte buffer"});
  expect_error_naming([&] { b.download_async(host.data(), 1, std::size_t(-1)); }, {"64-byte buffer"});
  expect_error_naming([&] { b.upload_async(nullptr, 4); }, {"upload_async", "null"});
  expect_error_naming([&] { Buffer().download_async(host.data(), 4); }, {"empty Buffer"});
  Tensor t = ctx().tensor(DType::f32, {8});
  std::vector<float> wrong(7);
  EXPECT_THROW(t.upload_async(wrong), Error);
}

// done() alone (no wait) completes a transfer, and a download's data is there
// once it says so; device_ns is the time of the copy.
TEST_P(Transfer, EventsPollAndReportTheCopyTime) {
  const std::size_t n = std::size_t{1} << 20;
  Tensor t = ctx().tensor(DType::f32, {n});
  const std::vector<float> x = iota_floats(n, 0.f);
  Event up = t.upload_async(x);
  std::vector<float> back;
  Event down = t.download_async(back);
  ctx().flush();
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!down.done()) ASSERT_LT(std::chrono::steady_clock::now(), give_up) << "download never done";
  EXPECT_TRUE(up.done());
  EXPECT_TRUE(all_same(back, x));
  EXPECT_GE(down.dispatch_count(), 1u);
  EXPECT_GT(up.device_ns(), 0u);
  EXPECT_GT(down.device_ns(), 0u);
}

// The handle may go before the transfer ran: the queue keeps the buffer.
TEST_P(Transfer, BufferHandleDroppedWhileItsTransfersAreQueued) {
  const std::vector<float> x = iota_floats(10000, 5.f);
  std::vector<float> back;
  Event down;
  {
    Tensor t = ctx().tensor(DType::f32, {x.size()});
    t.upload_async(x);
    ops::scale_shift(ctx(), t, t, -1.f, 0.f);
    down = t.download_async(back);
  }
  down.wait();
  ASSERT_EQ(back.size(), x.size());
  for (std::size_t i = 0; i < x.size(); ++i) ASSERT_EQ(back[i], -x[i]) << i;
}

// The frame loop of bench/frame_loop_bench.cpp, small: double-buffered scans
// uploaded while the previous one is cast, stats downloaded asynchronously,
// give the counters and stats of the blocking loop.
TEST_P(Transfer, DoubleBufferedRayCastingEqualsTheBlockingLoop) {
  GridGeometry g;
  g.roi_min = {-8.f, -8.f, -8.f};
  g.resolution = 0.5f;
  g.dims = {32, 32, 32};
  const int frames = 6;
  const std::size_t rays = 500;
  std::vector<std::vector<float>> points(frames), origins(frames);
  std::uint64_t seed = 12345;
  auto uniform = [&](float lo, float hi) {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * float(seed >> 40) / float(1 << 24);
  };
  for (int f = 0; f < frames; ++f) {
    origins[f] = {uniform(-2, 2), uniform(-2, 2), uniform(-2, 2)};
    for (std::size_t i = 0; i < 3 * rays; ++i) points[f].push_back(uniform(-10, 10));
  }

  auto run = [&](bool overlapped) {
    Tensor hits = ctx().tensor(DType::u32, {g.storage_size()}), passes = ctx().tensor(DType::u32, {g.storage_size()});
    ops::fill(ctx(), hits, 0u);
    ops::fill(ctx(), passes, 0u);
    std::vector<std::vector<std::uint32_t>> stats(frames);
    if (!overlapped) {
      Tensor p = ctx().tensor(DType::f32, {rays, 3}), o = ctx().tensor(DType::f32, {1, 3});
      Tensor s = ctx().tensor(DType::u32, {ops::kRayStats});
      for (int f = 0; f < frames; ++f) {
        p.upload(points[f]);
        o.upload(origins[f]);
        ops::fill(ctx(), s, 0u);
        ops::ray_count(ctx(), g, p, o, {}, hits, passes, s);
        stats[f] = s.download<std::uint32_t>();
      }
    } else {
      Tensor p[2], o[2], s[2];
      for (int k = 0; k < 2; ++k) {
        p[k] = ctx().tensor(DType::f32, {rays, 3});
        o[k] = ctx().tensor(DType::f32, {1, 3});
        s[k] = ctx().tensor(DType::u32, {ops::kRayStats});
      }
      std::vector<Event> downloads(frames);
      p[0].upload_async(points[0]);
      o[0].upload_async(origins[0]);
      for (int f = 0; f < frames; ++f) {
        const int k = f % 2;
        ops::fill(ctx(), s[k], 0u);
        ops::ray_count(ctx(), g, p[k], o[k], {}, hits, passes, s[k]);
        downloads[f] = s[k].download_async(stats[f]);
        ctx().flush();
        if (f + 1 < frames) {  // the next scan goes into the other slot, behind frame f-1's cast
          p[1 - k].upload_async(points[f + 1]);
          o[1 - k].upload_async(origins[f + 1]);
        }
        if (f > 0) downloads[f - 1].wait();
      }
      downloads[frames - 1].wait();
    }
    return std::make_tuple(hits.download<std::uint32_t>(), passes.download<std::uint32_t>(), stats);
  };
  const auto [h0, p0, s0] = run(false);
  const auto [h1, p1, s1] = run(true);
  EXPECT_EQ(h0, h1);
  EXPECT_EQ(p0, p1);
  EXPECT_EQ(s0, s1);
  EXPECT_EQ(s1[frames - 1][ops::kRaysIn], rays);
  EXPECT_GT(std::accumulate(h1.begin(), h1.end(), std::uint64_t{0}), 0u);
}

UMWELT_INSTANTIATE_BACKENDS(Transfer);

}  // namespace
}  // namespace umwelt::test
