// Asynchronous submission, events, timing and mapped access on every backend.
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

class Queue : public BackendTest {};

TEST_P(Queue, ManyDispatchesQueuedThenOneWait) {
  const std::size_t n = 100000;
  Tensor acc = ctx().tensor(DType::f32, {n}), one = ctx().tensor(DType::f32, {1});
  ops::fill(ctx(), acc, 0.f);
  ops::fill(ctx(), one, 1.f);
  std::vector<Event> events;
  for (int i = 0; i < 300; ++i) events.push_back(ops::add(ctx(), acc, one, acc));  // past one 256-dispatch batch
  ctx().finish();
  for (const auto& e : events) EXPECT_TRUE(e.done());
  EXPECT_TRUE(all_same(acc.download<float>(), std::vector<float>(n, 300.f)));
}

TEST_P(Queue, EventsReportDeviceTime) {
  const std::size_t n = 1 << 20;
  Tensor a = ctx().tensor(DType::f32, {n});
  Event e = ops::fill(ctx(), a, 1.f);
  e.append(ops::scale_shift(ctx(), a, a, 3.f, 1.f));
  EXPECT_EQ(e.dispatch_count(), 2u);
  e.wait();
  EXPECT_TRUE(e.done());
  EXPECT_GT(e.device_ns(), 0u);
  EXPECT_EQ(a.download<float>()[n - 1], 4.f);
}

TEST_P(Queue, WaitingOnOneEventBeforeFinish) {
  Tensor a = ctx().tensor(DType::f32, {1000});
  Event first = ops::fill(ctx(), a, 5.f);
  ctx().flush();
  first.wait();
  EXPECT_TRUE(first.done());
  Event second = ops::scale_shift(ctx(), a, a, 2.f, 0.f);
  second.wait();
  EXPECT_EQ(a.download<float>()[999], 10.f);
}

TEST_P(Queue, MappedWritesAreSeenByKernelsAndBack) {
  Tensor a = ctx().tensor(DType::f32, {4096});
  {
    Mapping m = a.buffer().map();
    auto s = m.as<float>();
    ASSERT_EQ(s.size(), 4096u);
    for (std::size_t i = 0; i < s.size(); ++i) s[i] = float(i);
  }
  ops::scale_shift(ctx(), a, a, 2.f, 1.f);
  {
    Mapping m = a.buffer().map();
    auto s = m.as<float>();
    for (std::size_t i = 0; i < s.size(); ++i) ASSERT_EQ(s[i], 2.f * float(i) + 1.f) << i;
  }
}

TEST_P(Queue, TransfersOutsideTheBufferAreErrors) {
  Buffer b = ctx().alloc(64);
  std::vector<float> big(20);
  EXPECT_THROW(b.upload(big.data(), 80), Error);
  EXPECT_THROW(b.download(big.data(), 8, 60), Error);
  EXPECT_THROW(Buffer().upload(big.data(), 4), Error);
}

UMWELT_INSTANTIATE_BACKENDS(Queue);

}  // namespace
}  // namespace umwelt::test
