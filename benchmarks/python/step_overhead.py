"""Per-call overhead of MpcController.step() from Python (docs/benchmarks.md, "Python").

The time of each call measured around it in Python (time.perf_counter_ns) minus the time the
controller measured inside (StepResult.time_total_us) is what the binding adds: argument
conversion, the copy of the result into a new Python object, the call itself. Same controller,
same poses (the thesis scenario's first 300 steps, replayed), pinned with taskset for stable
numbers:

    PYTHONPATH=build/python taskset -c 1 python3 benchmarks/python/step_overhead.py
"""

import argparse
import statistics
import time

import numpy as np

import pathmpc


def percentile(values, q):
    return float(np.percentile(np.array(values), q))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20, help="replays of the pose sequence")
    parser.add_argument("--horizon", type=int, default=25)
    args = parser.parse_args()

    waypoints = np.array([[-1.0, 0.0], [5.0, 0.0], [12.0, 1.5]])
    path = pathmpc.ReferencePath(waypoints)
    settings = pathmpc.ControllerSettings(horizon=args.horizon)
    vehicle = pathmpc.VehicleParameters()
    obstacles = [pathmpc.Obstacle(x=3.0, y=0.02)]

    # The poses of one closed-loop run, recorded once.
    controller = pathmpc.MpcController(vehicle, path, settings)
    controller.set_obstacles(obstacles)
    plant = pathmpc.Plant(pathmpc.PlantSettings(vehicle=vehicle))
    plant.reset(pathmpc.Pose2(0.0, 0.1, 0.0))
    poses = []
    for _ in range(300):
        pose = plant.measured_pose
        poses.append(pose)
        plant.step(controller.step(pose, 0.5).steering, 0.5, settings.sample_time)
    as_tuples = [tuple(p) for p in poses]

    rows = {}
    for label, sequence in (("Pose2", poses), ("tuple", as_tuples)):
        outside, inside = [], []
        for _ in range(args.repeat):
            controller.reset()
            for pose in sequence:
                t0 = time.perf_counter_ns()
                r = controller.step(pose, 0.5)
                t1 = time.perf_counter_ns()
                outside.append((t1 - t0) / 1000.0)
                inside.append(r.time_total_us)
        overhead = [o - i for o, i in zip(outside, inside)]
        rows[label] = (outside, inside, overhead)

    print(f"pathmpc {pathmpc.__version__}, Np {args.horizon}, {len(poses)} steps x "
          f"{args.repeat} repetitions; microseconds")
    print(f"{'pose as':<8} {'call median':>12} {'step() median':>14} {'overhead median':>16} "
          f"{'overhead p99':>13}")
    for label, (outside, inside, overhead) in rows.items():
        print(f"{label:<8} {statistics.median(outside):>12.2f} {statistics.median(inside):>14.2f} "
              f"{statistics.median(overhead):>16.2f} {percentile(overhead, 99):>13.2f}")


if __name__ == "__main__":
    main()
