// Strict numeric options (options.hpp). std::from_chars reads no sign for
// unsigned types, no leading spaces and no locale, so what it does not consume
// is exactly what is wrong with the text.
#include "commands/options.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "umwelt/error.hpp"

namespace umwelt::cli {
namespace {

// A bound as a reader writes it: 0.01, 10000, 1e+06 (not to_string's 0.010000).
std::string shown(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.15g", v);
  return b;
}

[[noreturn]] void refuse(std::string_view option, std::string_view text, std::string_view context,
                         const std::string& expected, const std::string& why) {
  std::string m(option);
  m += " `";
  m += text;
  m += "`";
  m += context;
  m += ": expected " + expected + " (" + why + ")";
  throw Error(ErrorCode::invalid_argument, m);
}

// Why `text`, of which from_chars consumed up to `stop`, is not one whole number.
std::string what_is_wrong(std::string_view text, const char* stop, bool integer) {
  if (text.empty()) return "empty";
  const char* begin = text.data();
  if (stop == begin) {
    if (text[0] == '-' && integer) return "negative";
    if (text[0] == '+') return "no '+' sign";
    return "not a number";
  }
  if (integer && (*stop == '.' || *stop == 'e' || *stop == 'E')) return "not a whole number";
  std::string rest(1, '`');
  rest.append(stop, text.data() + text.size());
  rest += "` after the number";
  return rest;
}

std::uint64_t count_in(std::string_view option, std::string_view text, std::string_view context, std::uint64_t lo,
                       std::uint64_t hi) {
  const std::string expected = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  std::uint64_t x = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, x);
  if (r.ec == std::errc::result_out_of_range) refuse(option, text, context, expected, "out of range");
  if (r.ec != std::errc() || r.ptr != end) refuse(option, text, context, expected, what_is_wrong(text, r.ptr, true));
  if (x < lo || x > hi) refuse(option, text, context, expected, "out of range");
  return x;
}

}  // namespace

std::uint64_t parse_count(std::string_view option, std::string_view text, std::uint64_t lo, std::uint64_t hi) {
  return count_in(option, text, "", lo, hi);
}

double parse_real(std::string_view option, std::string_view text, double lo, double hi) {
  const std::string expected = "a number in [" + shown(lo) + ", " + shown(hi) + "]";
  double x = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, x);
  if (r.ec == std::errc::result_out_of_range) refuse(option, text, "", expected, "out of range");
  if (r.ec != std::errc() || r.ptr != end) refuse(option, text, "", expected, what_is_wrong(text, r.ptr, false));
  if (!std::isfinite(x)) refuse(option, text, "", expected, "not finite");
  if (!(x >= lo && x <= hi)) refuse(option, text, "", expected, "out of range");
  return x;
}

std::vector<std::uint64_t> parse_counts(std::string_view option, std::string_view text,
                                        const std::vector<std::string>& names, std::uint64_t lo, std::uint64_t hi) {
  std::vector<std::string_view> parts;
  for (std::size_t at = 0;;) {
    const std::size_t comma = text.find(',', at);
    parts.push_back(text.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at));
    if (comma == std::string_view::npos) break;
    at = comma + 1;
  }
  std::string form;
  for (const std::string& n : names) form += (form.empty() ? "" : ",") + n;
  if (parts.size() != names.size())
    throw Error(ErrorCode::invalid_argument, std::string(option) + " `" + std::string(text) + "`: expected " + form + " (" +
                                                 std::to_string(names.size()) + " numbers), got " +
                                                 std::to_string(parts.size()));
  std::vector<std::uint64_t> out;
  for (std::size_t k = 0; k < parts.size(); ++k)
    out.push_back(count_in(option, parts[k], " (" + names[k] + " of `" + std::string(text) + "`)", lo, hi));
  return out;
}

}  // namespace umwelt::cli
