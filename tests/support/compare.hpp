#pragma once
// Comparison helpers for the conformance tests. Float results are checked
// against a bound the test computes from the inputs (e.g. k * eps * sum|terms|),
// never a bare relative error that fails near zero.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace umwelt::test {

constexpr double kEps32 = 1.0 / (1 << 23) / 2;  // unit roundoff of f32, 2^-24

// Same bits, or both NaN.
bool same_float(float a, float b);

// Every element within bound[i] of the reference (NaN must match NaN, an
// infinity must match exactly). Reports the first few mismatches.
testing::AssertionResult all_within(const std::vector<float>& got, const std::vector<double>& want,
                                    const std::vector<double>& bound);
// Bit-exact (NaN matches any NaN).
testing::AssertionResult all_same(const std::vector<float>& got, const std::vector<float>& want);
template <class T>
testing::AssertionResult all_equal(const std::vector<T>& got, const std::vector<T>& want) {
  if (got.size() != want.size())
    return testing::AssertionFailure() << "size " << got.size() << " != " << want.size();
  for (std::size_t i = 0; i < got.size(); ++i)
    if (got[i] != want[i]) return testing::AssertionFailure() << "element " << i << ": " << got[i] << " != " << want[i];
  return testing::AssertionSuccess();
}

std::vector<float> random_floats(std::size_t n, std::uint32_t seed, float lo = -10.f, float hi = 10.f);

}  // namespace umwelt::test
