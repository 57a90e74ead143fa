// What a test of error texts calls: the message of the exception a call throws.
#pragma once

#include <exception>
#include <functional>
#include <string>

namespace bacsim::testutil {

// what() of the std::exception f throws, or "(no exception)" when it returns.
inline std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace bacsim::testutil
