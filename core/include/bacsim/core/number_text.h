// The one way bacsim turns a double into text. Every room uses it, so it lives in the lowest one.
//   ExactNumber: the shortest text that reads back to the same double (files, keys, JSON);
//                non-finite values as nan, inf, -inf.
//   ReadableNumber: `significant` significant digits as printf's %g gives them (messages).
//   FloatNumber: ExactNumber written so that a YAML 1.1 reader (PyYAML, and so Kalibr's) types it
//                a float: always a decimal point, a signed exponent (320 -> 320.0, 1e-05 ->
//                1.0e-05), -0 as 0.0, non-finite as .nan, .inf, -.inf.
#pragma once

#include <string>

namespace bacsim::core {

std::string ExactNumber(double v);
std::string ReadableNumber(double v, int significant = 6);
std::string FloatNumber(double v);

}  // namespace bacsim::core
