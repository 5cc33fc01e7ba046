// Writing files so that a reader never sees a half-written one: write to "<path>.tmp.<pid>",
// then rename over the target. On any failure the temporary file is removed.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace rfb {

// Calls write(stream) on a temporary file beside `path`, then renames it to `path`.
// Throws std::runtime_error when the file cannot be written.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// Convenience: writes `contents` atomically.
void WriteFileAtomically(const std::string& path, const std::string& contents);

// Reads a whole file; throws InputError naming the file when it cannot be opened.
std::string ReadFileToString(const std::string& path);

}  // namespace rfb
