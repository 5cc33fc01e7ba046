#include "sim/mjcf/mjcf_xml.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::sim::mjcf {
namespace fs = std::filesystem;

namespace {

// Messages must stay on one line.
std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  std::replace(text.begin(), text.end(), '\r', ' ');
  return text;
}

std::string CanonicalPath(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? path : p.string();
}

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

}  // namespace

bool ParseNumbers(const char* text, std::vector<double>* out) {
  out->clear();
  const char* p = text;
  const char* end = text + std::strlen(text);
  while (true) {
    while (p < end && IsSpace(*p)) ++p;
    if (p == end) return true;
    const char* start = p;
    if (*start == '+') ++start;  // from_chars does not take a leading '+'
    double value = 0;
    auto [next, ec] = std::from_chars(start, end, value);
    if (ec != std::errc() || (next < end && !IsSpace(*next)) || !std::isfinite(value)) return false;
    out->push_back(value);
    p = next;
  }
}

// ------------------------------------------------------------------------------------ XmlFiles

XmlFiles::XmlFiles(const std::string& main_text, const std::string& main_path)
    : main_path_(main_path) {
  fs::path dir = fs::path(main_path).parent_path();
  main_dir_ = dir.empty() ? std::string(".") : dir.string();
  const Document& doc = Parse(main_text, main_path, nullptr);
  root_ = doc.xml->RootElement();
  if (std::strcmp(root_->Name(), "mujoco") != 0)
    ThrowInputError(main_path, root_->GetLineNum(),
                    std::string("root element must be <mujoco>, found <") + root_->Name() + ">");
  included_files_[CanonicalPath(main_path)] = 0;
}

const XmlFiles::Document& XmlFiles::Parse(const std::string& text, const std::string& path,
                                          const tinyxml2::XMLElement* included_by) {
  Document doc;
  doc.xml = std::make_unique<tinyxml2::XMLDocument>();
  doc.path = path;
  doc.included_by = included_by;
  if (doc.xml->Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
    // tinyxml2's text repeats the error id and line ("Error=X ErrorID=n (0x..) Line number=n: d").
    std::string detail = doc.xml->ErrorStr() ? doc.xml->ErrorStr() : "";
    const size_t colon = detail.find(": ", detail.find("Line number="));
    detail = colon == std::string::npos ? std::string() : ": " + detail.substr(colon + 2);
    ThrowInputError(path, doc.xml->ErrorLineNum(),
                    OneLine(std::string("malformed XML (") + doc.xml->ErrorName() + ")" + detail));
  }
  if (!doc.xml->RootElement()) ThrowInputError(path, 0, "malformed XML: no root element");
  document_index_[doc.xml.get()] = documents_.size();
  documents_.push_back(std::move(doc));
  return documents_.back();
}

SourceLocation XmlFiles::Where(const tinyxml2::XMLElement* element) const {
  auto it = document_index_.find(element->GetDocument());
  const std::string& file = it == document_index_.end() ? main_path_ : documents_[it->second].path;
  return SourceLocation{file, element->GetLineNum()};
}

const std::vector<const tinyxml2::XMLElement*>& XmlFiles::Children(const tinyxml2::XMLElement* parent) {
  auto it = children_.find(parent);
  if (it != children_.end()) return it->second;
  std::vector<const tinyxml2::XMLElement*> out;
  ExpandInto(parent, out);
  return children_[parent] = std::move(out);
}

void XmlFiles::ExpandInto(const tinyxml2::XMLElement* parent,
                          std::vector<const tinyxml2::XMLElement*>& out) {
  for (const tinyxml2::XMLElement* child = parent->FirstChildElement(); child;
       child = child->NextSiblingElement()) {
    if (std::strcmp(child->Name(), "include") == 0) {
      ExpandInto(Include(child), out);
    } else {
      out.push_back(child);
    }
  }
}

const tinyxml2::XMLElement* XmlFiles::Include(const tinyxml2::XMLElement* include_element) {
  const SourceLocation where = Where(include_element);
  auto fail = [&](const std::string& message) { ThrowInputError(where.file, where.line, message); };
  const char* file = include_element->Attribute("file");
  if (!file || !*file) fail("<include> needs a 'file' attribute");
  for (const tinyxml2::XMLAttribute* a = include_element->FirstAttribute(); a; a = a->Next())
    if (std::strcmp(a->Name(), "file") != 0)
      fail(std::string("<include> has unknown attribute '") + a->Name() + "'");
  if (include_element->FirstChildElement()) fail("<include> must be empty");

  fs::path target(file);
  if (target.is_relative()) target = fs::path(main_dir_) / target;
  const std::string resolved = target.lexically_normal().string();
  const std::string canonical = CanonicalPath(resolved);

  // Cycle: the target is one of the files on the chain that led to this include.
  std::vector<std::string> chain;
  for (const tinyxml2::XMLElement* e = include_element; e;) {
    const Document& doc = documents_[document_index_.at(e->GetDocument())];
    chain.push_back(doc.path);
    if (CanonicalPath(doc.path) == canonical) {
      std::string cycle = resolved;
      for (const std::string& f : chain) cycle = f + " -> " + cycle;
      fail("include cycle: " + cycle);
    }
    e = doc.included_by;
  }
  if (included_files_.count(canonical)) fail("file '" + std::string(file) + "' is included twice");

  std::error_code ec;
  if (!fs::is_regular_file(resolved, ec))
    fail("included file '" + std::string(file) + "' not found (looked for " + resolved + ")");
  std::string text;
  try {
    text = ReadFileToString(resolved);
  } catch (const std::exception& e) {
    fail("cannot read included file '" + std::string(file) + "': " + OneLine(e.what()));
  }
  const Document& doc = Parse(text, resolved, include_element);
  included_files_[canonical] = documents_.size() - 1;
  const tinyxml2::XMLElement* root = doc.xml->RootElement();
  if (std::strcmp(root->Name(), "mujoco") != 0)
    ThrowInputError(resolved, root->GetLineNum(),
                    std::string("root element of an included file must be <mujoco>, found <") +
                        root->Name() + ">");
  return root;
}

// ---------------------------------------------------------------------------------- Attributes

Attributes::Attributes(const tinyxml2::XMLElement* element, SourceLocation where,
                       std::vector<ImportWarning>* warnings)
    : element_(element), where_(std::move(where)), warnings_(warnings) {}

bool Attributes::Has(const char* name) const { return element_->Attribute(name) != nullptr; }

const char* Attributes::Raw(const char* name) {
  const char* value = element_->Attribute(name);
  if (value) consumed_.emplace_back(name);
  return value;
}

void Attributes::Fail(const std::string& message) const {
  ThrowInputError(where_.file, where_.line, OneLine("<" + std::string(element_->Name()) + ">: " + message));
}

void Attributes::FailAttr(const char* name, const std::string& message) const {
  Fail("attribute '" + std::string(name) + "': " + message);
}

void Attributes::Warn(const std::string& message) const {
  if (warnings_) warnings_->push_back({where_, OneLine("<" + std::string(element_->Name()) + ">: " + message)});
}

std::optional<std::string> Attributes::Text(const char* name) {
  const char* v = Raw(name);
  if (!v) return std::nullopt;
  return std::string(v);
}

bool Attributes::Numbers(const char* name, double* out, int count) {
  const char* v = Raw(name);
  if (!v) return false;
  std::vector<double> values;
  if (!ParseNumbers(v, &values)) FailAttr(name, "expected finite numbers, got \"" + std::string(v) + "\"");
  if (static_cast<int>(values.size()) != count)
    FailAttr(name, "expected " + std::to_string(count) + (count == 1 ? " number" : " numbers") + ", got " +
                       std::to_string(values.size()));
  std::copy(values.begin(), values.end(), out);
  return true;
}

int Attributes::NumberPrefix(const char* name, double* out, int max_count) {
  const char* v = Raw(name);
  if (!v) return 0;
  std::vector<double> values;
  if (!ParseNumbers(v, &values)) FailAttr(name, "expected finite numbers, got \"" + std::string(v) + "\"");
  if (values.empty() || static_cast<int>(values.size()) > max_count)
    FailAttr(name, "expected 1 to " + std::to_string(max_count) + " numbers, got " + std::to_string(values.size()));
  std::copy(values.begin(), values.end(), out);
  return static_cast<int>(values.size());
}

std::optional<std::vector<double>> Attributes::NumberList(const char* name) {
  const char* v = Raw(name);
  if (!v) return std::nullopt;
  std::vector<double> values;
  if (!ParseNumbers(v, &values)) FailAttr(name, "expected finite numbers, got \"" + std::string(v) + "\"");
  return values;
}

bool Attributes::Vector3(const char* name, Vec3* out) {
  double v[3];
  if (!Numbers(name, v, 3)) return false;
  *out = Vec3(v[0], v[1], v[2]);
  return true;
}

bool Attributes::Int(const char* name, int* out) {
  const char* v = Raw(name);
  if (!v) return false;
  const char* begin = v;
  while (IsSpace(*begin)) ++begin;
  if (*begin == '+') ++begin;
  const char* end = begin + std::strlen(begin);
  while (end > begin && IsSpace(end[-1])) --end;
  auto [next, ec] = std::from_chars(begin, end, *out);
  if (ec != std::errc() || next != end || begin == end)
    FailAttr(name, "expected an integer, got \"" + std::string(v) + "\"");
  return true;
}

bool Attributes::Bool(const char* name, bool* out) {
  const char* v = Raw(name);
  if (!v) return false;
  if (std::strcmp(v, "true") == 0) {
    *out = true;
  } else if (std::strcmp(v, "false") == 0) {
    *out = false;
  } else {
    FailAttr(name, "expected \"true\" or \"false\", got \"" + std::string(v) + "\"");
  }
  return true;
}

bool Attributes::LimitedFlag(const char* name, Limited* out) {
  int value = 0;
  if (!Keyword(name, {{"false", 0}, {"true", 1}, {"auto", 2}}, &value)) return false;
  *out = value == 0 ? Limited::kFalse : value == 1 ? Limited::kTrue : Limited::kAuto;
  return true;
}

bool Attributes::Keyword(const char* name, const std::vector<std::pair<const char*, int>>& choices,
                         int* out) {
  const char* v = Raw(name);
  if (!v) return false;
  for (const auto& [word, value] : choices) {
    if (std::strcmp(v, word) == 0) {
      *out = value;
      return true;
    }
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + std::string(c.first);
  FailAttr(name, "expected one of {" + list + "}, got \"" + std::string(v) + "\"");
}

void Attributes::Ignore(std::initializer_list<const char*> names) {
  for (const char* n : names) Raw(n);
}

void Attributes::Unsupported(const char* name, const char* default_text) {
  const char* v = Raw(name);
  if (!v) return;
  if (default_text) {
    if (std::strcmp(v, default_text) == 0) return;
    std::vector<double> given, expected;
    if (ParseNumbers(v, &given) && ParseNumbers(default_text, &expected) && !given.empty() && given == expected) return;
  }
  FailAttr(name, "not supported by this importer (it changes the physics); remove it" +
                     (default_text ? std::string(" or set it to \"") + default_text + "\"" : std::string()));
}

void Attributes::Finish() {
  for (const tinyxml2::XMLAttribute* a = element_->FirstAttribute(); a; a = a->Next()) {
    if (std::find(consumed_.begin(), consumed_.end(), a->Name()) == consumed_.end())
      Warn("unknown attribute '" + std::string(a->Name()) + "' ignored");
  }
}

}  // namespace rfb::sim::mjcf
