#pragma once
// The runtime's way into the public handles: the backend behind a Context, the
// device buffer behind a Buffer, an Event from dispatch records. Context and
// Buffer keep these private and befriend detail::Access; only runtime/src
// includes this header, so a user of the installed headers cannot reach them.
#include <memory>
#include <utility>
#include <vector>

#include "umwelt/buffer.hpp"
#include "umwelt/context.hpp"

namespace umwelt::detail {

struct Access {
  static BackendImpl& impl(const Context& ctx) { return ctx.impl(); }
  static Event make_event(const Context& ctx, std::vector<std::shared_ptr<DispatchRecord>> records) {
    return ctx.make_event(std::move(records));
  }
  static BufferImpl* impl(const Buffer& buffer) { return buffer.impl(); }
  static const std::shared_ptr<BufferImpl>& shared_impl(const Buffer& buffer) { return buffer.shared_impl(); }
  static Buffer buffer(std::shared_ptr<BufferImpl> impl) { return Buffer(std::move(impl)); }
};

}  // namespace umwelt::detail
