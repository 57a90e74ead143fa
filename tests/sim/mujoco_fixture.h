// Test fixture that fails a test on any MuJoCo warning (MuJoCo's own tests do the same): the
// warning hook records the text and TearDown checks it; the warning counters of an mjData are
// checked by the guard Watch returns, when it goes out of scope. Declare the guard after the
// owner of the mjData, so that it runs while the data still exists (TearDown runs after the test
// body's locals, and their mjData, are gone).
#pragma once

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <string>
#include <vector>

namespace bacsim::sim::testing {

class MujocoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Warnings().clear();
    previous_ = mju_user_warning;
    mju_user_warning = [](const char* msg) { Warnings().push_back(msg); };
  }
  void TearDown() override {
    mju_user_warning = previous_;
    for (const std::string& w : Warnings()) ADD_FAILURE() << "MuJoCo warning: " << w;
  }
  // Checks d's warning counters when destroyed.
  class WarningGuard {
   public:
    explicit WarningGuard(const mjData* d) : d_(d) {}
    WarningGuard(const WarningGuard&) = delete;
    WarningGuard& operator=(const WarningGuard&) = delete;
    ~WarningGuard() {
      for (int i = 0; i < mjNWARNING; ++i)
        EXPECT_EQ(d_->warning[i].number, 0) << "MuJoCo warning counter " << i << " is set";
    }

   private:
    const mjData* d_;
  };
  [[nodiscard]] static WarningGuard Watch(const mjData* d) { return WarningGuard(d); }

  static std::vector<std::string>& Warnings() {
    static std::vector<std::string> w;
    return w;
  }

 private:
  void (*previous_)(const char*) = nullptr;
};

}  // namespace bacsim::sim::testing
