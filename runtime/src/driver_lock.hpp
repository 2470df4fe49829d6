#pragma once
// One lock around driver discovery and backend start-up. PoCL crashes (or
// reports no devices) when several threads enumerate platforms at once, so
// discover_devices() and Context creation take this lock; work on contexts
// that exist runs in parallel.
#include <mutex>

namespace umwelt::detail {
std::recursive_mutex& driver_lock();
}  // namespace umwelt::detail
