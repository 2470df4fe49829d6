#pragma once
// Files embedded at build time (SPIR-V modules, OpenCL sources); see cmake/embed.cmake.
#include <cstddef>
#include <span>
#include <string_view>

namespace umwelt::detail {

struct EmbeddedFile {
  const char* name;  // "cl:<family>" or "spv:<entry>"
  const unsigned char* data;
  std::size_t size;
};

std::span<const EmbeddedFile> embedded_files();
// The named file; throws Error(kernel_build) when the build did not embed it.
const EmbeddedFile& embedded_file(std::string_view name);

}  // namespace umwelt::detail
