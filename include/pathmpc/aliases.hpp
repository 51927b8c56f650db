// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file aliases.hpp
/// Short names for the class templates a program names most, in double (suffix `d`) and float
/// (suffix `f`), as Eigen's `MatrixXd` and manif's `SE2d`: `MpcControllerd` is
/// `MpcController<double>`. Included by pathmpc.hpp; the templates stay the names in the
/// reference docs.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/common.hpp>
#include <pathmpc/condense.hpp>
#include <pathmpc/controller.hpp>
#include <pathmpc/controller_settings.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/qp/active_set.hpp>
#include <pathmpc/qp/problem.hpp>
#include <pathmpc/qp/result.hpp>
#include <pathmpc/qp/settings.hpp>
#include <pathmpc/step_result.hpp>

namespace pathmpc {

// common.hpp, bicycle.hpp
using Pose2d = Pose2<double>;
using Pose2f = Pose2<float>;
using VehicleParametersd = VehicleParameters<double>;
using VehicleParametersf = VehicleParameters<float>;
using KinematicBicycled = KinematicBicycle<double>;
using KinematicBicyclef = KinematicBicycle<float>;
// path.hpp, frenet.hpp
using ReferencePathd = ReferencePath<double>;
using ReferencePathf = ReferencePath<float>;
using FrenetStated = FrenetState<double>;
using FrenetStatef = FrenetState<float>;
using ProjectionSettingsd = ProjectionSettings<double>;
using ProjectionSettingsf = ProjectionSettings<float>;
using FrenetProjectord = FrenetProjector<double>;
using FrenetProjectorf = FrenetProjector<float>;
// obstacles.hpp
using Obstacled = Obstacle<double>;
using Obstaclef = Obstacle<float>;
using CorridorSettingsd = CorridorSettings<double>;
using CorridorSettingsf = CorridorSettings<float>;
using CorridorInflationd = CorridorInflation<double>;
using CorridorInflationf = CorridorInflation<float>;
// condense.hpp, qp/
using CostWeightsd = CostWeights<double>;
using CostWeightsf = CostWeights<float>;
using QpProblemd = QpProblem<double>;
using QpProblemf = QpProblem<float>;
using QpSettingsd = QpSettings<double>;
using QpSettingsf = QpSettings<float>;
using QpResultd = QpResult<double>;
using QpResultf = QpResult<float>;
using ActiveSetSolverd = ActiveSetSolver<double>;
using ActiveSetSolverf = ActiveSetSolver<float>;
// the controller: its settings, its outcome, the controller
using LongitudinalSettingsd = LongitudinalSettings<double>;
using LongitudinalSettingsf = LongitudinalSettings<float>;
using ControllerSettingsd = ControllerSettings<double>;
using ControllerSettingsf = ControllerSettings<float>;
using StepResultd = StepResult<double>;
using StepResultf = StepResult<float>;
using MpcControllerd = MpcController<double>;
using MpcControllerf = MpcController<float>;

}  // namespace pathmpc
