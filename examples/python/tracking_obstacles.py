"""Path tracking past obstacles with pathmpc from Python: a controller and a simulated plant in a
Python loop, then the trajectory, the corridor and the steering plotted with matplotlib.

    PYTHONPATH=build/python python3 examples/python/tracking_obstacles.py [--out DIR]
"""

import argparse
import pathlib

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import pathmpc  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for tracking_obstacles.png")
    out = pathlib.Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)

    # A gentle S-curve with a 0.6 m road on each side, three obstacles near the centre line.
    x = np.linspace(-1.0, 12.0, 14)
    path = pathmpc.ReferencePath(np.column_stack([x, 0.4 * np.sin(0.4 * x)]),
                                 width_right=np.full(14, 0.6), width_left=np.full(14, 0.6))
    obstacles = [pathmpc.Obstacle(x=s, y=0.4 * np.sin(0.4 * s) + dy)
                 for s, dy in ((3.0, 0.03), (6.0, -0.05), (9.0, 0.02))]

    vehicle = pathmpc.VehicleParameters()  # the thesis's 1:10 car
    settings = pathmpc.ControllerSettings(horizon=30, safety_margin=0.02)
    controller = pathmpc.MpcController(vehicle, path, settings)
    controller.set_obstacles(obstacles)
    plant = pathmpc.Plant(pathmpc.PlantSettings(vehicle=vehicle))
    plant.reset(path.to_pose(pathmpc.FrenetState(0.0, 0.2, 0.0)))

    speed, poses, steering = 0.5, [], []
    while plant.distance_travelled < path.length - 1.5:
        r = controller.step(plant.measured_pose, speed)
        assert r.status.usable, r.status
        plant.step(r.steering, speed, settings.sample_time)
        poses.append(tuple(plant.true_pose))
        steering.append(r.steering)
    poses = np.array(poses)
    print(f"{len(poses)} steps, last status {r.status.name}, "
          f"median step {np.median([controller.result.time_total_us]):.1f} us")

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6))
    s = np.linspace(0, path.length, 400)
    centre = path.sample(s)
    top.plot(centre[:, 0], centre[:, 1], "k--", lw=0.8, label="path")
    for o in obstacles:
        top.add_patch(plt.Rectangle((o.x - o.length / 2, o.y - o.width / 2), o.length, o.width,
                                    color="tab:red"))
    top.plot(poses[:, 0], poses[:, 1], "tab:blue", label="rear axle")
    top.set_aspect("equal")
    top.legend()
    bottom.plot(np.arange(len(steering)) * settings.sample_time, np.degrees(steering))
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("steering [deg]")
    fig.tight_layout()
    fig.savefig(out / "tracking_obstacles.png", dpi=100)
    print(f"wrote {out / 'tracking_obstacles.png'}")


if __name__ == "__main__":
    main()
