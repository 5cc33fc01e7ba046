#include "sim/util/error.h"

namespace rfb {

std::string FormatLocation(const std::string& file, int line, const std::string& message) {
  std::string out = file;
  if (line > 0) out += ":" + std::to_string(line);
  if (!out.empty()) out += ": ";
  return out + message;
}

void ThrowInputError(const std::string& file, int line, const std::string& message) {
  throw InputError(FormatLocation(file, line, message));
}

}  // namespace rfb
