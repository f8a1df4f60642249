// A long reference from a short one, for the offline benchmark (experiments/bench_offline.sh, issue
// 4: "a 332 s recording, concatenate recordings"): copies of one recording end to end.
//
// Butt joints (crossfade 0) put an unphysical step into the reference at every seam: the bundled
// city drive ends braking at f_x = +3.0 m/s^2 and starts at -0.86 m/s^2, a 3.86 m/s^2 step within one
// 12 ms sample that no car produces. With a crossfade the last `crossfade` seconds of a copy fade into
// the first ones of the next (raised-cosine weights), so f_H and omega_H stay continuous; each copy
// after the first is shortened by the overlap. docs/offline.md has what the seams do to the solver.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "io/recording.h"

namespace cms {

// `one` repeated until `duration` seconds (n = round(duration / ts) + 1 samples, time from 0); for
// n <= n_one the first n samples of `one`, whatever the crossfade. Otherwise copy c >= 1 starts at
// sample c (n_one - overlap), overlap = round(crossfade / ts), and its first `overlap` samples are
// (1 - a_j) one[n_one - overlap + j] + a_j one[j], a_j = (1 - cos(pi j / overlap)) / 2.
// Throws std::invalid_argument for duration <= 0 or a crossfade outside [0, half the recording).
inline Recording RepeatRecording(const Recording& one, double duration, double crossfade) {
  const double ts = one.sample_time;
  const Eigen::Index n_one = one.size();
  if (!(duration > 0.0)) throw std::invalid_argument("RepeatRecording: duration must be positive");
  const Eigen::Index overlap = std::lround(crossfade / ts);
  if (!(crossfade >= 0.0) || 2 * overlap >= n_one) {
    throw std::invalid_argument("RepeatRecording: crossfade must be in [0, " +
                                std::to_string(0.5 * (n_one - 1) * ts) + ") s");
  }
  const Eigen::Index n = std::lround(duration / ts) + 1;
  // Up to the recording's own length there is no seam: the recording itself, cut.
  const Eigen::Index period = n <= n_one ? n_one : n_one - overlap;
  Recording r;
  r.sample_time = ts;
  r.time.resize(n);
  r.specific_force.resize(n, 3);
  r.angular_velocity.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index c = i / period, j = i % period;
    r.time[i] = i * ts;
    if (c > 0 && j < overlap) {
      const double a = 0.5 - 0.5 * std::cos(M_PI * static_cast<double>(j) / overlap);
      r.specific_force.row(i) =
          (1.0 - a) * one.specific_force.row(period + j) + a * one.specific_force.row(j);
      r.angular_velocity.row(i) =
          (1.0 - a) * one.angular_velocity.row(period + j) + a * one.angular_velocity.row(j);
    } else {
      r.specific_force.row(i) = one.specific_force.row(j);
      r.angular_velocity.row(i) = one.angular_velocity.row(j);
    }
  }
  r.numeric_attributes["duration"] = duration;
  r.numeric_attributes["crossfade"] = n <= n_one ? 0.0 : overlap * ts;
  return r;
}

}  // namespace cms
