// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tools/plot.hpp
/// Writes the data and a gnuplot script for the trajectory figure of one or several runs of a
/// scenario, and runs gnuplot when it is installed.
///
/// The figure (PNG, pngcairo when gnuplot has it, else png):
///  - top: the path (dashed), the road edges, the real obstacles (filled) and the obstacles
///    inflated as the controller sees them (half the vehicle width + safety margin, dotted
///    rounded rectangles), and the driven trajectory of every run (rear-axle centre) with the
///    vehicle's body, the rectangle that the collision check measures (sim/metrics.hpp): thin
///    at about every body length of travel, thick at each obstacle's closest approach (its
///    closest_pose, between the samples where the motion has it); on a long path with
///    obstacles, a second top panel shows the region around the first obstacle;
///  - bottom: e_y (solid, left axis) and the steering command (dashed, right axis, degrees) over
///    the distance along the path s (for several runs: e_y and the steering in two panels), with
///    the inflated obstacles' path-frame boxes [s_min, s_max] x [ey_min, ey_max] as the controller
///    mapped them;
///  - with longitudinal control (the scenario's controller.longitudinal), a panel below: the
///    speed over s (and for a single run the acceleration command, right axis, and the cruise
///    speed); the canvas grows so that the panels above keep their size.
/// Files in DIR (STEM = the figure's name): STEM.gp, STEM_path.dat, STEM_obstacles.dat,
/// STEM_inflated.dat, STEM_intervals.dat, STEM_run<i>.dat, STEM_bodies<i>.dat (the regular
/// bodies), STEM_closest<i>.dat (at the closest approaches); the image is STEM.png.

#include "runner.hpp"

#include <fmt/format.h>

#include <pathmpc/detail/geometry.hpp>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace pathmpc {
namespace tools {

/// One curve of the figure.
struct PlotSeries {
  std::string label;
  const RunResult* run{nullptr};
};

namespace plot_detail {

/// A string literal for gnuplot (single quotes; a quote is doubled).
inline std::string quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

/// A word for the POSIX shell (single quotes; a quote becomes '\'').
inline std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

/// The boundary of a rectangle grown by a disc of radius r (a rounded rectangle), closed.
inline std::vector<Vector2<double>> rounded_rectangle(const Obstacle<double>& o, double r) {
  std::vector<Vector2<double>> pts;
  const double hl = o.length / 2, hw = o.width / 2;
  const double c = std::cos(o.yaw), s = std::sin(o.yaw);
  const double cx[4] = {hl, -hl, -hl, hl}, cy[4] = {hw, hw, -hw, -hw};
  const int arc = 8;
  for (int k = 0; k < 4; ++k) {
    for (int j = 0; j <= arc; ++j) {
      const double a = (k + double(j) / arc) * pi<double>() / 2;  // corner k spans a quarter
      const double lx = cx[k] + r * std::cos(a), ly = cy[k] + r * std::sin(a);
      pts.emplace_back(o.x + c * lx - s * ly, o.y + s * lx + c * ly);
    }
  }
  pts.push_back(pts.front());
  return pts;
}

/// The speed panel (longitudinal control), `height` (screen fraction) at the bottom: the speed
/// over s of each run from 0 up; for a single run also the cruise speed and the acceleration
/// command on the right axis, its range the vehicle's limits with room, so that braking at the
/// limit before the corners and the stops reads as such.
inline std::string speed_panel(const std::string& stem, std::size_t runs, const Scenario& sc,
                               double height) {
  std::string g = fmt::format("set origin 0,0\nset size 1,{:.4g}\n", height);
  g += "set xlabel 's [m]'\nset ylabel 'speed [m/s]'\n";
  g += "set yrange [0:*]\nset offsets 0, 0, graph 0.05, 0\n";  // no room below standstill
  std::string cmd = "plot ";
  for (std::size_t i = 0; i < runs; ++i)
    cmd += (i ? ", " : "") + quote(fmt::format("{}_run{}.dat", stem, i)) +
           fmt::format(" u 1:7 w l lw 2 lc {} ", i + 1) + (runs == 1 ? "t 'speed'" : "notitle");
  if (runs != 1)
    return g + "unset y2label\nunset y2tics\nset ytics mirror\nset key off\n" + cmd + "\n";
  const double a = sc.vehicle.max_accel, b = sc.vehicle.max_decel, room = 0.1 * (a + b);
  cmd += fmt::format(", {} w l dt 3 lc 'gray40' t 'cruise speed'", sc.speed_m_s);
  cmd += ", " + quote(stem + "_run0.dat") + " u 1:8 axes x1y2 w l dt 2 lc 1 t 'acceleration'";
  g += "set y2label 'acceleration command [m/s^2]'\nset ytics nomirror\nset y2tics\n";
  g += fmt::format("set y2range [{:.4g}:{:.4g}]\n", -b - room, a + room);
  g += fmt::format("set key at screen 0.995, screen {:.4g} right top\n", height - 0.02);
  return g + cmd + "\n";
}

/// Writes the body rectangle at `pose` as a closed polygon and a blank line.
inline void write_body(std::ofstream& f, const Pose2<double>& pose,
                       const VehicleParameters<double>& v) {
  const auto corners = pathmpc::detail::rectangle_corners(
      pathmpc::detail::vehicle_footprint(pose, v.length, v.width, v.rear_overhang));
  for (int k = 0; k <= 4; ++k) {
    const auto& c = corners[std::size_t(k % 4)];
    f << fmt::format("{:.6f} {:.6f}\n", c.x(), c.y());
  }
  f << "\n";
}

/// The bodies of one run: in STEM_bodies<i>.dat at the first pose and then each time the
/// rear axle has travelled about a body length (along the trace, or the rows without one), in
/// STEM_closest<i>.dat at the closest approach of each obstacle the run measured.
inline void write_bodies(const std::filesystem::path& d, const std::string& stem, std::size_t i,
                         const RunResult& run, const VehicleParameters<double>& v) {
  std::ofstream regular(d / fmt::format("{}_bodies{}.dat", stem, i));
  std::vector<Pose2<double>> poses;
  for (const auto& r : run.log.rows) poses.push_back({r.x, r.y, r.yaw});
  if (!run.log.trace.empty()) {
    poses.assign(1, poses.empty() ? Pose2<double>{} : poses.front());
    for (const auto& t : run.log.trace) poses.push_back({t.x, t.y, t.yaw});
  }
  double travelled = 0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (k > 0) travelled += std::hypot(poses[k].x - poses[k - 1].x, poses[k].y - poses[k - 1].y);
    if (k > 0 && travelled < v.length) continue;
    write_body(regular, poses[k], v);
    travelled = 0;
  }
  std::ofstream closest(d / fmt::format("{}_closest{}.dat", stem, i));
  for (const auto& o : run.metrics.obstacles)
    if (o.closest_row >= 0) write_body(closest, o.closest_pose, v);
}

}  // namespace plot_detail

/// True when a `gnuplot` executable is on PATH.
inline bool gnuplot_available() {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::string p = path;
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t colon = std::min(p.find(':', start), p.size());
    const std::string dir = p.substr(start, colon - start);
    const std::string exe = (dir.empty() ? std::string(".") : dir) + "/gnuplot";
    if (::access(exe.c_str(), X_OK) == 0) return true;
    start = colon + 1;
  }
  return false;
}

/// Writes the data files and STEM.gp into dir (which must exist). Returns the script's file name.
inline std::string write_trajectory_plot(const std::string& dir, const std::string& stem,
                                         const Scenario& sc, const std::vector<PlotSeries>& series,
                                         const std::string& title) {
  namespace fs = std::filesystem;
  using plot_detail::quote;
  const ReferencePath<double>& path = sc.reference_path;
  const fs::path d(dir);

  // Path and road edges, sampled every <= 5 cm (at most ~4000 points).
  double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
  {
    std::ofstream f(d / (stem + "_path.dat"));
    f << "# x y x_left y_left x_right y_right\n";
    const double len = path.length();
    const double s0 = path.closed() ? 0.0 : std::min(0.0, sc.start.from_pose ? 0.0 : sc.start.s_m);
    const int n = std::clamp(int(std::ceil(len / 0.05)), 50, 4000);
    for (int i = 0; i <= n; ++i) {
      const double s = s0 + (len - s0) * i / n;
      const PathPoint<double> p = path.evaluate(s);
      const double nx = -std::sin(p.heading), ny = std::cos(p.heading);
      const double wl = path.width_left(s), wr = path.width_right(s);
      f << fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f}\n", p.x, p.y, p.x + wl * nx,
                       p.y + wl * ny, p.x - wr * nx, p.y - wr * ny);
      x_lo = std::min({x_lo, p.x + wl * nx, p.x - wr * nx});
      x_hi = std::max({x_hi, p.x + wl * nx, p.x - wr * nx});
      y_lo = std::min({y_lo, p.y + wl * ny, p.y - wr * ny});
      y_hi = std::max({y_hi, p.y + wl * ny, p.y - wr * ny});
    }
  }
  // Obstacles: real rectangles and the controller's inflation.
  const RunResult* first = series.empty() ? nullptr : series.front().run;
  const std::vector<Obstacle<double>> obs = obstacles(sc);
  const double inflation =
      first ? first->inflation_m : sc.vehicle.width / 2 + sc.controller.safety_margin;
  // Detail window: around the first obstacle and those within 3 m of it.
  double ox_lo = 1e300, ox_hi = -1e300, oy_lo = 1e300, oy_hi = -1e300;
  if (!obs.empty()) {
    std::ofstream real(d / (stem + "_obstacles.dat"));
    std::ofstream infl(d / (stem + "_inflated.dat"));
    for (const Obstacle<double>& o : obs) {
      const auto corners = pathmpc::detail::rectangle_corners(
          pathmpc::detail::OrientedRectangle<double>{o.x, o.y, o.length, o.width, o.yaw});
      for (int k = 0; k <= 4; ++k) {
        const auto& c = corners[std::size_t(k % 4)];
        real << fmt::format("{:.6f} {:.6f}\n", c.x(), c.y());
      }
      real << "\n";
      const bool near_first = std::hypot(o.x - obs[0].x, o.y - obs[0].y) <= 3.0;
      for (const auto& p : plot_detail::rounded_rectangle(o, inflation)) {
        infl << fmt::format("{:.6f} {:.6f}\n", p.x(), p.y());
        if (!near_first) continue;
        ox_lo = std::min(ox_lo, p.x());
        ox_hi = std::max(ox_hi, p.x());
        oy_lo = std::min(oy_lo, p.y());
        oy_hi = std::max(oy_hi, p.y());
      }
      infl << "\n";
    }
  }
  // The inflated obstacles in the path frame as the controller sees them: boxes
  // [s_min, s_max] x [ey_min, ey_max], repeated every lap of a closed path within the run.
  bool have_boxes = false;
  if (first && !first->intervals.empty() && !first->log.rows.empty()) {
    std::ofstream f(d / (stem + "_intervals.dat"));
    double s_lo = 1e300, s_hi = -1e300;
    for (const PlotSeries& ps : series)
      for (const auto& r : ps.run->log.rows) {
        s_lo = std::min(s_lo, r.s);
        s_hi = std::max(s_hi, r.s);
      }
    const double lap = path.closed() ? path.length() : 0.0;
    for (const ObstacleInterval<double>& iv : first->intervals) {
      if (!iv.relevant) continue;
      const int k0 = lap > 0 ? int(std::floor((s_lo - iv.s_max) / lap)) : 0;
      const int k1 = lap > 0 ? int(std::ceil((s_hi - iv.s_min) / lap)) : 0;
      for (int k = k0; k <= k1; ++k) {
        const double a = iv.s_min + k * lap, b = iv.s_max + k * lap;
        if (b < s_lo || a > s_hi) continue;
        f << fmt::format(
            "{0:.6f} {2:.6f}\n{1:.6f} {2:.6f}\n{1:.6f} {3:.6f}\n{0:.6f} {3:.6f}\n"
            "{0:.6f} {2:.6f}\n\n",
            a, b, iv.ey_min, iv.ey_max);
        have_boxes = true;
      }
    }
  }
  // Runs.
  for (std::size_t i = 0; i < series.size(); ++i) {
    std::ofstream f(d / fmt::format("{}_run{}.dat", stem, i));
    f << "# s x y e_y steering_command_deg steering_actual_deg speed accel_command "
         "accel_actual\n";
    for (const auto& r : series[i].run->log.rows)
      f << fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} {:.5f} {:.5f} {:.5f} {:.5f} {:.5f}\n", r.s, r.x,
                       r.y, r.e_y, r.steering_command * 180 / pi<double>(),
                       r.steering_actual * 180 / pi<double>(), r.speed, r.accel_command,
                       r.accel_actual);
    plot_detail::write_bodies(d, stem, i, *series[i].run, sc.plant.vehicle);
  }

  // The script.
  const double ex = x_hi - x_lo, ey = y_hi - y_lo;
  const bool long_thin = std::max(ex, ey) > 4 * std::min(ex, ey);  // e.g. a straight road
  const bool detail =
      !obs.empty() && std::max(ex, ey) > 10 * std::max(ox_hi - ox_lo, oy_hi - oy_lo) + 10;
  const std::string B = quote(stem + "_intervals.dat");
  // The speed panel takes the bottom quarter of a canvas a third taller, so that the panels above
  // keep their pixels: screen_y() and screen_h() map the heights of the 900-pixel layout onto it
  // (the identity without the panel).
  const bool speed = sc.controller.longitudinal.enabled && !series.empty();
  const double below = speed ? 0.25 : 0.0;
  auto screen_y = [&](double f) { return fmt::format("{:.4g}", below + (1 - below) * f); };
  auto screen_h = [&](double f) { return fmt::format("{:.4g}", (1 - below) * f); };
  std::string g;
  g += "# pathmpc-sim trajectory figure; run: gnuplot " + stem + ".gp\n";
  g += fmt::format(
      "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {{\n"
      "  set terminal pngcairo size 1200,{0} noenhanced font ',10'\n"
      "}} else {{\n"
      "  set terminal png size 1200,{0}\n"
      "}}\n",
      speed ? 1200 : 900);
  g += "set output " + quote(stem + ".png") + "\n";
  g += "set grid\nset key outside right top\n";
  g += "set offsets graph 0.02, graph 0.02, graph 0.05, graph 0.05\n";
  g += "set lmargin at screen 0.07\nset rmargin at screen 0.79\n";  // panels aligned
  g += "set multiplot title " + quote(title) + "\n";
  const std::string P = quote(stem + "_path.dat"), O = quote(stem + "_obstacles.dat"),
                    I = quote(stem + "_inflated.dat");
  auto xy_plot = [&](bool with_titles) {
    std::string t = with_titles ? "" : " notitle";
    std::string cmd = "plot " + P + " u 1:2 w l dt 2 lc 'gray40'" +
                      (with_titles ? " t 'path'" : t) + ", '' u 3:4 w l lc 'black'" +
                      (with_titles ? " t 'road edges'" : t) + ", '' u 5:6 w l lc 'black' notitle";
    if (!obs.empty()) {
      cmd += ", " + O + " w filledcurves closed fc 'red' fs solid 0.7" +
             (with_titles ? " t 'obstacles'" : t);
      cmd += ", " + I + " w l dt 3 lc 'red'" +
             (with_titles ? fmt::format(" t 'inflated ({:.3g} m)'", inflation) : t);
    }
    for (std::size_t i = 0; i < series.size(); ++i) {
      cmd += ", " + quote(fmt::format("{}_run{}.dat", stem, i)) +
             fmt::format(" u 2:3 w l lw 2 lc {}", i + 1) +
             (with_titles ? " t " + quote(series[i].label) : t);
      const bool titled = with_titles && i == 0;
      cmd += ", " + quote(fmt::format("{}_bodies{}.dat", stem, i)) +
             fmt::format(" w l lw 0.5 lc {}", i + 1) + (titled ? " t 'body'" : " notitle");
      if (!obs.empty())
        cmd += ", " + quote(fmt::format("{}_closest{}.dat", stem, i)) +
               fmt::format(" w l lw 2.5 lc {}", i + 1) +
               (titled ? " t 'body at closest approach'" : " notitle");
    }
    return cmd + "\n";
  };
  // Top: the whole path (and a detail around the obstacles on long paths).
  const double top_w = detail ? 0.5 : 1.0;
  g += fmt::format("set origin 0,{}\nset size {},{}\n", screen_y(0.45), top_w, screen_h(0.52));
  g += "set xlabel 'x [m]'\nset ylabel 'y [m]'\n";
  if (!long_thin) g += "set size ratio -1\n";
  if (detail) g += "set key off\nset rmargin at screen 0.42\n";
  g += xy_plot(!detail);
  if (detail) {
    const double m = std::max(1.0, 0.25 * std::max(ox_hi - ox_lo, oy_hi - oy_lo));
    g += "set key outside right top\n";
    g += fmt::format("set origin 0.5,{}\nset size 0.5,{}\nset size ratio -1\n", screen_y(0.45),
                     screen_h(0.52));
    g += "set lmargin at screen 0.49\nset rmargin at screen 0.79\n";
    g += fmt::format("set xrange [{:.4f}:{:.4f}]\nset yrange [{:.4f}:{:.4f}]\n", ox_lo - m,
                     ox_hi + m, oy_lo - m, oy_hi + m);
    g += "set title 'around the first obstacle'\n";
    g += xy_plot(true);
    g += "set autoscale\nunset title\nset lmargin at screen 0.07\n";
  }
  // Bottom: e_y and steering over s; one panel with two y axes for a single run, two panels
  // (e_y, then steering) for several runs. The labels are in the top panel's key then.
  g += "set size noratio\nset autoscale xfix\nset offsets 0, 0, graph 0.05, graph 0.05\n";
  g += "set xlabel 's [m]'\nset ylabel 'e_y [m]'\n";
  const bool single = series.size() <= 1;
  std::string cmd = "plot ";
  if (have_boxes) cmd += B + " w l dt 3 lc 'red' t " + (single ? "'obstacles'" : "''") + ", ";
  if (series.empty()) cmd += "0 notitle";
  for (std::size_t i = 0; i < series.size(); ++i) {
    const std::string file = quote(fmt::format("{}_run{}.dat", stem, i));
    cmd += (i ? ", " : "") + file + fmt::format(" u 1:4 w l lw 2 lc {} ", i + 1) +
           (single ? "t 'e_y'" : "notitle");
    if (single) cmd += ", " + file + " u 1:5 axes x1y2 w l dt 2 lc 1 t 'steering'";
  }
  if (single) {
    g += fmt::format("set origin 0,{}\nset size 1,{}\n", screen_y(0), screen_h(0.45));
    g += "set y2label 'steering command [deg]'\nset ytics nomirror\nset y2tics\n";
    g += "set key at screen 0.995, screen " + screen_y(0.43) + " right top\n";
    g += cmd + "\n";
  } else {
    g += fmt::format("set origin 0,{}\nset size 1,{}\nunset xlabel\nset key off\n", screen_y(0.22),
                     screen_h(0.23));
    if (have_boxes) g += "set ylabel 'e_y [m], obstacles'\n";
    g += cmd + "\n";
    g += fmt::format("set origin 0,{}\nset size 1,{}\nset xlabel 's [m]'\n", screen_y(0),
                     screen_h(0.23));
    g += "set ylabel 'steering command [deg]'\nset key off\n";
    std::string st = "plot ";
    for (std::size_t i = 0; i < series.size(); ++i)
      st += (i ? ", " : "") + quote(fmt::format("{}_run{}.dat", stem, i)) +
            fmt::format(" u 1:5 w l lw 1.5 lc {} notitle", i + 1);
    g += st + "\n";
  }
  if (speed) g += plot_detail::speed_panel(stem, series.size(), sc, below);
  g += "unset multiplot\nset output\n";
  const std::string script = stem + ".gp";
  std::ofstream(d / script) << g;
  return script;
}

/// Runs gnuplot on dir/script (in dir). False with `error` set when it fails or the image is
/// missing afterwards.
inline bool run_gnuplot(const std::string& dir, const std::string& script, const std::string& image,
                        std::string& error) {
  namespace fs = std::filesystem;
  const std::string cmd = "cd " + plot_detail::shell_quote(dir) + " && gnuplot " +
                          plot_detail::shell_quote(script) + " 2>&1";
  std::string output;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) output += buf;
    const int rc = ::pclose(p);
    if (rc != 0) {
      error = fmt::format("gnuplot failed (status {}): {}", rc, output);
      return false;
    }
  } else {
    error = "cannot start gnuplot";
    return false;
  }
  if (!fs::exists(fs::path(dir) / image)) {
    error = "gnuplot did not write " + image + ": " + output;
    return false;
  }
  return true;
}

}  // namespace tools
}  // namespace pathmpc
