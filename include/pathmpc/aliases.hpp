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
using Pose2d = Pose2<double>;                          ///< Pose2<double>
using Pose2f = Pose2<float>;                           ///< Pose2<float>
using VehicleParametersd = VehicleParameters<double>;  ///< VehicleParameters<double>
using VehicleParametersf = VehicleParameters<float>;   ///< VehicleParameters<float>
using KinematicBicycled = KinematicBicycle<double>;    ///< KinematicBicycle<double>
using KinematicBicyclef = KinematicBicycle<float>;     ///< KinematicBicycle<float>
// path.hpp, frenet.hpp
using ReferencePathd = ReferencePath<double>;            ///< ReferencePath<double>
using ReferencePathf = ReferencePath<float>;             ///< ReferencePath<float>
using FrenetStated = FrenetState<double>;                ///< FrenetState<double>
using FrenetStatef = FrenetState<float>;                 ///< FrenetState<float>
using ProjectionSettingsd = ProjectionSettings<double>;  ///< ProjectionSettings<double>
using ProjectionSettingsf = ProjectionSettings<float>;   ///< ProjectionSettings<float>
using FrenetProjectord = FrenetProjector<double>;        ///< FrenetProjector<double>
using FrenetProjectorf = FrenetProjector<float>;         ///< FrenetProjector<float>
// obstacles.hpp
using Obstacled = Obstacle<double>;                    ///< Obstacle<double>
using Obstaclef = Obstacle<float>;                     ///< Obstacle<float>
using CorridorSettingsd = CorridorSettings<double>;    ///< CorridorSettings<double>
using CorridorSettingsf = CorridorSettings<float>;     ///< CorridorSettings<float>
using CorridorInflationd = CorridorInflation<double>;  ///< CorridorInflation<double>
using CorridorInflationf = CorridorInflation<float>;   ///< CorridorInflation<float>
// condense.hpp, qp/
using CostWeightsd = CostWeights<double>;          ///< CostWeights<double>
using CostWeightsf = CostWeights<float>;           ///< CostWeights<float>
using QpProblemd = QpProblem<double>;              ///< QpProblem<double>
using QpProblemf = QpProblem<float>;               ///< QpProblem<float>
using QpSettingsd = QpSettings<double>;            ///< QpSettings<double>
using QpSettingsf = QpSettings<float>;             ///< QpSettings<float>
using QpResultd = QpResult<double>;                ///< QpResult<double>
using QpResultf = QpResult<float>;                 ///< QpResult<float>
using ActiveSetSolverd = ActiveSetSolver<double>;  ///< ActiveSetSolver<double>
using ActiveSetSolverf = ActiveSetSolver<float>;   ///< ActiveSetSolver<float>
// the controller: its settings, its outcome, the controller
using LongitudinalSettingsd = LongitudinalSettings<double>;  ///< LongitudinalSettings<double>
using LongitudinalSettingsf = LongitudinalSettings<float>;   ///< LongitudinalSettings<float>
using ControllerSettingsd = ControllerSettings<double>;      ///< ControllerSettings<double>
using ControllerSettingsf = ControllerSettings<float>;       ///< ControllerSettings<float>
using Measurementd = Measurement<double>;                    ///< Measurement<double>
using Measurementf = Measurement<float>;                     ///< Measurement<float>
using StepResultd = StepResult<double>;                      ///< StepResult<double>
using StepResultf = StepResult<float>;                       ///< StepResult<float>
using MpcControllerd = MpcController<double>;                ///< MpcController<double>
using MpcControllerf = MpcController<float>;                 ///< MpcController<float>

}  // namespace pathmpc
