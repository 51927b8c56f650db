// Example 06: a path from a CSV file, with road widths.
//
// read_path_csv_file() (pathmpc/path_csv.hpp) reads `x,y` or `x,y,w_right,w_left` rows [m],
// optionally scaled; with widths, ReferencePath bounds the corridor by the road edges (less half
// the car's width), so the car stays on the road without settings.corridor.road_left / road_right.
// Here: the first 40 m of the Spielberg circuit's centre line (TUMFTM racetrack-database, LGPL-3.0,
// tests/data/tracks/SOURCE.md) at 1:10, driven at 1 m/s, with a 0.5 m wide board across the
// right half of the track at s = 20 m: the car has to swerve to the left, up to the left edge.
// Exit status 0 when the car passes the board on its left and covers the 40 m with its body
// between the track edges.
#include <pathmpc/path_csv.hpp>
#include <pathmpc/pathmpc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#ifndef PATHMPC_TRACK_DIR
#error "PATHMPC_TRACK_DIR must name the folder of the track CSV files"
#endif

using namespace pathmpc;

int main() {
  const PathCsvData<double> csv =
      read_path_csv_file<double>(std::string(PATHMPC_TRACK_DIR) + "/Spielberg.csv", 0.1);
  const ReferencePath<double> path(csv.xy, csv.width_right, csv.width_left, /*closed=*/true);
  std::printf("%ld waypoints, widths: %s, lap %.1f m\n", static_cast<long>(csv.xy.rows()),
              csv.has_widths ? "yes" : "no", path.length());
  ControllerSettings<double> settings;
  settings.horizon = 35;
  const VehicleParameters<double> vehicle;
  MpcController<double> mpc(vehicle, path, settings);
  const double board_s = 20.0, board_e_y = -0.1, board_width = 0.5;  // [m]
  const PathPoint<double> b = path.evaluate(board_s);
  mpc.set_obstacles({{b.x - board_e_y * std::sin(b.heading), b.y + board_e_y * std::cos(b.heading),
                      0.14, board_width, b.heading}});
  const KinematicBicycle<double> car;
  const double v = 1.0;
  const PathPoint<double> p0 = path.evaluate(0.0);
  Pose2<double> pose{p0.x, p0.y, p0.heading};
  double edge_margin = 1e9;   // [m] the body to the nearer track edge
  double e_y_at_board = 1e9;  // [m] the smallest e_y while beside the board
  double travelled = 0;
  for (int k = 0; travelled < 40.0 && k < 2000; ++k) {
    const StepResult<double>& r = mpc.step(pose, v);
    const double s = r.frenet.s, e_y = r.frenet.e_y;
    if (std::abs(s - board_s) <= 0.07) e_y_at_board = std::min(e_y_at_board, e_y);
    edge_margin = std::min({edge_margin, path.width_left(s) - (e_y + vehicle.width / 2),
                            path.width_right(s) - (vehicle.width / 2 - e_y)});
    pose = car.rk4_step(pose, r.steering, v, settings.sample_time);
    travelled += v * settings.sample_time;
  }
  // Clear of the board: the rear-axle centre beyond its left side plus half the car's width.
  const double clear = board_e_y + board_width / 2 + vehicle.width / 2;
  const bool ok = e_y_at_board >= clear && edge_margin >= 0 && mpc.result().frenet.s > 39.0;
  std::printf("track half-widths at the board: left %.3f m, right %.3f m\n",
              path.width_left(board_s), path.width_right(board_s));
  std::printf(
      "%s: e_y %.3f m beside the board (>= %.3f), body at least %.3f m inside the edges, "
      "s %.1f m\n",
      ok ? "ok" : "FAIL", e_y_at_board, clear, edge_margin, mpc.result().frenet.s);
  return ok ? 0 : 1;
}
