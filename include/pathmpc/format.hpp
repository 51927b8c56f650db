// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file format.hpp
/// Optional {fmt} formatters for the library's status enums and the controller's StepResult.
/// This is the only pathmpc header that includes fmt; the core never needs it (link fmt::fmt
/// yourself when you include it).
///
///     fmt::print("{}\n", result.status);  // "optimal"
///     fmt::print("{:>12}\n", qp_status);  // string format specs apply: "   optimal"
///     fmt::print("{}\n", result);          // "u=+2.31deg du=+0.52deg optimal qp=3it ..."

#include <pathmpc/controller.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/qp/result.hpp>

#include <fmt/format.h>

namespace pathmpc {
namespace detail {

/// Formats an enum as its to_string() name, honouring string format specs (width, alignment).
template <typename Enum>
struct EnumNameFormatter : fmt::formatter<fmt::string_view> {
  template <typename FormatContext>
  auto format(Enum value, FormatContext& ctx) const -> decltype(ctx.out()) {
    return fmt::formatter<fmt::string_view>::format(fmt::string_view(to_string(value)), ctx);
  }
};

}  // namespace detail
}  // namespace pathmpc

/// The {fmt} library; pathmpc adds formatter specialisations for its types here.
namespace fmt {

/// Formats a ControllerStatus as its to_string() name; string format specs apply.
template <>
struct formatter<pathmpc::ControllerStatus>
    : pathmpc::detail::EnumNameFormatter<pathmpc::ControllerStatus> {};
/// Formats a QpStatus as its to_string() name; string format specs apply.
template <>
struct formatter<pathmpc::QpStatus> : pathmpc::detail::EnumNameFormatter<pathmpc::QpStatus> {};
/// Formats a ProjectionStatus as its to_string() name; string format specs apply.
template <>
struct formatter<pathmpc::ProjectionStatus>
    : pathmpc::detail::EnumNameFormatter<pathmpc::ProjectionStatus> {};
/// Formats a PassSide as its to_string() name; string format specs apply.
template <>
struct formatter<pathmpc::PassSide> : pathmpc::detail::EnumNameFormatter<pathmpc::PassSide> {};
/// Formats a Linearisation as its to_string() name; string format specs apply.
template <>
struct formatter<pathmpc::Linearisation>
    : pathmpc::detail::EnumNameFormatter<pathmpc::Linearisation> {};
/// Formats a Discretisation as its to_string() name; string format specs apply.
template <>
struct formatter<pathmpc::Discretisation>
    : pathmpc::detail::EnumNameFormatter<pathmpc::Discretisation> {};

/// One line per step: command and increment [deg], status, QP iterations and status, largest
/// slack, s and e_y of the measured pose, relaxed / closed stage counts when non-zero, and the
/// step's time [us]. Only the empty spec "{}".
template <typename Scalar>
struct formatter<pathmpc::StepResult<Scalar>> {
  /// Accepts only the empty spec.
  /// @throws fmt::format_error for any other spec.
  constexpr auto parse(fmt::format_parse_context& ctx) -> decltype(ctx.begin()) {
    auto it = ctx.begin();
    if (it != ctx.end() && *it != '}') throw fmt::format_error("StepResult takes no format spec");
    return it;
  }
  /// Writes the line for r to ctx.out().
  template <typename FormatContext>
  auto format(const pathmpc::StepResult<Scalar>& r, FormatContext& ctx) const
      -> decltype(ctx.out()) {
    const double to_deg = 180.0 / pathmpc::pi<double>();
    auto out = fmt::format_to(
        ctx.out(), "u={:+.2f}deg du={:+.2f}deg {} qp={}it({}) slack={:.3g} s={:.3f}m e_y={:+.4f}m",
        double(r.steering) * to_deg, double(r.steering_increment) * to_deg, r.status,
        r.qp_iterations, r.qp_status, double(r.max_slack), double(r.frenet.s),
        double(r.frenet.e_y));
    if (r.relaxed_stages > 0)
      out = fmt::format_to(out, " relaxed={}@{}", r.relaxed_stages, r.first_relaxed_stage);
    if (r.closed_stages > 0) out = fmt::format_to(out, " closed={}", r.closed_stages);
    return fmt::format_to(out, " t={:.1f}us", r.time_total_us);
  }
};

}  // namespace fmt
