#include "sim/util/hash.h"

#include <cstdio>
#include <fstream>
#include <vector>

#include "sim/util/error.h"

namespace rfb {

std::uint64_t Fnv1a(std::string_view bytes, std::uint64_t hash) {
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return hash;
}

std::uint64_t HashFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowInputError(path, 0, "cannot open file");
  std::vector<char> block(1 << 20);
  std::uint64_t hash = kFnvOffset;
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    hash = Fnv1a(std::string_view(block.data(), static_cast<size_t>(in.gcount())), hash);
  }
  if (in.bad()) ThrowInputError(path, 0, "read error");
  return hash;
}

std::string HashText(std::uint64_t hash) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

}  // namespace rfb
