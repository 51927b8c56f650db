// Tests of the settings tables (include/pathmpc/settings_table.hpp): a rule's words and the values
// it admits, and that every settings struct's validate() applies each row of its table, naming the
// field (a NaN and -inf in every number, -1 in every count), for float and double.
#include <pathmpc/controller.hpp>
#include <pathmpc/settings_table.hpp>
#include <pathmpc/sim.hpp>

#include "test_helpers.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

using pathmpc::Rule;
using pathmpc::SettingError;

TEST_CASE("A rule admits what its words say", "[settings]") {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Rule positive = Rule::positive();
  CHECK(positive.text() == "finite and > 0");
  CHECK(positive.admits(1e-300));
  CHECK_FALSE(positive.admits(0.0));
  CHECK_FALSE(positive.admits(-0.0));
  CHECK_FALSE(positive.admits(inf));
  CHECK_FALSE(positive.admits(nan));
  CHECK_FALSE(positive.admits_infinity());

  const Rule none_at_inf = Rule().above(0).note("inf: none");
  CHECK(none_at_inf.text() == "> 0 (inf: none)");
  CHECK(none_at_inf.admits(inf));
  CHECK(none_at_inf.admits_infinity());
  CHECK_FALSE(none_at_inf.admits(-inf));
  CHECK_FALSE(none_at_inf.admits(nan));

  const Rule count = Rule::count(1, 100).from("limits::max_horizon");
  CHECK(count.text() == "in [1, 100] (limits::max_horizon)");
  CHECK(count.admits(1));
  CHECK(count.admits(100));
  CHECK_FALSE(count.admits(0));
  CHECK_FALSE(count.admits(101));

  // A bound written as a symbol; in degrees (x 180/pi) as its rounded number.
  const Rule steer = Rule().above(0).below(pathmpc_test::kPi / 2, "pi/2");
  CHECK(steer.text() == "in (0, pi/2)");
  CHECK(steer.text(180 / pathmpc_test::kPi) == "in (0, 90)");
  CHECK_FALSE(steer.admits(pathmpc_test::kPi / 2));
  CHECK(steer.admits(std::nextafter(pathmpc_test::kPi / 2, 0.0)));

  const Rule at_least = Rule().finite().at_least(1e-3).from("limits::min_sample_time");
  CHECK(at_least.text() == "finite and >= 0.001 (limits::min_sample_time)");
  CHECK(at_least.admits(1e-3));
  CHECK_FALSE(at_least.admits(std::nextafter(1e-3, 0.0)));
  CHECK(Rule::non_negative().note("0: none").text() == "finite and >= 0 (0: none)");
  CHECK(Rule().at_most(5).text() == "<= 5");
  CHECK(Rule().text() == "any");
  CHECK_FALSE(Rule().any());
}

TEST_CASE("A SettingError keeps its parts apart", "[settings]") {
  pathmpc::ControllerSettings<double> s;
  s.horizon = 0;
  try {
    s.validate();
    FAIL("no error");
  } catch (const SettingError& e) {
    CHECK(e.owner() == "ControllerSettings");
    CHECK(e.field() == "horizon");
    CHECK(e.value() == 0.0);
    CHECK(e.rule() == "in [1, 100] (limits::max_horizon)");
    CHECK(std::string(e.what()) ==
          "ControllerSettings.horizon: must be in [1, 100] (limits::max_horizon), got 0");
  }
  s.horizon = 25;
  s.qp.max_iterations = 1001;  // a rule between the controller and its QP's settings
  try {
    s.validate();
    FAIL("no error");
  } catch (const SettingError& e) {
    CHECK(e.owner() == "ControllerSettings");
    CHECK(e.field() == "qp.max_iterations");
    CHECK(e.value() == 1001.0);
  }
}

namespace settings_table_test {

/// The owner and field of the SettingError that t.validate() throws ("" when it throws none).
template <typename T>
std::string refusal(const T& t) {
  try {
    t.validate();
  } catch (const SettingError& e) {
    return e.owner() + "." + e.field();
  }
  return "";
}

/// For every row of T's table (and, through them, its nested structs'): a number set to NaN and
/// to -inf, a count set to -1, each on the defaults, is refused naming that row's field.
template <typename T>
void check_every_row(const T& defaults) {
  CHECK(refusal(defaults).empty());
  const auto table = T::settings_table();
  table.for_each([&](const auto& row) {
    using M = typename std::decay_t<decltype(row)>::Member;
    const std::string name = std::string(table.owner) + "." + row.name;
    INFO(name);
    if constexpr (pathmpc::has_settings_table<M>::value) {
      check_every_row(defaults.*(row.member));
    } else if constexpr (std::is_floating_point_v<M>) {
      T t = defaults;
      t.*(row.member) = std::numeric_limits<M>::quiet_NaN();
      CHECK(refusal(t) == name);
      t.*(row.member) = -std::numeric_limits<M>::infinity();
      CHECK(refusal(t) == name);
    } else if constexpr (std::is_integral_v<M> && std::is_signed_v<M>) {
      T t = defaults;
      t.*(row.member) = M(-1);
      CHECK(refusal(t) == name);
    }
  });
}

}  // namespace settings_table_test

TEMPLATE_TEST_CASE("validate() applies every row of the settings tables, naming the field",
                   "[settings]", float, double) {
  using settings_table_test::check_every_row;
  check_every_row(pathmpc::VehicleParameters<TestType>{});
  check_every_row(pathmpc::ControllerSettings<TestType>{});  // and the structs it nests
  check_every_row(pathmpc::sim::PlantSettings<TestType>{});
  pathmpc::sim::SimulationSettings<TestType> sim;
  check_every_row(sim);
  sim.road_left = TestType(-1);  // an optional's value when set
  CHECK(settings_table_test::refusal(sim) == "SimulationSettings.road_left");
}
