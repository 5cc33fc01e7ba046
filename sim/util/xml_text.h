// Text for XML documents (the SVG pictures the suite draws).
#pragma once

#include <string>

namespace rfb {

// `text` with &, <, > and " replaced by their entities, for element text and attribute values.
std::string EscapeXml(const std::string& text);

}  // namespace rfb
