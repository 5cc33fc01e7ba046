// XML plumbing of the MJCF importer: the documents of one model (main file plus includes, each
// element traceable to file:line) and a checked reader for an element's attributes.
// Internal to sim/mjcf; the public entry points are in mjcf_importer.h.
#pragma once

#include <tinyxml2.h>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::sim::mjcf {

// The main document and every document it includes. <include file="..."/> may appear under any
// element; its file (relative to the main file's directory, as in MuJoCo) must have a <mujoco>
// root whose children take the include's place. Including a file twice, an include cycle, a
// missing or malformed file are InputErrors naming the including element's file:line.
class XmlFiles {
 public:
  XmlFiles(const std::string& main_text, const std::string& main_path);
  XmlFiles(const XmlFiles&) = delete;
  XmlFiles& operator=(const XmlFiles&) = delete;

  const tinyxml2::XMLElement* root() const { return root_; }
  const std::string& main_path() const { return main_path_; }
  const std::string& main_dir() const { return main_dir_; }

  // Element children of `parent` in document order, includes replaced by the included elements.
  // Expanded once per parent and cached (an include is loaded once).
  const std::vector<const tinyxml2::XMLElement*>& Children(const tinyxml2::XMLElement* parent);

  SourceLocation Where(const tinyxml2::XMLElement* element) const;

 private:
  struct Document {
    std::unique_ptr<tinyxml2::XMLDocument> xml;
    std::string path;
    const tinyxml2::XMLElement* included_by = nullptr;  // the <include> element, null for main
  };
  const Document& Parse(const std::string& text, const std::string& path,
                        const tinyxml2::XMLElement* included_by);
  void ExpandInto(const tinyxml2::XMLElement* parent, std::vector<const tinyxml2::XMLElement*>& out);
  const tinyxml2::XMLElement* Include(const tinyxml2::XMLElement* include_element);

  std::string main_path_;
  std::string main_dir_;
  std::vector<Document> documents_;
  std::map<const tinyxml2::XMLDocument*, size_t> document_index_;
  std::map<std::string, size_t> included_files_;  // canonical path -> document index
  std::map<const tinyxml2::XMLElement*, std::vector<const tinyxml2::XMLElement*>> children_;
  const tinyxml2::XMLElement* root_ = nullptr;
};

// Tri-state "limited" flags of MuJoCo: false, true, or decided by the range (auto).
enum class Limited { kFalse, kTrue, kAuto };

// Reads the attributes of one element with checking. Every read marks the attribute as known;
// Finish() then reports the rest: quietly-ignored names (visual, bookkeeping) pass, names that
// would change the physics are InputErrors, anything else becomes a warning with file:line.
class Attributes {
 public:
  Attributes(const tinyxml2::XMLElement* element, SourceLocation where,
             std::vector<ImportWarning>* warnings);

  bool Has(const char* name) const;
  std::optional<std::string> Text(const char* name);
  // Exactly `count` numbers. Returns false when absent.
  bool Numbers(const char* name, double* out, int count);
  // 1..max_count numbers, overwriting only the ones given (MuJoCo's rule for size, friction,
  // gear, gainprm, ...). Returns how many were read, 0 when absent.
  int NumberPrefix(const char* name, double* out, int max_count);
  std::optional<std::vector<double>> NumberList(const char* name);  // any count, including 0
  bool Number(const char* name, double* out) { return Numbers(name, out, 1); }
  bool Vector3(const char* name, Vec3* out);
  bool Int(const char* name, int* out);
  bool Bool(const char* name, bool* out);
  bool LimitedFlag(const char* name, Limited* out);
  // A keyword from `choices`; anything else is an InputError listing the choices.
  bool Keyword(const char* name, const std::vector<std::pair<const char*, int>>& choices, int* out);

  // Consumes attributes that have no effect on the physics.
  void Ignore(std::initializer_list<const char*> names);
  // Attributes that would change the physics and are not represented: present with a value other
  // than `default_text` (compared as numbers when both parse as numbers) -> InputError.
  void Unsupported(const char* name, const char* default_text = nullptr);

  // Reports every attribute not read (see class comment).
  void Finish();

  [[noreturn]] void Fail(const std::string& message) const;
  void Warn(const std::string& message) const;
  const SourceLocation& where() const { return where_; }
  const char* element_name() const { return element_->Name(); }

 private:
  const char* Raw(const char* name);
  [[noreturn]] void FailAttr(const char* name, const std::string& message) const;

  const tinyxml2::XMLElement* element_;
  SourceLocation where_;
  std::vector<ImportWarning>* warnings_;
  std::vector<std::string> consumed_;
};

// Parses whitespace-separated finite numbers; false on any malformed, NaN or infinite token.
bool ParseNumbers(const char* text, std::vector<double>* out);

}  // namespace rfb::sim::mjcf
