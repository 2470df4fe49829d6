#pragma once
// Strict parsing of the command line's numeric options. The whole text is the
// number: no sign where the value is unsigned, no spaces, no trailing junk, no
// fraction where a count is meant, and within [lo, hi]. Anything else is an
// Error(invalid_argument) naming the option, its text, what was expected and why.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace umwelt::cli {

// An unsigned integer in [lo, hi] (`--runs 10`).
std::uint64_t parse_count(std::string_view option, std::string_view text, std::uint64_t lo, std::uint64_t hi);

// A finite decimal number in [lo, hi] (`--resolution 0.25`).
double parse_real(std::string_view option, std::string_view text, double lo, double hi);

// Exactly names.size() comma-separated integers in [lo, hi], e.g. names {"X", "Y", "Z"}
// for `--size 400,240,160`.
std::vector<std::uint64_t> parse_counts(std::string_view option, std::string_view text,
                                        const std::vector<std::string>& names, std::uint64_t lo, std::uint64_t hi);

}  // namespace umwelt::cli
