#include "bacsim/data/text_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>

namespace bacsim::data {
namespace fs = std::filesystem;

namespace {

std::string Errno() { return std::strerror(errno); }

// A name no other writer (thread, process, or a resume of the same folder) uses at the same time:
// <file>.tmp.<pid>.<counter>.<random>.
std::string TemporaryName(const std::string& path) {
  static std::atomic<unsigned long long> counter{0};
  static const unsigned long long salt = [] {
    std::random_device rd;
    return (static_cast<unsigned long long>(rd()) << 32) ^ rd() ^
           static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count());
  }();
  char buf[96];
  std::snprintf(buf, sizeof buf, ".tmp.%ld.%llu.%08llx", static_cast<long>(::getpid()), counter.fetch_add(1),
                (salt ^ (counter.load() * 0x9e3779b97f4a7c15ULL)) & 0xffffffffULL);
  return path + buf;
}

// Writes all of text to fd; false on an error (errno set).
bool WriteAll(int fd, const std::string& text) {
  const char* p = text.data();
  size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

void WriteAtomically(const std::string& path, const std::string& text) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error(path + ": cannot create folder: " + ec.message());
  }
  const std::string tmp = TemporaryName(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path + ": cannot create a temporary file beside it: " + Errno());
  const auto fail = [&](const std::string& what) {
    const std::string why = Errno();
    ::close(fd);
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": " + what + ": " + why);
  };
  if (!WriteAll(fd, text)) fail("write failed");
  if (::fsync(fd) != 0) fail("fsync failed");
  if (::close(fd) != 0) {
    const std::string why = Errno();
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": close failed: " + why);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = Errno();
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename the temporary file into place: " + why);
  }
  // The rename is durable once the folder is synced.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) throw std::runtime_error(path + ": cannot open its folder to sync it: " + Errno());
  const int rc = ::fsync(dfd);
  const std::string why = rc != 0 ? Errno() : "";
  ::close(dfd);
  if (rc != 0) throw std::runtime_error(path + ": fsync of its folder failed: " + why);
}

std::string ReadTextFile(const std::string& path, long long max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw std::runtime_error(path + ": cannot read: " + Errno());
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string why = Errno();
    ::close(fd);
    throw std::runtime_error(path + ": cannot read: " + why);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(path + ": not a regular file" +
                             std::string(S_ISDIR(st.st_mode) ? " (a folder)" : " (a device, pipe or socket)"));
  }
  if (st.st_size > max_bytes) {
    ::close(fd);
    throw std::runtime_error(path + ": " + std::to_string(st.st_size) + " bytes, more than the " +
                             std::to_string(max_bytes) + " bytes this file may have");
  }
  std::string out;
  out.reserve(static_cast<size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = Errno();
      ::close(fd);
      throw std::runtime_error(path + ": read failed: " + why);
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
    if (static_cast<long long>(out.size()) > max_bytes) {  // grew while being read
      ::close(fd);
      throw std::runtime_error(path + ": more than the " + std::to_string(max_bytes) +
                               " bytes this file may have");
    }
  }
  ::close(fd);
  return out;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  return out + "\"";
}

uint64_t Fnv1a64(const std::string& s) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

std::string Hex64(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace bacsim::data
