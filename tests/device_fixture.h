// One Vulkan context per test process, validation layers on (CTest also sets
// BEAMCAST_VALIDATE=1). Every device test ends with expect_no_validation():
// a validation message fails the test.
#pragma once
#include <gtest/gtest.h>

#include "vk/context.h"

namespace beamcast::test {

inline vk::Context& device() {
  static vk::Context ctx([] {
    vk::ContextOptions o;
    o.validate = true;
    return o;
  }());
  return ctx;
}

inline void expect_no_validation() {
  auto m = device().validation_messages();
  EXPECT_TRUE(m.empty()) << "validation: " << (m.empty() ? "" : m.front());
}

}  // namespace beamcast::test
