// Parameter files (core/config.h): overrides apply, and every kind of bad value is rejected with a
// message that names the key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "core/config.h"

namespace cms {
namespace {

CmsParameters Apply(const std::string& text) {
  CmsParameters p = DefaultParameters();
  ConfigFile config = ConfigFile::Parse(text, "test.cfg");
  ApplyConfig(config, &p);
  config.CheckAllUsed();
  return p;
}

// Expects ConfigError whose message contains every fragment.
void ExpectError(const std::string& text, const std::vector<std::string>& fragments) {
  try {
    Apply(text);
    FAIL() << "no error for: " << text;
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    for (const std::string& f : fragments) {
      EXPECT_NE(message.find(f), std::string::npos) << "'" << message << "' lacks '" << f << "'";
    }
  }
}

TEST(Config, DefaultsAreValid) { EXPECT_NO_THROW(ValidateParameters(DefaultParameters())); }

TEST(Config, OverridesApply) {
  const CmsParameters p = Apply(
      "# a comment\n"
      "sample_time = 0.01\n"
      "stage_steps = 2   # trailing comment\n"
      "w_y = 1, 1, 1, 5, 5, 5\n"
      "q_max = 9, 20, -0.98, 1.45, 3.016, 0.77, 3.016, 1.6\n"
      "vibration_y = 0.06, 0.5, 16, 420, 1.8, 420\n"
      "head_rotation = 0,0,1, 0,1,0, -1,0,0\n");
  EXPECT_EQ(p.sample_time, 0.01);
  EXPECT_EQ(p.stage_steps, 2);
  EXPECT_EQ(p.w_y[3], 5.0);
  EXPECT_EQ(p.limits.q_max[0], 9.0);
  EXPECT_EQ(p.vibration[1].delay, 0.06);
  EXPECT_EQ(p.horizon, DefaultParameters().horizon);  // untouched keys keep the defaults
}

TEST(Config, WrongLengthNamesKeyAndLine) {
  ExpectError("\nw_u = 1, 2, 3\n", {"w_u", "test.cfg:2", "8 values"});
}

TEST(Config, NonFiniteValue) { ExpectError("sample_time = nan\n", {"sample_time", "not finite"}); }

TEST(Config, NotANumber) { ExpectError("horizon = sixty\n", {"horizon", "not a number"}); }

TEST(Config, MinAboveMax) {
  ExpectError("q_min = 9.5, -20, -2.05, -0.68, -3.016, -0.77, -3.016, 1.5\n", {"q_min", "q_max"});
}

TEST(Config, NegativeWeight) {
  ExpectError("w_q = 0.12, 0, 0.2, -0.2, 0.2, 0.2, 0.2, 100\n", {"w_q", "negative"});
}

TEST(Config, UnknownKey) { ExpectError("sample_tme = 0.012\n", {"unknown", "sample_tme"}); }

TEST(Config, DuplicateKey) { ExpectError("horizon = 10\nhorizon = 20\n", {"horizon", "twice"}); }

TEST(Config, NonIntegerCount) { ExpectError("horizon = 10.5\n", {"horizon", "integer"}); }

TEST(Config, UnstableVibration) {
  ExpectError("vibration_x = 0.096, 0.98, 19, 480, -4.1, 480\n", {"vibration_x", "stable"});
}

TEST(Config, NotARotation) {
  ExpectError("head_rotation = 1,0,0, 0,1,0, 0,0,2\n", {"head_rotation", "rotation"});
}

TEST(Config, MissingFile) {
  EXPECT_THROW(LoadParameters("/nonexistent/cms.cfg"), ConfigError);
}

TEST(Config, LoadFromFile) {
  const std::string path = ::testing::TempDir() + std::to_string(::getpid()) + "_cms_config_test.cfg";
  {
    std::ofstream out(path);
    out << "horizon = 150\n";
  }
  EXPECT_EQ(LoadParameters(path).horizon, 150);
  EXPECT_EQ(LoadParameters("").horizon, DefaultParameters().horizon);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace cms
