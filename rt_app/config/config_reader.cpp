#include "rt_app/config/config_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <cmath>
#include <sstream>

namespace svoc::config {
namespace {

// A float as TOML writes it: the shortest text that reads back the same, with a fraction or an
// exponent, so 50000.0 stays "50000.0" (not the integer "50000").
std::string FloatText(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string Lower(std::string_view s) {
  std::string o(s);
  for (char& c : o) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return o;
}

// True if one of a, b is the other with one or two characters inserted (a subsequence of it).
bool InsertedOrDeleted(std::string_view a, std::string_view b) {
  if (a.size() > b.size()) std::swap(a, b);
  if (b.size() - a.size() < 1 || b.size() - a.size() > 2 || a.size() < 2) return false;
  std::size_t i = 0;
  for (char c : b)
    if (i < a.size() && a[i] == c) ++i;
  return i == a.size();
}

bool LooksMisspelt(std::string_view unknown, std::string_view known) {
  if (unknown == known) return false;
  return Lower(unknown) == Lower(known) || InsertedOrDeleted(unknown, known);
}

}  // namespace

std::string DescribeValue(const toml::node& node) {
  std::ostringstream os;
  if (node.is_string()) {
    os << '"' << node.as_string()->get() << '"';
  } else if (node.is_table()) {
    os << "a table";
  } else if (node.is_array()) {
    os << "an array";
  } else if (auto f = node.as_floating_point()) {
    os << FloatText(f->get());
  } else if (auto i = node.as_integer()) {
    os << i->get();
  } else if (auto b = node.as_boolean()) {
    os << (b->get() ? "true" : "false");
  } else {
    os << "a " << node.type() << " value";
  }
  return os.str();
}

namespace {

std::string Describe(const toml::node& node) { return DescribeValue(node); }

std::string Range(double lo, double hi, std::string_view unit) {
  std::ostringstream os;
  os << "[" << lo << ", " << hi << "]";
  if (!unit.empty()) os << " " << unit;
  return os.str();
}

}  // namespace

toml::table ParseFile(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
       << e.description();
    throw ConfigError(os.str());
  }
}

toml::table ParseString(std::string_view text, const std::string& name) {
  try {
    return toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << name << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
       << e.description();
    throw ConfigError(os.str());
  }
}

TableReader::TableReader(const toml::table& table, std::string file, std::string prefix)
    : table_(&table), file_(std::move(file)), prefix_(std::move(prefix)) {}

std::string TableReader::Key(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

std::string TableReader::Where(const toml::node* node) const {
  std::ostringstream os;
  os << file_;
  const toml::source_region& src = node ? node->source() : table_->source();
  if (src.begin.line > 0) os << ":" << src.begin.line << ":" << src.begin.column;
  return os.str();
}

std::string TableReader::Where(std::string_view key) const { return Where(table_->get(key)); }

void TableReader::ThrowIfMisspelt(std::string_view also_asked) const {
  for (const auto& [k, v] : *table_) {
    const std::string_view unknown = k.str();
    if (used_.count(unknown) || asked_.count(unknown)) continue;
    std::string_view match;
    for (const auto& a : asked_)
      if (!table_->contains(a) && LooksMisspelt(unknown, a)) match = a;
    if (match.empty() && !also_asked.empty() && !table_->contains(also_asked) && LooksMisspelt(unknown, also_asked)) {
      match = also_asked;
    }
    if (!match.empty()) {
      throw ConfigError(Where(&v) + ": " + Key(unknown) + ": unknown key (misspelt? did you mean " +
                        std::string(match) + "?)");
    }
  }
}

void TableReader::Fail(std::string_view key, const std::string& problem) const {
  ThrowIfMisspelt(key);
  const toml::node* node = table_->get(key);
  throw ConfigError(Where(node) + ": " + Key(key) + ": " + problem);
}

const toml::node* TableReader::Get(std::string_view key, bool required, std::string_view expected) {
  used_.emplace(key);
  asked_.emplace(key);
  const toml::node* node = table_->get(key);
  if (node == nullptr && required) {
    ThrowIfMisspelt(key);
    throw ConfigError(Where(nullptr) + ": " + Key(key) + ": missing (expected " +
                      std::string(expected) + ")");
  }
  return node;
}

bool TableReader::Has(std::string_view key) const {
  asked_.emplace(key);
  return table_->contains(key);
}

std::vector<std::string> TableReader::Keys() const {
  std::vector<std::pair<std::pair<std::uint32_t, std::uint32_t>, std::string>> keys;
  for (const auto& [k, v] : *table_) {
    const auto& b = v.source().begin;
    keys.push_back({{b.line, b.column}, std::string(k.str())});
  }
  std::sort(keys.begin(), keys.end());
  std::vector<std::string> out;
  for (auto& k : keys) out.push_back(std::move(k.second));
  return out;
}

std::vector<std::string> TableReader::StringArray(std::string_view key, std::size_t min_n,
                                                  std::span<const std::string_view> allowed) {
  std::string expected = "an array of at least " + std::to_string(min_n) + " strings";
  if (allowed.size() > 0) {
    expected += ", each one of";
    for (auto a : allowed) expected += " \"" + std::string(a) + "\"";
  }
  const toml::node* node = Get(key, true, expected);
  auto arr = node->as_array();
  if (!arr || arr->size() < min_n) Fail(key, Describe(*node) + " is not " + expected);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = *arr->get(i);
    auto s = e.as_string();
    if (!s) Fail(key, "element " + std::to_string(i) + " (" + Describe(e) + ") is not a string (expected " + expected + ")");
    bool ok = allowed.size() == 0;
    for (auto a : allowed) ok = ok || a == s->get();
    if (!ok) Fail(key, "element " + std::to_string(i) + " = \"" + s->get() + "\" is not allowed (expected " + expected + ")");
    out.push_back(s->get());
  }
  return out;
}

std::vector<bool> TableReader::BoolArray(std::string_view key) {
  const std::string expected = "an array of at least one of true / false";
  const toml::node* node = Get(key, true, expected);
  auto arr = node->as_array();
  if (!arr || arr->empty()) Fail(key, Describe(*node) + " is not " + expected);
  std::vector<bool> out;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    auto b = arr->get(i)->as_boolean();
    if (!b) Fail(key, "element " + std::to_string(i) + " (" + Describe(*arr->get(i)) + ") is not true or false");
    out.push_back(b->get());
  }
  return out;
}

std::vector<double> TableReader::NumberList(std::string_view key, std::size_t min_n, double lo, double hi,
                                            std::string_view unit) {
  const std::string expected = "an array of at least " + std::to_string(min_n) + " numbers, each in " +
                               Range(lo, hi, unit);
  const toml::node* node = Get(key, true, expected);
  auto arr = node->as_array();
  if (!arr || arr->size() < min_n) Fail(key, Describe(*node) + " is not " + expected);
  return NumberArray(key, arr->size(), lo, hi, unit);
}

double TableReader::Number(std::string_view key, double lo, double hi, std::string_view unit) {
  const std::string expected = "a number in " + Range(lo, hi, unit);
  const toml::node* node = Get(key, true, expected);
  double v = 0.0;
  if (auto f = node->as_floating_point()) {
    v = f->get();
  } else if (auto i = node->as_integer()) {
    v = static_cast<double>(i->get());
  } else {
    Fail(key, Describe(*node) + " is not a number (expected " + expected + ")");
  }
  if (!std::isfinite(v)) Fail(key, Describe(*node) + " is not finite (expected " + expected + ")");
  if (v < lo || v > hi) Fail(key, Describe(*node) + " is out of range " + Range(lo, hi, unit));
  return v;
}

double TableReader::NumberOr(std::string_view key, double fallback, double lo, double hi,
                             std::string_view unit) {
  if (!Has(key)) {
    used_.emplace(key);
    return fallback;
  }
  return Number(key, lo, hi, unit);
}

std::vector<double> TableReader::NumberArray(std::string_view key, std::size_t n, double lo,
                                             double hi, std::string_view unit) {
  const std::string expected =
      "an array of " + std::to_string(n) + " numbers, each in " + Range(lo, hi, unit);
  const toml::node* node = Get(key, true, expected);
  auto arr = node->as_array();
  if (!arr || arr->size() != n) Fail(key, Describe(*node) + " is not " + expected);
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) {
    const toml::node& e = *arr->get(i);
    double v = 0.0;
    if (auto f = e.as_floating_point()) {
      v = f->get();
    } else if (auto k = e.as_integer()) {
      v = static_cast<double>(k->get());
    } else {
      Fail(key, "element " + std::to_string(i) + " (" + Describe(e) + ") is not a number (expected " +
                    expected + ")");
    }
    if (!std::isfinite(v) || v < lo || v > hi) {
      Fail(key, "element " + std::to_string(i) + " = " + Describe(e) + " is out of range " +
                    Range(lo, hi, unit));
    }
    out.push_back(v);
  }
  return out;
}

std::int64_t TableReader::Integer(std::string_view key, std::int64_t lo, std::int64_t hi) {
  const std::string expected =
      "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  const toml::node* node = Get(key, true, expected);
  auto i = node->as_integer();
  if (!i) Fail(key, Describe(*node) + " is not an integer (expected " + expected + ")");
  const std::int64_t v = i->get();
  if (v < lo || v > hi) Fail(key, Describe(*node) + " is out of range (expected " + expected + ")");
  return v;
}

std::int64_t TableReader::IntegerOr(std::string_view key, std::int64_t fallback, std::int64_t lo,
                                    std::int64_t hi) {
  if (!Has(key)) {
    used_.emplace(key);
    return fallback;
  }
  return Integer(key, lo, hi);
}

bool TableReader::Bool(std::string_view key) {
  const toml::node* node = Get(key, true, "true or false");
  auto b = node->as_boolean();
  if (!b) Fail(key, Describe(*node) + " is not a boolean (expected true or false)");
  return b->get();
}

bool TableReader::BoolOr(std::string_view key, bool fallback) {
  if (!Has(key)) {
    used_.emplace(key);
    return fallback;
  }
  return Bool(key);
}

std::string TableReader::String(std::string_view key, std::span<const std::string_view> allowed) {
  std::string expected = "a string";
  if (allowed.size() > 0) {
    expected = "one of";
    for (auto a : allowed) expected += " \"" + std::string(a) + "\"";
  }
  const toml::node* node = Get(key, true, expected);
  auto s = node->as_string();
  if (!s) Fail(key, Describe(*node) + " is not a string (expected " + expected + ")");
  std::string v = s->get();
  if (allowed.size() > 0) {
    bool ok = false;
    for (auto a : allowed) ok = ok || (a == v);
    if (!ok) Fail(key, "\"" + v + "\" is not allowed (expected " + expected + ")");
  }
  return v;
}

std::string TableReader::StringOr(std::string_view key, std::string fallback,
                                  std::span<const std::string_view> allowed) {
  if (!Has(key)) {
    used_.emplace(key);
    return fallback;
  }
  return String(key, allowed);
}

TableReader TableReader::Table(std::string_view key) {
  const toml::node* node = Get(key, true, "a table");
  auto t = node->as_table();
  if (!t) Fail(key, Describe(*node) + " is not a table");
  return TableReader(*t, file_, Key(key));
}

std::vector<TableReader> TableReader::TableArray(std::string_view key, bool allow_empty) {
  std::vector<TableReader> out;
  if (!Has(key)) {
    used_.emplace(key);
    if (!allow_empty) Fail(key, "missing (expected an array of tables, [[" + Key(key) + "]])");
    return out;
  }
  const toml::node* node = Get(key, true, "an array of tables");
  auto arr = node->as_array();
  if (!arr) Fail(key, Describe(*node) + " is not an array of tables ([[" + Key(key) + "]])");
  std::size_t idx = 0;
  for (const toml::node& elem : *arr) {
    auto t = elem.as_table();
    if (!t) Fail(key, "element " + std::to_string(idx) + " is not a table");
    out.emplace_back(*t, file_, Key(key) + "[" + std::to_string(idx) + "]");
    ++idx;
  }
  if (out.empty() && !allow_empty) Fail(key, "is empty (expected at least one entry)");
  return out;
}

void TableReader::Finish() const {
  ThrowIfMisspelt();
  for (const auto& [k, v] : *table_) {
    if (used_.find(k.str()) == used_.end()) {
      throw ConfigError(Where(&v) + ": " + Key(k.str()) + ": unknown key (misspelt?)");
    }
  }
}

}  // namespace svoc::config
