// The library's own recording formats (recording_source.h), one .cc file each; the registry
// (recording_source.cc) adds them before any other, since a static library would drop an object
// file that only registers itself.
#pragma once

#include <memory>

#include "bacsim/data/recording_source.h"

namespace bacsim::data::detail {

inline constexpr int kBacsimSourceRank = 10;
inline constexpr int kEurocSourceRank = 20;

std::shared_ptr<const RecordingSource> MakeBacsimSource();  // bacsim_source.cc
std::shared_ptr<const RecordingSource> MakeEurocSource();   // euroc_source.cc

}  // namespace bacsim::data::detail
