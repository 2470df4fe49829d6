// Host side of the abi_probe family (umwelt/abi_probe.hpp): the C++ layout of
// every parameter struct, from the same field lists the kernels expand, and
// the dispatch of one probe with raw parameter words.
#include "umwelt/abi_probe.hpp"

#include <cstddef>
#include <cstring>

#include "access.hpp"
#include "backend.hpp"
#include "ops_support.hpp"
#include "umwelt/ops.hpp"
#include "umwelt_families.h"

namespace umwelt::ops {
namespace {
namespace abi = umwelt::abi;

#define UMW_LAYOUT_U(n) AbiField{#n, static_cast<std::uint32_t>(offsetof(Self, n)), AbiKind::u32},
#define UMW_LAYOUT_I(n) AbiField{#n, static_cast<std::uint32_t>(offsetof(Self, n)), AbiKind::i32},
#define UMW_LAYOUT_F(n) AbiField{#n, static_cast<std::uint32_t>(offsetof(Self, n)), AbiKind::f32},
#define UMW_LAYOUT(T)                                                                         \
  AbiLayout layout_##T() {                                                                    \
    using Self = abi::T;                                                                      \
    return {#T, sizeof(Self), {UMW_FIELDS_##T(UMW_LAYOUT_U, UMW_LAYOUT_I, UMW_LAYOUT_F)}}; \
  }
UMW_ALL_PARAMS(UMW_LAYOUT)
#define UMW_LAYOUT_CALL(T) layout_##T(),

}  // namespace

std::vector<AbiLayout> abi_layouts() { return {UMW_ALL_PARAMS(UMW_LAYOUT_CALL)}; }

std::vector<std::uint32_t> abi_probe(Context& ctx, const std::string& params, const std::vector<std::uint32_t>& words) {
  const std::string name = "abi_probe";
  for (const AbiLayout& layout : abi_layouts()) {
    if (layout.name != params) continue;
    if (words.size() * 4 != layout.size)
      support::fail(name, params + " has " + std::to_string(layout.size / 4) + " words, got " +
                              std::to_string(words.size()));
    Tensor out = ctx.tensor(DType::u32, {layout.fields.size()});
    fill(ctx, out, 0xffffffffu);
    detail::Launch l;
    l.entry = &detail::kernel_entry("abi_probe_" + params);
    l.buffers.push_back(detail::Access::shared_impl(out.buffer()));
    l.params.resize(layout.size);
    std::memcpy(l.params.data(), words.data(), layout.size);
    l.count = 1;  // one invocation writes every field; base and items are probed like the rest
    detail::Access::make_event(ctx, {detail::Access::impl(ctx).dispatch(l)}).wait();
    return out.download<std::uint32_t>();
  }
  support::fail(name, "no kernel parameter struct named `" + params + "`");
}

}  // namespace umwelt::ops
