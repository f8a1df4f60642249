// Reference signals from a vehicle model (docs/formats.md, "Vehicle maneuvers"): a car driven along a
// path by a preview driver, with the linear single-track ("bicycle") model for its lateral and yaw
// motion and a second-order roll mode, and the specific force and angular velocity at the driver's
// head in the head frame H (X forward, Y left, Z up), f = g - r'' as everywhere in the project.
//
//   lateral / yaw (body frame, constant speed v, front steering angle delta):
//     m (v_y' + v r) = F_f + F_r,   I_z r' = l_f F_f - l_r F_r,
//     F_f = C_f (delta - (v_y + l_f r) / v),   F_r = C_r (-(v_y - l_r r) / v);
//   roll angle phi (outwards in a turn): phi'' + 2 zeta w phi' + w^2 phi = w^2 K_phi a_y;
//   path: psi' = r, X' = v cos psi - v_y sin psi, Y' = v sin psi + v_y cos psi;
//   driver: delta = K_y (Y_path(X + v T_p) - (Y + v T_p sin psi)) - K_r r (rate-limited, saturated).
//
// The outputs, with a_x = -v_y r and a_y = v_y' + v r in the body frame:
//   f_x = -a_x,  f_y = -a_y cos phi - g sin phi,  f_z = a_y sin phi - g cos phi,
//   omega = (phi', r sin phi, r cos phi).
#pragma once

#include <string>

#include "io/recording.h"

namespace cms {

// Parameters of a mid-size car (the single-track values of a typical compact saloon).
struct VehicleParameters {
  double mass = 1500.0;                // [kg]
  double yaw_inertia = 2600.0;         // I_z [kg m^2]
  double front_axle = 1.2;             // l_f, centre of gravity to front axle [m]
  double rear_axle = 1.5;              // l_r [m]
  double front_cornering = 90000.0;    // C_f, per axle [N/rad]
  double rear_cornering = 110000.0;    // C_r [N/rad]
  double roll_gradient = 0.0070;       // K_phi [rad per m/s^2] (4 deg per g)
  double roll_frequency = 1.5;         // w / 2 pi [Hz]
  double roll_damping = 0.5;           // zeta
};

// A double lane change after ISO 3888-1: straight, over `offset` to the left in `transition_1`
// metres, `side_lane` metres there, back in `transition_2` metres, straight again, at a constant
// `speed`; the path's transitions are raised cosines.
struct DoubleLaneChangeOptions {
  double speed_kmh = 80.0;
  double offset = 3.5;           // [m]
  double entry = 15.0;           // [m] straight before the first transition
  double transition_1 = 30.0;    // [m]
  double side_lane = 25.0;       // [m]
  double transition_2 = 25.0;    // [m]
  double exit = 30.0;            // [m] straight after
  double lead_in = 2.0;          // [s] straight driving before `entry` (at rest in the reference)
  double tail = 3.0;             // [s] after `exit`
  double preview_time = 0.6;     // T_p [s]
  double path_gain = 0.05;       // K_y [rad/m]
  double yaw_damping = 0.0;      // K_r [rad per rad/s]
  double max_steering = 0.12;    // [rad] at the wheels
  double max_steering_rate = 0.6;  // [rad/s] at the wheels
  double sample_time = 0.012;
  VehicleParameters vehicle;
};

// The maneuver's reference at i ts, i = 0..n-1 (integrated with RK4 at ts / 12). Root attributes:
// source = "double_lane_change", speed_kmh, offset, max_lateral_acceleration, max_yaw_rate,
// max_path_error (m). Throws InputError for a non-positive speed, sample time or length.
Recording MakeDoubleLaneChange(const DoubleLaneChangeOptions& options);

}  // namespace cms
