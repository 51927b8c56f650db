// Vehicles shared by the closed-loop tests: published parameter sets, each with its source.
#pragma once

#include <pathmpc/bicycle.hpp>

namespace pathmpc_test {

// CommonRoad's BMW 320i (parameters_vehicle2, as its single-track model uses them; docs/tuning.md
// "Tyres"), with a 1 rad/s steering rate (see tests/test_dynamic_closed_loop.cpp, the laps) and a
// 0.05 s steering lag.
template <typename S>
pathmpc::VehicleParameters<S> bmw320i() {
  pathmpc::VehicleParameters<S> p;
  p.wheelbase = S(2.5789);
  p.cg_to_rear_axle = S(1.4227);
  p.mass = S(1093.3);
  p.yaw_inertia = S(1791.6);
  p.cg_height = S(0.6137);
  p.cornering_stiffness_front = S(129697);
  p.cornering_stiffness_rear = S(105400);
  p.friction = S(1.0489);
  p.width = S(1.61);
  p.length = S(4.51);
  p.rear_overhang = S(0.9);
  p.max_steer = S(0.9);
  p.max_steer_rate = S(1.0);
  p.steer_time_constant = S(0.05);
  p.max_lat_accel = S(4);
  p.max_accel = S(2);
  p.max_decel = S(5);
  return p;
}

}  // namespace pathmpc_test
