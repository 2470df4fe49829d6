// Separate contexts in parallel threads (context.hpp's contract): created at
// the same moment (PoCL crashed in concurrent device enumeration), then used at
// once, on every backend; each thread's result equals the oracle's.
#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

class Threads : public BackendTest {};

TEST_P(Threads, SeparateContextsCreatedAndUsedInParallel) {
  constexpr int kThreads = 4;
  const auto x = random_floats(100000, 21);
  const auto ref = naive::sum(x);
  std::atomic<int> ready{0};
  std::vector<std::string> errors(kThreads);
  std::vector<float> sums(kThreads, -1.f);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      ++ready;
      while (ready.load() < kThreads) std::this_thread::yield();  // start together
      try {
        ContextOptions o;
        o.backend = std::string(to_string(GetParam().backend));
        o.device_index = GetParam().index;
        for (int round = 0; round < 3; ++round) {
          Context c(o);
          Tensor in = c.tensor(DType::f32, {x.size()}), s = c.tensor(DType::f32, {1});
          in.upload(x);
          ops::reduce(c, ops::ReduceOp::sum, in, s);
          sums[static_cast<std::size_t>(t)] = s.download<float>()[0];
        }
      } catch (const std::exception& e) {
        errors[static_cast<std::size_t>(t)] = e.what();
      }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_EQ(errors[static_cast<std::size_t>(t)], "") << "thread " << t;
    EXPECT_NEAR(sums[static_cast<std::size_t>(t)], ref.sum, 48 * kEps32 * ref.abs_sum) << "thread " << t;
  }
  // Bit-identical across threads: the reduction order does not depend on them.
  for (int t = 1; t < kThreads; ++t) EXPECT_EQ(sums[static_cast<std::size_t>(t)], sums[0]);
}

TEST_P(Threads, DiscoveryFromParallelThreadsAgrees) {
  const auto first = discover_devices();
  std::vector<std::vector<BackendReport>> seen(4);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < seen.size(); ++t) threads.emplace_back([&, t] { seen[t] = discover_devices(); });
  for (auto& th : threads) th.join();
  for (const auto& s : seen) {
    ASSERT_EQ(s.size(), first.size());
    for (std::size_t b = 0; b < s.size(); ++b) {
      EXPECT_EQ(s[b].devices.size(), first[b].devices.size()) << to_string(s[b].backend) << ": " << s[b].unavailable_reason;
      EXPECT_EQ(s[b].unavailable_reason, first[b].unavailable_reason);
    }
  }
}

UMWELT_INSTANTIATE_BACKENDS(Threads);

}  // namespace
}  // namespace umwelt::test
