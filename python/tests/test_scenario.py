"""A scenario run through Python equals pathmpc-sim on the same file: summary and log, bit for
bit, except the wall-clock timings (which differ between any two runs)."""

import csv
import json
import subprocess

import numpy as np
import pytest

import pathmpc

TIMING_COLUMNS = {"solve_time_us", "step_time_us"}
TIMING_KEYS = {"solve_time_median_us", "solve_time_p99_us", "solve_time_max_us",
               "step_time_median_us", "step_time_p99_us", "step_time_max_us", "wall_time_s"}


def run_sim(sim_exe, scenario, out_dir, overrides=()):
    args = [str(sim_exe), str(scenario), "--quiet", "--no-plot", "--out", str(out_dir)]
    for o in overrides:
        args += ["--set", o]
    done = subprocess.run(args, capture_output=True, text=True)
    assert done.returncode in (0, 1), done.stderr
    with open(out_dir / "summary.json") as f:
        summary = json.load(f)
    with open(out_dir / "log.csv") as f:
        rows = list(csv.DictReader(f))
    return done.returncode, summary, rows


def without_timings(summary):
    return {k: v for k, v in summary.items() if k not in TIMING_KEYS}


def csv_without_timings(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    keep = [i for i, name in enumerate(rows[0]) if name not in TIMING_COLUMNS]
    return [[row[i] for i in keep] for row in rows]


CASES = [
    ("thesis_obstacles.json", []),
    ("thesis_linearisation_moving.json", ["controller.discretisation=exact"]),
    ("longitudinal_blocked_road.json", []),
    ("thesis_obstacles.json", ["vehicle.steer_time_constant_s=0.1",
                               "plant.noise_lateral_m=0.005", "controller.delay_steps=1",
                               "plant.delay_steps=1"]),
    # A renamed key of the previous release (with a warning on pathmpc-sim's stderr).
    ("thesis_obstacles.json", ["controller.max_steer_step_rad=0.03490658503988659"]),
]


@pytest.mark.parametrize("name,overrides", CASES)
def test_run_scenario_equals_pathmpc_sim(name, overrides, scenarios, sim_exe, tmp_path):
    rc, summary, rows = run_sim(sim_exe, scenarios / name, tmp_path / "sim", overrides)
    result = pathmpc.run_scenario(str(scenarios / name), overrides, out_dir=str(tmp_path / "py"))

    assert result["exit_code"] == rc
    assert without_timings(result["summary"]) == without_timings(summary)
    log = result["log"]
    assert len(rows) == summary["steps"] == len(log["t"])
    for column in rows[0]:
        if column in TIMING_COLUMNS:
            continue
        expected = [r[column] for r in rows]
        if column in ("status", "motion"):
            assert list(log[column]) == expected, column
        else:
            # log.csv has max_digits10 digits: parsing gives back the exact double.
            np.testing.assert_array_equal(log[column], np.array(expected, dtype=float),
                                          err_msg=column)
    # The files the binding writes are pathmpc-sim's.
    assert csv_without_timings(tmp_path / "py" / "log.csv") == \
        csv_without_timings(tmp_path / "sim" / "log.csv")
    with open(tmp_path / "py" / "summary.json") as f:
        assert without_timings(json.load(f)) == without_timings(summary)


def test_scenario_object_edits_take_effect(scenarios, sim_exe, tmp_path):
    """Editing a loaded Scenario is the same as pathmpc-sim --set on the key."""
    _, summary, _ = run_sim(sim_exe, scenarios / "thesis_track_0.4.json", tmp_path,
                            ["controller.horizon=15"])
    sc = pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json"))
    assert sc.controller.horizon != 15
    sc.controller.horizon = 15
    result = pathmpc.run_scenario(sc)
    assert without_timings(result["summary"]) == without_timings(summary)


def test_bad_scenarios_raise_scenario_error_naming_the_key(scenarios, source_dir, tmp_path):
    with pytest.raises(pathmpc.ScenarioError) as e:
        pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json"), ["controller.horizon=0"])
    assert e.value.key == "controller.horizon"
    assert "must be in [1, 100] (limits::max_horizon), got 0" in str(e.value)
    assert isinstance(e.value, ValueError)
    with pytest.raises(pathmpc.ScenarioError) as e:
        pathmpc.run_scenario(str(source_dir / "tools" / "test_data" / "unknown_key.json"))
    assert e.value.key == "controller.horizn"
    with pytest.raises(pathmpc.ScenarioError, match="cannot open scenario file"):
        pathmpc.load_scenario(str(tmp_path / "missing.json"))
    with pytest.raises(pathmpc.ScenarioError):
        pathmpc.parse_scenario('{"speed_m_s": 1e400}')
    with pytest.raises(ValueError, match="overrides apply to a scenario file"):
        pathmpc.run_scenario(pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json")),
                             ["controller.horizon=3"])


def test_renamed_keys_are_read_with_a_warning(scenarios):
    """A key of the previous release reads as its new key for one release, and says so."""
    old = pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json"),
                                ["controller.max_steer_step_rad=0.03490658503988659",
                                 "simulation.noise.seed=4"])
    new = pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json"),
                                ["controller.max_steer_increment_deg=2", "plant.seed=4"])
    assert old.to_json() == new.to_json()
    assert old.controller.max_steer_increment == 0.03490658503988659  # pi/90 exactly
    assert [w["key"] for w in old.warnings] == ["controller.max_steer_step_rad",
                                                "simulation.noise.seed"]
    assert old.warnings[0]["new_key"] == "controller.max_steer_increment_deg"
    assert "deprecated" in old.warnings[1]["message"]
    assert new.warnings == []
