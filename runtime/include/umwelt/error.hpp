#pragma once
// Errors thrown by the umwelt runtime. Every message names the input and the cause.
#include <stdexcept>
#include <string>

#include "umwelt/export.hpp"

namespace umwelt {

enum class ErrorCode {
  invalid_argument,   // a shape, dtype, size or option the call cannot accept
  backend_unavailable,// the backend has no driver/device, or failed to start
  kernel_build,       // a kernel family could not be built for the device
  out_of_memory,      // over the device limit, the configured budget, or refused by the driver
  device_error,       // the driver reported a failure while running work
  io,                 // cache or file access
};

class UMWELT_API Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const noexcept { return code_; }

 private:
  ErrorCode code_;
};

}  // namespace umwelt
