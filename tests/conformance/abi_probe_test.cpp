// The kernel parameter ABI on every backend: each parameter struct, filled
// with distinct words, goes to the abi_probe kernel of its name, which writes
// every field back as the device read it; each must be the word at that
// field's C++ offset. This checks the field layout of the one definition
// (kernels/shared/umwelt_<family>.h) in C++, OpenCL C and GLSL std430, and
// the runtime's parameter passing (buffer addresses first on Vulkan).
#include <algorithm>
#include <set>

#include "support/backends.hpp"
#include "umwelt/abi_probe.hpp"
#include "umwelt/error.hpp"

namespace umwelt::test {
namespace {

class AbiProbe : public BackendTest {};

// A distinct word per (struct, field) that is also a normal float (no NaN
// payloads or denormals to be flushed on the way).
std::uint32_t word(std::size_t s, std::size_t k) {
  return 0x3f000000u + (static_cast<std::uint32_t>(s) << 12) + 7u * static_cast<std::uint32_t>(k) + 1u;
}

TEST_P(AbiProbe, EveryFieldArrivesFromItsCppOffset) {
  const std::vector<AbiLayout> layouts = ops::abi_layouts();
  ASSERT_GE(layouts.size(), 16u);
  for (std::size_t s = 0; s < layouts.size(); ++s) {
    const AbiLayout& l = layouts[s];
    SCOPED_TRACE(l.name);
    // 4-byte scalars in declaration order, no padding: field k at byte 4k.
    ASSERT_EQ(l.size, 4 * l.fields.size());
    for (std::size_t k = 0; k < l.fields.size(); ++k) EXPECT_EQ(l.fields[k].offset, 4 * k) << l.fields[k].name;
    std::vector<std::uint32_t> words(l.size / 4);
    for (std::size_t k = 0; k < words.size(); ++k) words[k] = word(s, k);
    const std::vector<std::uint32_t> got = ops::abi_probe(ctx(), l.name, words);
    ASSERT_EQ(got.size(), l.fields.size());
    for (std::size_t k = 0; k < l.fields.size(); ++k)
      EXPECT_EQ(got[k], words[l.fields[k].offset / 4]) << l.fields[k].name;
  }
}

TEST_P(AbiProbe, OneGridGeometryEncoding) {
  // GridBoxParams, RayParams, ElevationRaysParams, LabelProjectParams and LabelBlocksParams carry the
  // geometry as the same three consecutive words (UMW_GRID_FIELDS, kernels/shared/umwelt_grid.h).
  std::set<std::string> with_grid;
  for (const AbiLayout& l : ops::abi_layouts()) {
    const auto at = [&](const char* f) {
      return std::find_if(l.fields.begin(), l.fields.end(), [&](const AbiField& x) { return x.name == f; });
    };
    if (at("grid_x") == l.fields.end()) continue;
    with_grid.insert(l.name);
    ASSERT_NE(at("grid_y"), l.fields.end()) << l.name;
    ASSERT_NE(at("grid_z"), l.fields.end()) << l.name;
    EXPECT_EQ(at("grid_y")->offset, at("grid_x")->offset + 4) << l.name;
    EXPECT_EQ(at("grid_z")->offset, at("grid_x")->offset + 8) << l.name;
    for (const AbiField& f : l.fields) EXPECT_TRUE(f.name.find("dim") == std::string::npos) << l.name << "." << f.name;
  }
  EXPECT_EQ(with_grid,
            (std::set<std::string>{"ElevationRaysParams", "GridBoxParams", "LabelBlocksParams", "LabelProjectParams",
                                   "RayParams"}));
}

TEST_P(AbiProbe, RefusesUnknownStructsAndWrongSizes) {
  EXPECT_THROW(ops::abi_probe(ctx(), "NoSuchParams", {1, 2}), Error);
  EXPECT_THROW(ops::abi_probe(ctx(), "FillParams", {1, 2, 3}), Error);
}

UMWELT_INSTANTIATE_BACKENDS(AbiProbe);

}  // namespace
}  // namespace umwelt::test
