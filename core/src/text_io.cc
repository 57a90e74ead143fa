#include "bacsim/core/text_io.h"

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

namespace bacsim::core {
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

// What a file that is not a regular one is, in words.
std::string KindOf(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "not a file";
}

}  // namespace

void CheckOutputFile(const std::string& path, Parent parent) {
  if (path.empty()) throw std::runtime_error("no output file given (an empty path)");
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode))
      throw std::runtime_error(path +
                               ": is a symbolic link; bacsim replaces only regular files and does not "
                               "write through links (give the file it points to)");
    if (!S_ISREG(st.st_mode))
      throw std::runtime_error(path + ": not a regular file (" + KindOf(st.st_mode) +
                               "); bacsim writes only regular files");
  } else if (errno != ENOENT && errno != ENOTDIR) {  // ENOTDIR: its folder is a file, said below
    throw std::runtime_error(path + ": cannot write: " + Errno());
  }
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  struct stat ds {};
  if (::stat(dir.c_str(), &ds) == 0) {
    if (!S_ISDIR(ds.st_mode))
      throw std::runtime_error(path + ": its folder " + dir.string() + " is not a folder (" + KindOf(ds.st_mode) + ")");
    return;
  }
  if (errno != ENOENT) throw std::runtime_error(path + ": its folder " + dir.string() + ": " + Errno());
  if (parent == Parent::kMustExist)
    throw std::runtime_error(path + ": the folder " + dir.string() +
                             " does not exist (it is not created for this file)");
  MakeOutputFolder(dir.string());
}

void MakeOutputFolder(const std::string& dir) {
  if (dir.empty()) throw std::runtime_error("no output folder given (an empty path)");
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {  // a link to a folder is that folder
    if (!S_ISDIR(st.st_mode))
      throw std::runtime_error("output folder " + dir + ": exists and is not a folder (" + KindOf(st.st_mode) + ")");
    return;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create output folder " + dir + ": " + ec.message());
  if (!fs::is_directory(dir, ec)) throw std::runtime_error("output folder " + dir + ": exists and is not a folder");
}

AtomicFile::AtomicFile(const std::string& path, Parent parent) : path_(path) {
  CheckOutputFile(path, parent);
  tmp_ = TemporaryName(path);
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot create a temporary file beside it: " + Errno());
}

AtomicFile::~AtomicFile() { Abandon(); }

void AtomicFile::Abandon() {
  if (fd_ >= 0) ::close(fd_);
  if (fd_ >= 0 || closed_uncommitted_) ::unlink(tmp_.c_str());
  fd_ = -1;
  closed_uncommitted_ = false;
}

void AtomicFile::Fail(const std::string& what) {
  const std::string why = Errno();
  Abandon();
  throw std::runtime_error(path_ + ": " + what + ": " + why);
}

void AtomicFile::Write(const char* data, size_t size) {
  if (fd_ < 0) throw std::logic_error(path_ + ": AtomicFile::Write after Commit or a failure");
  buffer_.append(data, size);
  if (buffer_.size() >= kBufferBytes) Flush();
}

void AtomicFile::Flush() {
  if (!WriteAll(fd_, buffer_)) Fail("write failed");
  buffer_.clear();
}

void AtomicFile::Commit() {
  if (fd_ < 0) throw std::logic_error(path_ + ": AtomicFile::Commit twice or after a failure");
  Flush();
  if (::fsync(fd_) != 0) Fail("fsync failed");
  const int fd = fd_;
  fd_ = -1;
  closed_uncommitted_ = true;
  if (::close(fd) != 0) Fail("close failed");
  // The target may have been replaced by a device or a FIFO while we wrote: check again.
  try {
    CheckOutputFile(path_, Parent::kMustExist);
  } catch (...) {
    Abandon();
    throw;
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) Fail("cannot rename the temporary file into place");
  closed_uncommitted_ = false;
  // The rename is durable once the folder is synced.
  const fs::path target(path_);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) throw std::runtime_error(path_ + ": cannot open its folder to sync it: " + Errno());
  const int rc = ::fsync(dfd);
  const std::string why = rc != 0 ? Errno() : "";
  ::close(dfd);
  if (rc != 0) throw std::runtime_error(path_ + ": fsync of its folder failed: " + why);
}

void WriteAtomically(const std::string& path, const std::string& text, Parent parent) {
  AtomicFile f(path, parent);
  f.Write(text);
  f.Commit();
}

std::string ReadTextFile(const std::string& path, long long max_bytes) {
  // stat before open: opening a FIFO blocks until a writer comes, a device may act on open.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw std::runtime_error(path + ": cannot read: " + Errno());
  if (!S_ISREG(st.st_mode)) throw std::runtime_error(path + ": not a regular file (" + KindOf(st.st_mode) + ")");
  // O_NONBLOCK: should it have become a FIFO since, the open does not block; fstat says what it is.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw std::runtime_error(path + ": cannot read: " + Errno());
  if (::fstat(fd, &st) != 0) {
    const std::string why = Errno();
    ::close(fd);
    throw std::runtime_error(path + ": cannot read: " + why);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(path + ": not a regular file (" + KindOf(st.st_mode) + ")");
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
      throw std::runtime_error(path + ": more than the " + std::to_string(max_bytes) + " bytes this file may have");
    }
  }
  ::close(fd);
  return out;
}

size_t Utf8Length(const std::string& s, size_t at) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(at);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned min = 0, cp = 0;
  if ((c & 0xe0) == 0xc0)
    n = 2, min = 0x80, cp = c & 0x1f;
  else if ((c & 0xf0) == 0xe0)
    n = 3, min = 0x800, cp = c & 0x0f;
  else if ((c & 0xf8) == 0xf0)
    n = 4, min = 0x10000, cp = c & 0x07;
  else
    return 0;
  if (at + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((byte(at + k) & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (byte(at + k) & 0x3f);
  }
  if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return 0;  // overlong, beyond, surrogate
  return n;
}

size_t InvalidUtf8At(const std::string& s) {
  for (size_t at = 0; at < s.size();) {
    const size_t n = Utf8Length(s, at);
    if (n == 0) return at;
    at += n;
  }
  return std::string::npos;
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

}  // namespace bacsim::core
