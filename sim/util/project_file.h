// Where the project's own files (data/...) are found when a command uses them by default.
#pragma once

#include <string>

namespace rfb {

// A file of the source tree given relative to its root ("data/..."): relative to the working
// directory when it is there, else in the first parent of the running binary's directory that has
// it (binaries are built under <root>/build/<dir>/bin/); `relative` itself when neither has it, so
// that the loader's error names it.
std::string FindProjectFile(const std::string& relative);

}  // namespace rfb
