// Typed, range-checked reading of TOML tables with errors that name the file, line, key, value and
// the allowed range. Used at start-up only (NOT real-time safe: allocates and throws).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <toml++/toml.h>

namespace svoc::config {

// Thrown for any problem in a configuration or scenario file. what() is a complete, human-readable
// message: "<file>:<line>:<col>: <key>: <problem>".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses a TOML file, converting toml++ parse errors into ConfigError with file and line.
toml::table ParseFile(const std::string& path);
// Parses TOML text (for tests and embedded defaults); `name` stands in for the file name in errors.
toml::table ParseString(std::string_view text, const std::string& name);

// Reads one table. Every key read is remembered so Finish() can reject unknown (misspelt) keys.
// A misspelt key is named before the error it causes: when a key is missing, or any other error is
// raised in this table (Fail, a range error, a check over several keys), a key of the table that was
// never read and is one or two inserted / deleted characters (or only the case) away from a key the
// loader asked for and did not find is reported first: "grid[0].residul_pu: unknown key (misspelt?
// did you mean residual_pu?)".
class TableReader {
 public:
  TableReader(const toml::table& table, std::string file, std::string prefix = "");

  // A required finite number in [lo, hi]; `unit` is shown in errors ("V", "A/V", "s").
  double Number(std::string_view key, double lo, double hi, std::string_view unit);
  // Optional number: returns `fallback` when the key is absent.
  double NumberOr(std::string_view key, double fallback, double lo, double hi, std::string_view unit);
  // A required array of exactly `n` finite numbers, each in [lo, hi].
  std::vector<double> NumberArray(std::string_view key, std::size_t n, double lo, double hi,
                                  std::string_view unit);
  std::int64_t Integer(std::string_view key, std::int64_t lo, std::int64_t hi);
  std::int64_t IntegerOr(std::string_view key, std::int64_t fallback, std::int64_t lo, std::int64_t hi);
  bool Bool(std::string_view key);
  bool BoolOr(std::string_view key, bool fallback);
  // A required string that must be one of `allowed` (if non-empty; a list or a table of names such
  // as common/names.hpp's).
  std::string String(std::string_view key, std::span<const std::string_view> allowed);
  std::string String(std::string_view key, std::initializer_list<std::string_view> allowed = {}) {
    return String(key, std::span<const std::string_view>(allowed.begin(), allowed.size()));
  }
  std::string StringOr(std::string_view key, std::string fallback, std::span<const std::string_view> allowed);
  std::string StringOr(std::string_view key, std::string fallback,
                       std::initializer_list<std::string_view> allowed = {}) {
    return StringOr(key, std::move(fallback), std::span<const std::string_view>(allowed.begin(), allowed.size()));
  }
  // A required array of strings (at least min_n), each one of `allowed` if that is non-empty.
  std::vector<std::string> StringArray(std::string_view key, std::size_t min_n,
                                       std::span<const std::string_view> allowed);
  std::vector<std::string> StringArray(std::string_view key, std::size_t min_n = 1,
                                       std::initializer_list<std::string_view> allowed = {}) {
    return StringArray(key, min_n, std::span<const std::string_view>(allowed.begin(), allowed.size()));
  }
  // A required array of at least min_n finite numbers, each in [lo, hi] (any length).
  std::vector<double> NumberList(std::string_view key, std::size_t min_n, double lo, double hi,
                                 std::string_view unit);
  // A required array of at least one boolean.
  std::vector<bool> BoolArray(std::string_view key);
  // Whether the key is present (also remembered as a key the loader knows, for the misspelt check).
  bool Has(std::string_view key) const;
  // The keys of this table in source order (marks none of them read).
  std::vector<std::string> Keys() const;
  // A required sub-table.
  TableReader Table(std::string_view key);
  // A required array of tables (may be empty if `allow_empty`).
  std::vector<TableReader> TableArray(std::string_view key, bool allow_empty = true);
  // Throws if the table holds a key that was never read.
  void Finish() const;

  // Error helpers, for checks that span several keys.
  [[noreturn]] void Fail(std::string_view key, const std::string& problem) const;
  const std::string& prefix() const { return prefix_; }
  const std::string& file() const { return file_; }
  // "file:line:col" of the key (of the table if the key is absent), for messages that name two places.
  std::string Where(std::string_view key) const;
  // The full name of a key of this table ("controller.loop.kp_v").
  std::string Key(std::string_view key) const;

 private:
  const toml::node* Get(std::string_view key, bool required, std::string_view expected);
  std::string Where(const toml::node* node) const;
  // Throws the "unknown key (misspelt?)" error if an unread key looks like a key asked for and absent.
  void ThrowIfMisspelt(std::string_view also_asked = {}) const;

  const toml::table* table_;
  std::string file_;
  std::string prefix_;
  std::set<std::string, std::less<>> used_;
  mutable std::set<std::string, std::less<>> asked_;  // every key the loader asked about (Has, Get)
};

// Prints a TOML value as written where the type says it ("50000.0", "\"abc\"", "true").
std::string DescribeValue(const toml::node& node);

}  // namespace svoc::config
