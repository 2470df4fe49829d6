// Look-ups over the generated tables (families.cpp, cmake/umwelt_families.cmake).
#include "registry.hpp"

#include <string>

#include "embedded.hpp"
#include "umwelt/error.hpp"

namespace umwelt::detail {

const KernelEntry& kernel_entry(std::string_view name) {
  for (const auto& f : kernel_families())
    for (const auto& e : f.entries)
      if (e.name == name) return e;
  throw Error(ErrorCode::invalid_argument, "no kernel entry named `" + std::string(name) + "`");
}

const EmbeddedFile& embedded_file(std::string_view name) {
  for (const auto& f : embedded_files())
    if (name == f.name) return f;
  throw Error(ErrorCode::kernel_build, "`" + std::string(name) + "` was not embedded in this build");
}

}  // namespace umwelt::detail
