// cms_model: evaluates the inertial output y(q, v, u) = [f_H; omega_H] of the CMS (docs/model.md).
//   cms_model --q=q0,...,q7 --v=v0,...,v7 --u=u0,...,u7 [--jacobian] [--config=FILE]
// prints `f_x f_y f_z omega_x omega_y omega_z` and, with --jacobian, six rows of dy/d(q, v, u).
// Exit codes (io/cli.h): 0 printed, 2 bad input.
#include <gflags/gflags.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "core/config.h"
#include "core/kinematics.h"
#include "io/cli.h"

DEFINE_string(q, "", "axis positions q0..q7, comma-separated (default: the neutral state)");
DEFINE_string(v, "", "axis velocities v0..v7 (default: 0)");
DEFINE_string(u, "", "axis accelerations u0..u7 (default: 0)");
DEFINE_bool(jacobian, false, "also print dy/d(q, v, u): six rows of 24 numbers");
DEFINE_string(config, "", "optional parameter file overriding the defaults");

namespace {

// Parses exactly 8 comma-separated finite numbers; on failure prints which flag and exits 2.
cms::VecAxes ParseAxes(const std::string& flag, const std::string& text) {
  cms::VecAxes out;
  std::stringstream in(text);
  std::string item;
  int count = 0;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(item.c_str(), &end);
    const bool whole = !item.empty() && end == item.c_str() + item.size();
    if (!whole || errno == ERANGE || !std::isfinite(value)) {
      std::fprintf(stderr, "cms_model: --%s: '%s' is not a finite number\n", flag.c_str(),
                   item.c_str());
      std::exit(cms::cli::kExitBadInput);
    }
    if (count < cms::kNumAxes) out[count] = value;
    ++count;
  }
  if (!text.empty() && text.back() == ',') count = -1;  // a trailing comma hides an empty value
  if (count != cms::kNumAxes) {
    std::fprintf(stderr, "cms_model: --%s needs %d comma-separated values, got '%s'\n",
                 flag.c_str(), cms::kNumAxes, text.c_str());
    std::exit(cms::cli::kExitBadInput);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "cms_model --q=q0,...,q7 --v=v0,...,v7 --u=u0,...,u7 [--jacobian] [--config=FILE]");
  if (!cms::cli::ParseFlags("cms_model", &argc, &argv)) return cms::cli::kExitBadInput;
  cms::CmsParameters params;
  try {
    params = cms::LoadParameters(FLAGS_config);
  } catch (const cms::ConfigError& e) {
    std::fprintf(stderr, "cms_model: %s\n", e.what());
    return cms::cli::kExitBadInput;
  }
  const cms::VecAxes q = FLAGS_q.empty() ? params.q_neutral : ParseAxes("q", FLAGS_q);
  const cms::VecAxes v = FLAGS_v.empty() ? cms::VecAxes::Zero() : ParseAxes("v", FLAGS_v);
  const cms::VecAxes u = FLAGS_u.empty() ? cms::VecAxes::Zero() : ParseAxes("u", FLAGS_u);
  cms::VecX x;
  x << q, v;
  cms::OutputJacobian J;
  const cms::VecY y = cms::InertialOutputWithJacobian(params, x, u, FLAGS_jacobian ? &J : nullptr);
  std::printf("%.10g %.10g %.10g %.10g %.10g %.10g\n", y[0], y[1], y[2], y[3], y[4], y[5]);
  if (FLAGS_jacobian) {
    for (int r = 0; r < cms::kNy; ++r) {
      for (int c = 0; c < cms::kNumOutputArgs; ++c) {
        std::printf(c == 0 ? "%.10g" : " %.10g", J(r, c));
      }
      std::printf("\n");
    }
  }
  return 0;
}
