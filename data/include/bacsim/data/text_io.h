// Small text-file helpers shared by the result writers, the runner and the sweep: atomic writes
// (an interrupted run never leaves a half-written file), whole-file reads, JSON string quoting,
// and the FNV-1a hash that identifies a run in its output folder.
#pragma once

#include <cstdint>
#include <string>

namespace bacsim::data {

// Writes `text` to path via a temporary file in the same folder and an atomic rename; creates the
// folder. Throws std::runtime_error naming the file.
void WriteAtomically(const std::string& path, const std::string& text);

// The whole file; throws std::runtime_error naming it when it cannot be read.
std::string ReadTextFile(const std::string& path);

// s as a JSON string literal, quotes included.
std::string JsonString(const std::string& s);

// 64-bit FNV-1a of s, and a 64-bit value as 16 hex digits.
uint64_t Fnv1a64(const std::string& s);
std::string Hex64(uint64_t v);

}  // namespace bacsim::data
