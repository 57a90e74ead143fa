// What a test that writes files calls: a path in the system's temporary folder that no other
// process uses, so test runs of two build trees (or two CI jobs) on one machine never share a
// folder and remove each other's files.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace bacsim::testutil {

// temp_directory_path() / "<name>.<pid>", or "<stem>.<pid>.<ext>" for a name with an extension
// (a reader may go by it: MuJoCo by a texture's): the same for every call of one process, so a
// test may build it twice; another process gets another.
inline std::filesystem::path TempPath(const std::string& name) {
  const std::string pid = std::to_string(::getpid());
  const std::filesystem::path n(name);
  const std::string file =
      n.has_extension() ? n.stem().string() + "." + pid + n.extension().string() : name + "." + pid;
  return std::filesystem::temp_directory_path() / file;
}

}  // namespace bacsim::testutil
