// Small text-file helpers shared by the result writers, the runner and the sweep: atomic writes
// (an interrupted run never leaves a half-written file), whole-file reads, JSON string quoting,
// and the FNV-1a hash that identifies a run in its output folder.
#pragma once

#include <cstdint>
#include <string>
#include <string>

namespace bacsim::data {

// Writes `text` to path via a temporary file in the same folder with a name unique to this call
// (<path>.tmp.<pid>.<counter>.<random>, so concurrent writers never share one), fsync of the file,
// an atomic rename and fsync of the folder; creates the folder. On failure the temporary file is
// removed and the target left as it was. Throws std::runtime_error naming the file.
void WriteAtomically(const std::string& path, const std::string& text);

// [bytes] default size limit of ReadTextFile: far above any text file bacsim reads whole.
inline constexpr long long kMaxTextFileBytes = 1LL << 30;

// The whole file. Throws std::runtime_error naming it when it cannot be read, is not a regular
// file (a folder, /dev/zero, a pipe) or is larger than max_bytes.
std::string ReadTextFile(const std::string& path, long long max_bytes = kMaxTextFileBytes);

// s as a JSON string literal, quotes included.
std::string JsonString(const std::string& s);

// 64-bit FNV-1a of s, and a 64-bit value as 16 hex digits.
uint64_t Fnv1a64(const std::string& s);
std::string Hex64(uint64_t v);

}  // namespace bacsim::data
