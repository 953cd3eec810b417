// The message of the Io error a call throws, for the tests of outputs and
// image files; a call that throws none, or another kind, fails the test.
#pragma once
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "util/error.h"

namespace beamcast::test {

inline std::string io_error_message(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Io) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error thrown";
  return {};
}

}  // namespace beamcast::test
