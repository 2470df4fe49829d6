#pragma once
// Checks that a call is refused the way the runtime promises: an
// Error(invalid_argument) whose message names the cause.
#include <gtest/gtest.h>

#include <string>

#include "umwelt/error.hpp"

namespace umwelt::test {

// Runs `f`; passes if it throws Error(invalid_argument) whose message contains
// `needle` (any message when empty). A failure names the needle, so callers
// can tell their cases apart.
template <class F>
void expect_invalid(F&& f, const char* needle = "") {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning `" << needle << "`";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace umwelt::test
