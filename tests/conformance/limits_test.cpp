// Device limits on every backend: buffers past lavapipe's 128 MiB descriptor
// range, dispatches past 65535 work-groups, allocations past the device
// maximum or the budget, and injected allocation failures.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

class Limits : public BackendTest {};

TEST_P(Limits, BufferLargerThan128MiB) {
  const std::size_t n = (160u << 20) / 4;  // 160 MiB of f32
  Tensor a = ctx().tensor(DType::f32, {n});
  Tensor b = ctx().tensor(DType::f32, {n});
  ops::fill(ctx(), a, 1.f);
  ops::scale_shift(ctx(), a, b, 2.f, 1.f);  // 3 everywhere
  // Overwrite a tail region past 128 MiB with distinct values and add it in.
  const std::size_t tail = n - 1000;
  std::vector<float> t(1000);
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = float(i);
  a.buffer().upload(t, tail);
  ops::add(ctx(), a, b, b);
  auto got = b.download<float>();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) bad += got[i] != (i >= tail ? float(i - tail) + 3.f : 4.f);
  EXPECT_EQ(bad, 0u);
  Tensor s = ctx().tensor(DType::f32, {1});
  ops::reduce(ctx(), ops::ReduceOp::sum, b, s);
  double want = 0;
  for (float v : got) want += v;
  EXPECT_NEAR(s.download<float>()[0], want, 48 * kEps32 * want);
  Tensor arg = ctx().tensor(DType::u32, {1});
  ops::reduce(ctx(), ops::ReduceOp::argmax, b, arg);
  EXPECT_EQ(arg.download<std::uint32_t>()[0], n - 1);
}

TEST_P(Limits, ScatterIntoGridLargerThan128MiB) {
  const std::size_t cells = (144u << 20) / 4;
  Tensor grid = ctx().tensor(DType::u32, {cells}), dropped = ctx().tensor(DType::u32, {1});
  ops::fill(ctx(), grid, 0u);
  ops::fill(ctx(), dropped, 0u);
  std::vector<std::uint32_t> idx = {0, static_cast<std::uint32_t>(cells - 1), static_cast<std::uint32_t>(cells - 1),
                                    static_cast<std::uint32_t>(cells / 2 + 12345), static_cast<std::uint32_t>(cells)};
  Tensor ti = ctx().tensor(DType::u32, {idx.size()});
  ti.upload(idx);
  ops::scatter_add(ctx(), ti, Tensor(), grid, dropped);
  auto g = grid.buffer().download_as<std::uint32_t>();
  EXPECT_EQ(g[0], 1u);
  EXPECT_EQ(g[cells - 1], 2u);
  EXPECT_EQ(g[cells / 2 + 12345], 1u);
  std::uint64_t total = 0;
  for (auto v : g) total += v;
  EXPECT_EQ(total, 4u);
  EXPECT_EQ(dropped.download<std::uint32_t>()[0], 1u);
}

TEST_P(Limits, DispatchLargerThanTheGroupCountLimit) {
  const std::size_t n = (std::size_t(1) << 24) + 1001;  // > 65535 groups of 256
  auto xa = random_floats(n, 1), xb = random_floats(n, 2);
  Tensor a = ctx().tensor(DType::f32, {n}), b = ctx().tensor(DType::f32, {n}), o = ctx().tensor(DType::f32, {n});
  a.upload(xa);
  b.upload(xb);
  Event ev = ops::add(ctx(), a, b, o);
  const std::uint64_t per_dispatch = std::uint64_t(ctx().device().max_group_count[0]) * ctx().work_group_size();
  EXPECT_EQ(ev.dispatch_count(), (n + per_dispatch - 1) / per_dispatch);
  auto got = o.download<float>();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) bad += got[i] != xa[i] + xb[i];
  EXPECT_EQ(bad, 0u);

  // scatter_add over as many indices: every cell of a 1024-cell grid hit n/1024 times.
  std::vector<std::uint32_t> idx(n);
  for (std::size_t i = 0; i < n; ++i) idx[i] = static_cast<std::uint32_t>(i % 1024);
  Tensor ti = ctx().tensor(DType::u32, {n}), tg = ctx().tensor(DType::u32, {1024}), td = ctx().tensor(DType::u32, {1});
  ti.upload(idx);
  ops::fill(ctx(), tg, 0u);
  ops::fill(ctx(), td, 0u);
  ops::scatter_add(ctx(), ti, Tensor(), tg, td);
  auto g = tg.download<std::uint32_t>();
  for (std::size_t c = 0; c < 1024; ++c) ASSERT_EQ(g[c], n / 1024 + (c < n % 1024 ? 1 : 0)) << "cell " << c;
  // And a reduction over it.
  Tensor s = ctx().tensor(DType::f32, {1});
  ops::reduce(ctx(), ops::ReduceOp::max, a, s);
  EXPECT_EQ(s.download<float>()[0], naive::max(xa));
}

ContextOptions options_for(const DeviceParam& p) {
  ContextOptions o;
  o.backend = std::string(to_string(p.backend));
  o.device_index = p.index;
  return o;
}

void expect_oom(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "allocation succeeded; expected an error mentioning `" << needle << "`";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::out_of_memory) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST_P(Limits, AllocationOverTheDeviceMaximumIsAnError) {
  const std::uint64_t max = ctx().device().max_allocation;
  expect_oom([&] { ctx().alloc(static_cast<std::size_t>(max) + 1); }, "maximum");
  Buffer ok = ctx().alloc(1024);  // the context still works
  ok.upload(std::vector<float>(256, 1.f));
  EXPECT_EQ(ok.download_as<float>()[255], 1.f);
}

TEST_P(Limits, MemoryBudgetIsEnforcedAndReleased) {
  ContextOptions o = options_for(GetParam());
  o.memory_budget = 1 << 20;
  Context c(o);
  EXPECT_EQ(c.memory_budget(), 1u << 20);
  Buffer kept = c.alloc(600 << 10);
  kept.upload(std::vector<std::uint32_t>((600 << 10) / 4, 42u));
  // What the backend holds for the transfers (the Vulkan staging ring) counts too.
  const std::uint64_t staging = c.bytes_in_use() - (600u << 10);
  EXPECT_LE(c.bytes_in_use(), c.memory_budget());
  expect_oom([&] { c.alloc(600 << 10); }, "budget");
  // Nothing already held is lost.
  EXPECT_EQ(kept.download_as<std::uint32_t>().back(), 42u);
  {
    Buffer more = c.alloc((1 << 20) - (600 << 10) - staging);  // exactly what is left
    EXPECT_EQ(c.bytes_in_use(), c.memory_budget());
    expect_oom([&] { c.alloc(1); }, "budget");
  }
  EXPECT_EQ(c.bytes_in_use(), (600u << 10) + staging);
  kept = Buffer();
  EXPECT_EQ(c.bytes_in_use(), staging);
  Buffer again = c.alloc((1 << 20) - staging);
  EXPECT_EQ(again.bytes(), (1u << 20) - staging);
}

// The Vulkan staging ring of queued transfers is host memory the context holds:
// it counts in bytes_in_use, grows only into a quarter of what the budget still
// allows (the copies then go in smaller parts), and a budget that cannot hold
// even its smallest size is refused when the context is made.
TEST_P(Limits, StagingForQueuedTransfersStaysInTheBudget) {
  const bool vulkan = GetParam().backend == Backend::vulkan;
  const std::size_t n = std::size_t{3} << 20;
  std::vector<std::uint8_t> src(n), back(n, 0);
  std::uint64_t x = 7;
  for (auto& byte : src) byte = static_cast<std::uint8_t>((x = x * 6364136223846793005ull + 1442695040888963407ull) >> 56);
  auto round_trip = [&](Context& c, std::size_t bytes) {
    Buffer buf = c.alloc(bytes);
    std::fill(back.begin(), back.end(), std::uint8_t{0});
    Event up = buf.upload_async(src.data(), bytes, 0);
    Event down = buf.download_async(back.data(), bytes, 0);
    down.wait();
    EXPECT_TRUE(up.done());
    EXPECT_EQ(std::memcmp(src.data(), back.data(), bytes), 0);
    EXPECT_LE(c.bytes_in_use(), c.memory_budget());
  };

  ContextOptions o = options_for(GetParam());
  o.memory_budget = n + (100 << 10);
  Context c(o);
  const std::uint64_t reserved = c.bytes_in_use();  // the smallest ring, taken up front
  EXPECT_EQ(reserved > 0, vulkan);
  round_trip(c, n);
  round_trip(c, n);
  if (vulkan) {
    EXPECT_GT(c.bytes_in_use(), reserved) << "the ring did not grow";
    EXPECT_LE(c.bytes_in_use(), reserved + (100 << 10) / 4) << "the ring took more than a quarter of the room";
  } else {
    EXPECT_EQ(c.bytes_in_use(), 0u);  // no staging of its own
  }

  // A buffer that leaves the ring no room to grow: the copy goes in small parts.
  ContextOptions tight = options_for(GetParam());
  tight.memory_budget = (1 << 20) + 4096 + 1024;
  Context t(tight);
  const std::uint64_t before = t.bytes_in_use();
  round_trip(t, 1 << 20);
  EXPECT_EQ(t.bytes_in_use(), before);

  ContextOptions tiny = options_for(GetParam());
  tiny.memory_budget = 1000;
  if (vulkan) {
    expect_oom([&] { Context z(tiny); }, "staging ring");
  } else {
    Context z(tiny);
    EXPECT_EQ(z.bytes_in_use(), 0u);
  }
}

// Fail the i-th allocation for every i a reduction makes: each run either
// succeeds with the right answer or reports out_of_memory, and the context
// stays usable afterwards.
TEST_P(Limits, InjectedAllocationFailureAtEveryStep) {
  UMWELT_REQUIRE_FAULT_INJECTION();
  auto x = random_floats(300000, 8);
  const auto ref = naive::sum(x);
  // The reduction allocates in, s, and two temporaries (values, indices) per pass.
  const std::size_t block = 16 * ctx().work_group_size();
  int passes = 0;
  for (std::size_t m = x.size(); passes == 0 || m > 1; ++passes) m = (m + block - 1) / block;
  const int allocations = 2 + 2 * passes;
  int failures = 0;
  for (int i = 1; i <= allocations + 1; ++i) {
    ContextOptions o = options_for(GetParam());
    o.fail = "alloc:" + std::to_string(i);
    Context c(o);
    try {
      Tensor in = c.tensor(DType::f32, {x.size()});
      in.upload(x);
      Tensor s = c.tensor(DType::f32, {1});
      ops::reduce(c, ops::ReduceOp::sum, in, s);
      EXPECT_NEAR(s.download<float>()[0], ref.sum, 48 * kEps32 * ref.abs_sum) << "fail at " << i;
    } catch (const Error& e) {
      ++failures;
      EXPECT_EQ(e.code(), ErrorCode::out_of_memory) << e.what();
      EXPECT_NE(std::string(e.what()).find("fault injection"), std::string::npos) << e.what();
    }
    auto still_usable = [&] {
      Tensor after = c.tensor(DType::f32, {16});
      ops::fill(c, after, 3.f);
      EXPECT_EQ(after.download<float>()[15], 3.f) << "context unusable after failing allocation " << i;
    };
    try {
      still_usable();
    } catch (const Error&) {
      still_usable();  // this was the injected allocation; the next one must work
    }
  }
  EXPECT_EQ(failures, allocations);
}

UMWELT_INSTANTIATE_BACKENDS(Limits);

}  // namespace
}  // namespace umwelt::test
