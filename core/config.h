// Configuration files: plain text, one `key = value[, value ...]` per line, `#` starts a comment.
// Every key overrides one parameter of CmsParameters (see docs/model.md for the list); other
// modules (online, plant, ...) read their own keys from the same file through ConfigFile. A key
// that no module consumes is an error, so a misspelt key never goes unnoticed.
#pragma once

#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/parameters.h"

namespace cms {

// Bad configuration: the message names the file, the line and the key.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A parsed config file. Values are kept as numbers; consumers take the keys they know.
class ConfigFile {
 public:
  ConfigFile() = default;
  // Parses text; `source` names it in error messages (a path, or "<string>").
  static ConfigFile Parse(const std::string& text, const std::string& source);
  static ConfigFile Load(const std::string& path);

  bool Has(const std::string& key) const { return entries_.count(key) > 0; }
  // Takes the values of `key` and marks it used; throws ConfigError if the count differs from
  // `expected_count` (or is not 1 for TakeScalar) or a value is not finite.
  std::vector<double> Take(const std::string& key, int expected_count);
  double TakeScalar(const std::string& key);
  // Throws ConfigError listing every key no consumer took.
  void CheckAllUsed() const;
  // "file:line" of a key, for messages.
  std::string Where(const std::string& key) const;
  const std::string& source() const { return source_; }

 private:
  struct Entry {
    std::vector<double> values;
    int line = 0;
  };
  std::string source_;
  std::map<std::string, Entry> entries_;
  std::set<std::string> used_;
};

// Applies every CmsParameters key present in `config` to `params` (consuming them) and validates
// the result; errors name the key and where it was set.
void ApplyConfig(ConfigFile& config, CmsParameters* params);

// DefaultParameters() overridden by the file at `path`; an empty path gives the defaults. Every
// key must be a CmsParameters key.
CmsParameters LoadParameters(const std::string& path);

}  // namespace cms
