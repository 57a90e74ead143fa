// The one way bacsim turns a double into text. Every room uses it, so it lives in the lowest one.
//   ExactNumber: the shortest text that reads back to the same double (files, keys, JSON);
//                non-finite values as nan, inf, -inf.
//   ReadableNumber: `significant` significant digits as printf's %g gives them (messages).
#pragma once

#include <string>

namespace bacsim::fusion {

std::string ExactNumber(double v);
std::string ReadableNumber(double v, int significant = 6);

}  // namespace bacsim::fusion
