#include "support/compare.hpp"

#include <cmath>
#include <cstring>
#include <random>

namespace umwelt::test {

bool same_float(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  std::uint32_t x, y;
  std::memcpy(&x, &a, 4);
  std::memcpy(&y, &b, 4);
  return x == y;
}

testing::AssertionResult all_within(const std::vector<float>& got, const std::vector<double>& want,
                                    const std::vector<double>& bound) {
  if (got.size() != want.size() || bound.size() != want.size())
    return testing::AssertionFailure() << "sizes differ: got " << got.size() << ", want " << want.size() << ", bound "
                                       << bound.size();
  int reported = 0;
  std::size_t bad = 0;
  testing::AssertionResult r = testing::AssertionFailure();
  for (std::size_t i = 0; i < got.size(); ++i) {
    const double g = got[i], w = want[i];
    bool ok;
    if (std::isnan(w) || std::isnan(g)) ok = std::isnan(w) && std::isnan(g);
    else if (std::isinf(w) || std::isinf(g)) ok = g == w;
    else ok = std::abs(g - w) <= bound[i];
    if (!ok) {
      ++bad;
      if (reported++ < 5) r << "\n  [" << i << "] got " << g << " want " << w << " (|d| " << std::abs(g - w) << " > bound " << bound[i] << ")";
    }
  }
  if (bad == 0) return testing::AssertionSuccess();
  return r << "\n  " << bad << " of " << got.size() << " elements out of bounds";
}

testing::AssertionResult all_same(const std::vector<float>& got, const std::vector<float>& want) {
  if (got.size() != want.size()) return testing::AssertionFailure() << "size " << got.size() << " != " << want.size();
  for (std::size_t i = 0; i < got.size(); ++i)
    if (!same_float(got[i], want[i]))
      return testing::AssertionFailure() << "element " << i << ": " << got[i] << " != " << want[i];
  return testing::AssertionSuccess();
}

std::vector<float> random_floats(std::size_t n, std::uint32_t seed, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

}  // namespace umwelt::test
