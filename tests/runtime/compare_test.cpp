// The comparison helpers are the judges of every conformance test, so they
// are tested too: each must fail where it should.
#include <cmath>
#include <limits>

#include "support/compare.hpp"

namespace umwelt::test {
namespace {
const float kNan = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

TEST(Compare, AllWithinAcceptsInsideAndRejectsOutsideTheBound) {
  EXPECT_TRUE(all_within({1.0f, 2.0f}, {1.0, 2.0}, {0, 0}));
  EXPECT_TRUE(all_within({1.5f}, {1.0}, {0.5}));
  EXPECT_FALSE(all_within({1.5f}, {1.0}, {0.49}));
  EXPECT_FALSE(all_within({1.0f, 2.0f}, {1.0, 2.5}, {0.1, 0.1}));  // a later element
  EXPECT_FALSE(all_within({1.0f}, {1.0, 1.0}, {0, 0}));            // sizes
}

TEST(Compare, AllWithinTreatsNanAndInfinityStrictly) {
  EXPECT_TRUE(all_within({kNan}, {double(kNan)}, {0}));
  EXPECT_FALSE(all_within({kNan}, {1.0}, {1e9}));
  EXPECT_FALSE(all_within({1.0f}, {double(kNan)}, {1e9}));
  EXPECT_TRUE(all_within({kInf}, {double(kInf)}, {0}));
  EXPECT_FALSE(all_within({kInf}, {-double(kInf)}, {1e300}));
  EXPECT_FALSE(all_within({3e38f}, {double(kInf)}, {1e300}));
}

TEST(Compare, AllSameIsBitExact) {
  EXPECT_TRUE(all_same({1.f, kNan}, {1.f, kNan}));
  EXPECT_FALSE(all_same({0.f}, {-0.f}));
  EXPECT_FALSE(all_same({1.f}, {std::nextafter(1.f, 2.f)}));
  EXPECT_FALSE(all_same({kNan}, {0.f}));
  EXPECT_FALSE(all_same({1.f}, {1.f, 1.f}));
}

TEST(Compare, AllEqualComparesEveryElement) {
  EXPECT_TRUE(all_equal<int>({1, 2, 3}, {1, 2, 3}));
  EXPECT_FALSE(all_equal<int>({1, 2, 3}, {1, 2, 4}));
  EXPECT_FALSE(all_equal<int>({1, 2}, {1, 2, 3}));
}

TEST(Compare, RandomFloatsAreSeededAndInRange) {
  auto a = random_floats(1000, 3, -2.f, 5.f), b = random_floats(1000, 3, -2.f, 5.f), c = random_floats(1000, 4, -2.f, 5.f);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  for (float v : a) {
    EXPECT_GE(v, -2.f);
    EXPECT_LE(v, 5.f);
  }
}

}  // namespace
}  // namespace umwelt::test
