#pragma once
// Text taken from a file, made safe for a message (not installed). Every reader
// in host/io that echoes a token, a header line or a key of the file it reads
// passes it through printable(): bytes outside printable ASCII become \xNN, so
// binary junk cannot garble or drive the terminal, and a long run is cut to
// its first bytes plus its length, so one message stays one line.
#include <algorithm>
#include <cstdio>
#include <string>
#include <string_view>

namespace umwelt::io::detail {

inline std::string printable(std::string_view s, std::size_t max_bytes = 64) {
  std::string out;
  const std::size_t n = std::min(s.size(), max_bytes);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  if (n < s.size()) out += "... (" + std::to_string(s.size()) + " bytes)";
  return out;
}

}  // namespace umwelt::io::detail
