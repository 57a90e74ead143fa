#include "bacsim/data/data_dir.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace bacsim::data {
namespace fs = std::filesystem;

std::string FindDataDir(const std::string& needed, std::string* looked) {
  std::string tried;
  const auto done = [&](const std::string& found) {
    if (looked) *looked = tried;
    return found;
  };
  if (const char* env = std::getenv("BACSIM_DATA_DIR"); env && *env) {
    tried = std::string("$BACSIM_DATA_DIR = ") + env;
    return done(env);
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) {
    tried = "the executable's folder (unknown: /proc/self/exe unreadable)";
    return done("");
  }
  fs::path up = exe.parent_path();
  for (int level = 1; level <= 3 && up.has_relative_path(); ++level) {
    up = up.parent_path();
    const fs::path dir = up / "share" / "bacsim";
    tried += (tried.empty() ? "" : ", ") + (dir / needed).string();
    if (fs::exists(dir / needed, ec)) return done(dir.string());
  }
  return done("");
}

}  // namespace bacsim::data
