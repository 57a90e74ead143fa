// Small text-file helpers shared by the result writers, the runner and the sweep: atomic writes
// (an interrupted run never leaves a half-written file), whole-file reads, UTF-8 checks, and the
// FNV-1a hash that identifies a run in its output folder.
#pragma once

#include <cstdint>
#include <cstddef>
#include <string>

namespace bacsim::core {

// Output files. A path bacsim writes must be absent or a regular file: a folder, device node,
// FIFO or socket in its place is refused, named, before anything is written (a FIFO would block
// the open, and the rename would replace a device node with a regular file). A symbolic link is
// refused too, not followed: the rename would replace the link itself, and a link that points
// elsewhere is not written through (give the file it points to). The file's folder must exist
// (Parent::kMustExist: `calibrate --out /nonexistent/dir/c.yaml` is refused) unless the caller
// writes inside an output folder whose contract is to be created (Parent::kCreate: the files of
// `run --out DIR`, the truth cache). A link to a folder is that folder. Throws
// std::runtime_error naming the file and what it is.
enum class Parent { kMustExist, kCreate };
void CheckOutputFile(const std::string& path, Parent parent = Parent::kMustExist);

// An output folder (`run --out DIR`, `simulate --out DIR`, ...): created with its parents when
// absent; refused, named, when it exists and is not a folder (or a link to one).
void MakeOutputFolder(const std::string& dir);

// A file written whole or not at all: CheckOutputFile, then a temporary file in the same folder
// with a name unique to this object (<path>.tmp.<pid>.<counter>.<random>, so concurrent writers
// never share one); Commit() fsyncs it, checks the target again, renames it into place and fsyncs
// the folder. Without Commit() (an exception, a full disk) the temporary is removed and the
// target left as it was. Write errors throw std::runtime_error naming the file.
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path, Parent parent = Parent::kMustExist);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void Write(const char* data, size_t size);
  void Write(const std::string& text) { Write(text.data(), text.size()); }
  void Commit();
  const std::string& path() const { return path_; }

 private:
  static constexpr size_t kBufferBytes = 1 << 20;
  void Flush();
  void Abandon();
  [[noreturn]] void Fail(const std::string& what);
  std::string path_, tmp_, buffer_;
  int fd_ = -1;
  bool closed_uncommitted_ = false;
};

// Writes `text` to path through an AtomicFile: the target is the old file or the new one, never a
// part of it.
void WriteAtomically(const std::string& path, const std::string& text, Parent parent = Parent::kMustExist);

// [bytes] default size limit of ReadTextFile: far above any text file bacsim reads whole.
inline constexpr long long kMaxTextFileBytes = 1LL << 30;

// The whole file. Throws std::runtime_error naming it when it cannot be read, is not a regular
// file (a folder, /dev/zero, a FIFO: checked with stat before the
// open, so no read blocks) or is larger than max_bytes.
std::string ReadTextFile(const std::string& path, long long max_bytes = kMaxTextFileBytes);

// The length in bytes of the UTF-8 character starting at s[at] (1 to 4), 0 when the bytes there
// are not valid UTF-8 (overlong forms, surrogates, cut short).
size_t Utf8Length(const std::string& s, size_t at);

// The byte offset of the first byte of s that is not part of valid UTF-8 (overlong forms and
// surrogates included), std::string::npos when s is UTF-8 text.
size_t InvalidUtf8At(const std::string& s);

// 64-bit FNV-1a of s, and a 64-bit value as 16 hex digits.
uint64_t Fnv1a64(const std::string& s);
std::string Hex64(uint64_t v);

}  // namespace bacsim::core
