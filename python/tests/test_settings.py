"""Settings are validated on construction and on assignment, by the C++ library's own checks:
a bad value raises ValueError naming the struct and the field, and leaves the object unchanged."""

import copy
import math

import pytest

import pathmpc

SETTINGS_CLASSES = [
    pathmpc.VehicleParameters, pathmpc.CostWeights, pathmpc.ProjectionSettings,
    pathmpc.CorridorSettings, pathmpc.QpSettings, pathmpc.LongitudinalSettings,
    pathmpc.DisturbanceSettings, pathmpc.ControllerSettings, pathmpc.Obstacle, pathmpc.PlantSettings,
    pathmpc.SimulationSettings, pathmpc.GeneratorSettings, pathmpc.BatchSettings,
]


def scalar_fields(obj):
    return {k: v for k, v in obj.to_dict().items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)}


@pytest.mark.parametrize("cls", SETTINGS_CLASSES, ids=lambda c: c.__name__)
def test_every_number_field_rejects_nan_and_names_itself(cls):
    obj = cls()
    before = obj.to_dict()
    fields = scalar_fields(obj)
    assert fields or cls is pathmpc.BatchSettings
    for name, value in fields.items():
        bad = float("nan") if isinstance(value, float) else -(10 ** 6)
        with pytest.raises((ValueError, TypeError)) as e:
            setattr(obj, name, bad)
        message = str(e.value)
        assert cls.__name__ in message and name in message, (name, message)
        assert obj.to_dict() == before, name
        with pytest.raises((ValueError, TypeError)):
            cls(**{name: bad})


def test_messages_are_the_libraries():
    s = pathmpc.ControllerSettings()
    with pytest.raises(ValueError, match=r"^ControllerSettings\.horizon: must be in \[1, 100\] "
                                         r"\(limits::max_horizon\), got 0$"):
        s.horizon = 0
    with pytest.raises(ValueError, match=r"^CostWeights\.steer_rate: must be finite and > 0"):
        s.weights.steer_rate = 0.0
    with pytest.raises(ValueError, match=r"^VehicleParameters\.max_steer: must be in \(0, pi/2\)"):
        pathmpc.VehicleParameters(max_steer=2.0)
    with pytest.raises(ValueError, match=r"^GeneratorSettings\.speed_m_s: must satisfy"):
        pathmpc.GeneratorSettings(speed_m_s=(0.5, 0.1))
    with pytest.raises(ValueError, match=r"^BatchSettings\.jobs: must be in \[1, 256\]"):
        pathmpc.BatchSettings(jobs=0)
    with pytest.raises(TypeError, match="unknown field 'horizn'"):
        pathmpc.ControllerSettings(horizn=3)
    with pytest.raises(TypeError, match=r"ControllerSettings\.horizon: cannot take 'ten'"):
        s.horizon = "ten"
    with pytest.raises(TypeError, match=r"ControllerSettings\.horizon: expected an integer"):
        s.horizon = True
    g = pathmpc.GeneratorSettings()
    with pytest.raises(AttributeError):
        g.speed_m_s.max = -5.0  # a Range is set as a whole, and validated
    g.speed_m_s = (0.2, 0.4)
    assert (g.speed_m_s.min, g.speed_m_s.max) == (0.2, 0.4)


def test_docstrings_are_the_settings_tables():
    """Each field's docstring is its row of the C++ settings table: unit, rule, meaning."""
    doc = pathmpc.ControllerSettings.horizon.__doc__
    assert doc.startswith("[stages] in [1, 100] (limits::max_horizon): Np"), doc
    assert pathmpc.VehicleParameters.wheelbase.__doc__.startswith("[m] finite and > 0: l, ")
    assert pathmpc.VehicleParameters.max_steer.__doc__.startswith("[rad] in (0, pi/2): ")
    assert pathmpc.ControllerSettings.max_steer_increment.__doc__.startswith(
        "[rad] finite and > 0: du_max")
    assert "limits::max_delay_steps" in pathmpc.PlantSettings.delay_steps.__doc__
    assert pathmpc.VehicleParameters.accel_time_constant.__doc__.startswith(
        "[s] in [0, 10] (limits::max_accel_time_constant; 0: none): tau_a")
    with pytest.raises(ValueError, match=r"VehicleParameters\.accel_time_constant"):
        pathmpc.VehicleParameters(accel_time_constant=-0.1)
    # The plant's acceleration lag is its vehicle's, as the steering lag is.
    assert "accel_time_constant" not in pathmpc.PlantSettings().to_dict()
    assert pathmpc.PlantSettings(vehicle={"accel_time_constant": 0.2}).vehicle.accel_time_constant \
        == 0.2
    assert pathmpc.LongitudinalSettings.enabled.__doc__ == "decide the acceleration too"
    # The fields are the table's, in its order; every settings struct has its rows documented.
    assert list(pathmpc.LongitudinalSettings().to_dict()) == [
        "enabled", "cruise_speed", "stage_length", "max_accel_increment", "standstill_speed",
        "lateral_headroom", "friction_limit", "friction_margin"]
    for cls in SETTINGS_CLASSES[:8] + [pathmpc.PlantSettings, pathmpc.SimulationSettings]:
        for name in cls().to_dict():
            assert getattr(cls, name).__doc__, (cls.__name__, name)


def test_nested_settings_are_references_and_accept_dicts():
    s = pathmpc.ControllerSettings()
    s.weights.e_y = 2.5
    s.corridor.road_left = 0.7
    s.longitudinal.enabled = True
    assert (s.weights.e_y, s.corridor.road_left, s.longitudinal.enabled) == (2.5, 0.7, True)
    s.qp = {"max_iterations": 50}
    assert s.qp.max_iterations == 50
    t = pathmpc.ControllerSettings(weights={"e_y": 3.0}, linearisation=pathmpc.Linearisation.moving)
    assert t.weights.e_y == 3.0 and t.weights.e_psi == pathmpc.CostWeights().e_psi
    assert t.linearisation == pathmpc.Linearisation.moving
    with pytest.raises(ValueError, match=r"CostWeights\.e_y"):
        pathmpc.ControllerSettings(weights={"e_y": -1.0})
    plant = pathmpc.PlantSettings(vehicle={"wheelbase": 0.35})
    assert plant.vehicle.wheelbase == 0.35


def test_fields_valid_only_together_can_be_set_together():
    # prox_eps_min <= prox_eps: lowering prox_eps below the default prox_eps_min one field at a
    # time fails, both at once in the constructor works.
    with pytest.raises(ValueError, match="prox_eps_min"):
        q = pathmpc.QpSettings()
        q.prox_eps = 1e-12
    q = pathmpc.QpSettings(prox_eps=1e-12, prox_eps_min=1e-13)
    assert (q.prox_eps, q.prox_eps_min) == (1e-12, 1e-13)


def test_copies_are_independent_and_compare_by_value():
    s = pathmpc.ControllerSettings(horizon=30)
    for t in (s.copy(), copy.copy(s), copy.deepcopy(s)):
        assert t == s
        t.weights.e_y = 9.0
        assert t != s and s.weights.e_y != 9.0
    d = s.to_dict()
    assert d["horizon"] == 30 and isinstance(d["weights"], dict)
    assert pathmpc.ControllerSettings(**{k: v for k, v in d.items()}) == s
    assert "horizon=30" in repr(s)


def test_optional_fields():
    ss = pathmpc.SimulationSettings()
    assert ss.road_left is None
    ss.road_left = 0.5
    assert ss.road_left == 0.5
    ss.road_left = None
    assert ss.road_left is None
    with pytest.raises(ValueError, match=r"SimulationSettings\.road_left"):
        ss.road_left = -1.0


def test_obstacle_and_pose():
    o = pathmpc.Obstacle.circle(1.0, 2.0, 0.5)
    assert (o.x, o.y, o.length, o.width, o.yaw) == (1.0, 2.0, 1.0, 1.0, 0.0)
    p = pathmpc.Pose2(1.0, 2.0, 0.5)
    assert tuple(p) == (1.0, 2.0, 0.5)
    assert math.isinf(pathmpc.VehicleParameters().max_lat_accel)
