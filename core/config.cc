#include "core/config.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>

namespace cms {
namespace {

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

// Upper bounds of the integer keys (docs/model.md): far above any use, low enough that the
// controller's and the offline problem's memory stays bounded.
constexpr int kMaxStageSteps = 1000;
constexpr int kMaxHorizon = 10000;

bool ValidKey(const std::string& key) {
  if (key.empty()) return false;
  for (char c : key) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.')) return false;
  }
  return true;
}

}  // namespace

ConfigFile ConfigFile::Parse(const std::string& text, const std::string& source) {
  ConfigFile config;
  config.source_ = source;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    line = Trim(line);
    if (line.empty()) continue;
    const std::string where = source + ":" + std::to_string(line_number);
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      throw ConfigError(where + ": expected 'key = value[, value ...]', got '" + line + "'");
    }
    const std::string key = Trim(line.substr(0, eq));
    if (!ValidKey(key)) throw ConfigError(where + ": invalid key '" + key + "'");
    if (config.entries_.count(key)) {
      throw ConfigError(where + ": key '" + key + "' is set twice (first at line " +
                        std::to_string(config.entries_[key].line) + ")");
    }
    Entry entry;
    entry.line = line_number;
    std::stringstream values(line.substr(eq + 1));
    std::string item;
    while (std::getline(values, item, ',')) {
      item = Trim(item);
      char* end = nullptr;
      errno = 0;
      const double value = std::strtod(item.c_str(), &end);
      if (item.empty() || end != item.c_str() + item.size()) {
        throw ConfigError(where + ": key '" + key + "': '" + item + "' is not a number");
      }
      // NaN, inf and values out of the double range are caught here, with the line, whichever
      // module later takes the key.
      if (errno == ERANGE || !std::isfinite(value)) {
        throw ConfigError(where + ": key '" + key + "': value " +
                          std::to_string(entry.values.size() + 1) + " '" + item +
                          "' is not finite (or out of range)");
      }
      entry.values.push_back(value);
    }
    if (entry.values.empty()) throw ConfigError(where + ": key '" + key + "' has no value");
    config.entries_[key] = std::move(entry);
  }
  return config;
}

ConfigFile ConfigFile::Load(const std::string& path) {
  struct stat info;
  if (::stat(path.c_str(), &info) != 0) throw ConfigError(path + ": no such config file");
  if (!S_ISREG(info.st_mode)) {
    throw ConfigError(path + ": not a regular file (config file expected)");
  }
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the config file (unreadable)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": cannot read the config file");
  const std::string text = buffer.str();
  if (text.find('\0') != std::string::npos) {
    throw ConfigError(path + ": not a text file (config file expected)");
  }
  return Parse(text, path);
}

std::string ConfigFile::Where(const std::string& key) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return source_;
  return source_ + ":" + std::to_string(it->second.line);
}

std::vector<double> ConfigFile::Take(const std::string& key, int expected_count) {
  const auto it = entries_.find(key);
  if (it == entries_.end()) throw ConfigError(source_ + ": missing key '" + key + "'");
  const Entry& e = it->second;
  if (static_cast<int>(e.values.size()) != expected_count) {
    throw ConfigError(Where(key) + ": key '" + key + "' needs " + std::to_string(expected_count) +
                      " values, got " + std::to_string(e.values.size()));
  }
  for (double v : e.values) {
    if (!std::isfinite(v)) throw ConfigError(Where(key) + ": key '" + key + "' is not finite");
  }
  used_.insert(key);
  return e.values;
}

double ConfigFile::TakeScalar(const std::string& key) { return Take(key, 1)[0]; }

void ConfigFile::CheckAllUsed() const {
  std::string unknown;
  for (const auto& [key, entry] : entries_) {
    if (!used_.count(key)) {
      unknown += (unknown.empty() ? "" : ", ") + key + " (line " + std::to_string(entry.line) + ")";
    }
  }
  if (!unknown.empty()) throw ConfigError(source_ + ": unknown key(s): " + unknown);
}

void ApplyConfig(ConfigFile& config, CmsParameters* p) {
  // Integers with an upper bound: a horizon of 1e9 stages would parse but exhaust memory later.
  const auto take_int = [&](const std::string& key, int* out, int max_value) {
    if (!config.Has(key)) return;
    const double value = config.TakeScalar(key);
    if (value != std::floor(value) || std::abs(value) > 1e9) {
      throw ConfigError(config.Where(key) + ": key '" + key + "' must be an integer");
    }
    if (value > max_value) {
      throw ConfigError(config.Where(key) + ": key '" + key + "' must be <= " +
                        std::to_string(max_value) + ", got " +
                        std::to_string(static_cast<long>(value)));
    }
    *out = static_cast<int>(value);
  };
  const auto take_double = [&](const std::string& key, double* out) {
    if (config.Has(key)) *out = config.TakeScalar(key);
  };
  const auto take_vector = [&](const std::string& key, auto* out) {
    if (!config.Has(key)) return;
    const std::vector<double> values = config.Take(key, static_cast<int>(out->size()));
    for (int i = 0; i < out->size(); ++i) (*out)(i) = values[i];
  };
  const auto take_dh = [&](const std::string& key, const std::function<double&(DhRow&)>& field) {
    if (!config.Has(key)) return;
    const std::vector<double> values = config.Take(key, kNumDhAxes);
    for (int i = 0; i < kNumDhAxes; ++i) field(p->dh[i]) = values[i];
  };

  take_double("sample_time", &p->sample_time);
  take_int("stage_steps", &p->stage_steps, kMaxStageSteps);
  take_int("horizon", &p->horizon, kMaxHorizon);
  take_int("fine_stages", &p->fine_stages, kMaxHorizon);
  take_int("coarse_stages", &p->coarse_stages, kMaxHorizon);
  take_int("coarse_stage_steps", &p->coarse_stage_steps, kMaxStageSteps);
  take_dh("dh_a", [](DhRow& r) -> double& { return r.a; });
  take_dh("dh_d", [](DhRow& r) -> double& { return r.d; });
  take_dh("dh_alpha", [](DhRow& r) -> double& { return r.alpha; });
  take_dh("dh_theta_offset", [](DhRow& r) -> double& { return r.theta_offset; });
  take_vector("head_offset", &p->head_offset);
  if (config.Has("head_rotation")) {  // row-major
    const std::vector<double> values = config.Take("head_rotation", 9);
    for (int i = 0; i < 9; ++i) p->head_rotation(i / 3, i % 3) = values[i];
  }
  take_double("cabin_radius", &p->cabin_radius);
  take_double("cabin_zero", &p->cabin_zero);
  take_vector("gravity", &p->gravity);
  take_vector("q_min", &p->limits.q_min);
  take_vector("q_max", &p->limits.q_max);
  take_vector("v_max", &p->limits.v_max);
  take_vector("v_max_terminal", &p->limits.v_max_terminal);
  take_vector("u_max", &p->limits.u_max);
  take_vector("w_u", &p->w_u);
  take_vector("w_q", &p->w_q);
  take_vector("w_v", &p->w_v);
  take_vector("w_q_terminal", &p->w_q_terminal);
  take_vector("w_v_terminal", &p->w_v_terminal);
  take_vector("w_y", &p->w_y);
  take_vector("q_neutral", &p->q_neutral);
  const char* channel_keys[3] = {"vibration_x", "vibration_y", "vibration_z"};
  for (int c = 0; c < 3; ++c) {
    if (!config.Has(channel_keys[c])) continue;
    const std::vector<double> v = config.Take(channel_keys[c], 6);  // delay, b2, b1, b0, a1, a0
    p->vibration[c] = {v[0], v[1], v[2], v[3], v[4], v[5]};
  }
  take_double("angular_velocity_delay", &p->angular_velocity_delay);
  take_int("tightening_steps", &p->tightening_steps, kMaxHorizon);
  take_double("tightening_alpha", &p->tightening_alpha);
  take_double("levenberg_marquardt", &p->levenberg_marquardt);
  try {
    ValidateParameters(*p);
  } catch (const ConfigError& e) {
    // ValidateParameters names the parameter ("parameter 'w_q' ..."); point at its line if the file
    // set it.
    const std::string message = e.what();
    const auto open = message.find('\'');
    const auto close = open == std::string::npos ? open : message.find('\'', open + 1);
    const std::string key =
        close == std::string::npos ? "" : message.substr(open + 1, close - open - 1);
    throw ConfigError((config.Has(key) ? config.Where(key) : config.source()) + ": " + message);
  }
}

CmsParameters LoadParameters(const std::string& path) {
  CmsParameters params = DefaultParameters();
  if (path.empty()) return params;
  ConfigFile config = ConfigFile::Load(path);
  ApplyConfig(config, &params);
  config.CheckAllUsed();
  return params;
}

}  // namespace cms
