// Where bacsim's shipped data is: the folder share/bacsim holding scenarios/, report/ and
// models/. An install tree has it at <prefix>/share/bacsim (beside <prefix>/bin/bacsim), a build
// tree at <build>/share/bacsim (filled at configure time); nothing looks in the source tree.
#pragma once

#include <string>

namespace bacsim::data {

// The data folder holding `needed` (a path relative to it, e.g. "scenarios" or
// "models/bacsim_rig.xml"): $BACSIM_DATA_DIR when it is set (whether or not it holds `needed`, so
// that a wrong setting is reported rather than passed over); else the first of
// <dir of the executable>/../share/bacsim, ../../share/bacsim and ../../../share/bacsim that holds
// it (the command line, the benchmarks and the test programs sit one to three levels below the
// tree's root). "" when none does; *looked, when given, lists the places tried.
std::string FindDataDir(const std::string& needed, std::string* looked = nullptr);

}  // namespace bacsim::data
