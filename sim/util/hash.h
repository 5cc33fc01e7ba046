// Content hashes for checksums and run manifests (not for security): 64-bit FNV-1a.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace rfb {

constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;

// FNV-1a over `bytes`, continuing from `hash` (chain calls to hash several pieces).
std::uint64_t Fnv1a(std::string_view bytes, std::uint64_t hash = kFnvOffset);

// FNV-1a of a file's bytes, read in blocks; throws InputError naming the file when it cannot be read.
std::uint64_t HashFile(const std::string& path);

// 16 lower-case hex digits.
std::string HashText(std::uint64_t hash);

}  // namespace rfb
