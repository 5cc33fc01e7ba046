// Typed reads out of one TOML table (toml++) with errors that name the file, the line and the
// key ("deploy.toml:12: key 'control.decimation': expected an integer >= 1"), and a check that
// rejects keys nobody asked for (a typo must not fall back to a default silently). Shared by the
// deploy file and the tracking environment's config; include it only in .cpp files (toml++ is
// heavy to compile).
#pragma once

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "sim/env/deploy_config.h"
#include "sim/util/error.h"

namespace rfb::sim {

// Parses TOML text (or a file); a syntax error is an InputError "path:line: not valid TOML: ...".
inline toml::table ParseTomlText(const std::string& text, const std::string& path) {
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    ThrowInputError(path, static_cast<int>(e.source().begin.line), std::string("not valid TOML: ") + std::string(e.description()));
  }
}
inline toml::table ParseTomlFile(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    ThrowInputError(path, static_cast<int>(e.source().begin.line), std::string("not valid TOML: ") + std::string(e.description()));
  }
}

// `where`, when given, receives "file:line" of every key read (for errors found later).
class TomlTableReader {
 public:
  TomlTableReader(const toml::table& table, std::string file, std::string prefix, std::map<std::string, std::string>* where = nullptr)
      : table_(table), file_(std::move(file)), prefix_(std::move(prefix)), where_(where) {}

  std::string Key(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

  std::string WhereOf(const toml::node& node, const std::string& key) const {
    const int line = static_cast<int>(node.source().begin.line);
    return FormatLocation(file_, line, "key '" + Key(key) + "'");
  }

  [[noreturn]] void Fail(const toml::node& node, const std::string& key, const std::string& message) const {
    throw InputError(WhereOf(node, key) + ": " + message);
  }

  const toml::node* Get(const std::string& key) {
    seen_.insert(key);
    const toml::node* node = table_.get(key);
    if (node && where_) (*where_)[Key(key)] = FormatLocation(file_, static_cast<int>(node->source().begin.line), "");
    return node;
  }

  // Keys of the table that no Get asked for are typos or unsupported options.
  void RejectUnknown(const std::vector<std::string>& known) const {
    for (const auto& [k, node] : table_) {
      const std::string key(k.str());
      if (seen_.count(key)) continue;
      std::string list;
      for (const std::string& n : known) list += (list.empty() ? "" : ", ") + n;
      Fail(node, key, "unknown key (expected one of: " + list + ")");
    }
  }

  bool Number(const std::string& key, double* out) {
    const toml::node* n = Get(key);
    if (!n) return false;
    *out = NumberOf(*n, key);
    return true;
  }

  double NumberOf(const toml::node& n, const std::string& key) const {
    if (const auto* f = n.as_floating_point()) {
      if (!std::isfinite(f->get())) Fail(n, key, "expected a finite number");
      return f->get();
    }
    if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
    Fail(n, key, std::string("expected a number, found ") + TypeName(n));
  }

  // A number that must be > 0 (>= 0 with allow_zero).
  bool Positive(const std::string& key, double* out, bool allow_zero = false) {
    if (!Number(key, out)) return false;
    if (allow_zero ? *out < 0.0 : !(*out > 0.0))
      Fail(*table_.get(key), key, std::string("expected a number ") + (allow_zero ? ">= 0" : "> 0") + ", found " + std::to_string(*out));
    return true;
  }

  bool Integer(const std::string& key, long long* out) {
    const toml::node* n = Get(key);
    if (!n) return false;
    const auto* i = n->as_integer();
    if (!i) Fail(*n, key, std::string("expected an integer, found ") + TypeName(*n));
    *out = i->get();
    return true;
  }

  bool Bool(const std::string& key, bool* out) {
    const toml::node* n = Get(key);
    if (!n) return false;
    const auto* b = n->as_boolean();
    if (!b) Fail(*n, key, std::string("expected true or false, found ") + TypeName(*n));
    *out = b->get();
    return true;
  }

  bool String(const std::string& key, std::string* out) {
    const toml::node* n = Get(key);
    if (!n) return false;
    const auto* s = n->as_string();
    if (!s) Fail(*n, key, std::string("expected a string, found ") + TypeName(*n));
    *out = s->get();
    return true;
  }

  bool Numbers(const std::string& key, std::vector<double>* out, bool allow_scalar) {
    const toml::node* n = Get(key);
    if (!n) return false;
    *out = NumbersOf(*n, key, allow_scalar);
    return true;
  }

  std::vector<double> NumbersOf(const toml::node& n, const std::string& key, bool allow_scalar) const {
    if (allow_scalar && (n.is_floating_point() || n.is_integer())) return {NumberOf(n, key)};
    const auto* a = n.as_array();
    if (!a) Fail(n, key, std::string(allow_scalar ? "expected a number or an array of numbers" : "expected an array of numbers") +
                             ", found " + TypeName(n));
    std::vector<double> values;
    for (size_t i = 0; i < a->size(); ++i) values.push_back(NumberOf(*a->get(i), key + "[" + std::to_string(i) + "]"));
    if (values.empty()) Fail(n, key, "expected a non-empty array");
    return values;
  }

  bool Strings(const std::string& key, std::vector<std::string>* out) {
    const toml::node* n = Get(key);
    if (!n) return false;
    const auto* a = n->as_array();
    if (!a) Fail(*n, key, std::string("expected an array of strings, found ") + TypeName(*n));
    out->clear();
    for (size_t i = 0; i < a->size(); ++i) {
      const auto* s = a->get(i)->as_string();
      if (!s) Fail(*a->get(i), key + "[" + std::to_string(i) + "]", std::string("expected a string, found ") + TypeName(*a->get(i)));
      out->push_back(s->get());
    }
    if (out->empty()) Fail(*n, key, "expected a non-empty array");
    return true;
  }

  // One number, an array (policy order) or a table joint name -> number.
  bool PerJoint(const std::string& key, PerJointValues* out) {
    const toml::node* n = Get(key);
    if (!n) return false;
    out->where = WhereOf(*n, key);
    if (const auto* t = n->as_table()) {
      for (const auto& [k, v] : *t) out->by_name[std::string(k.str())] = NumberOf(v, key + "." + std::string(k.str()));
      if (out->by_name.empty()) Fail(*n, key, "expected a non-empty table");
    } else {
      out->list = NumbersOf(*n, key, true);
    }
    return true;
  }

  const toml::table* Table(const std::string& key) {
    const toml::node* n = Get(key);
    if (!n) return nullptr;
    const auto* t = n->as_table();
    if (!t) Fail(*n, key, std::string("expected a table [") + Key(key) + "], found " + TypeName(*n));
    return t;
  }

  static const char* TypeName(const toml::node& n) {
    switch (n.type()) {
      case toml::node_type::table: return "a table";
      case toml::node_type::array: return "an array";
      case toml::node_type::string: return "a string";
      case toml::node_type::integer: return "an integer";
      case toml::node_type::floating_point: return "a float";
      case toml::node_type::boolean: return "a boolean";
      case toml::node_type::date: return "a date";
      case toml::node_type::time: return "a time";
      case toml::node_type::date_time: return "a date-time";
      default: return "nothing";
    }
  }

  const std::string& file() const { return file_; }

 private:
  const toml::table& table_;
  std::string file_, prefix_;
  std::map<std::string, std::string>* where_;
  std::set<std::string> seen_;
};

}  // namespace rfb::sim
