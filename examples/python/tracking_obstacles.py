"""Path tracking past obstacles with pathmpc from Python: a controller and a simulated plant in
closed loop (run_closed_loop), then the trajectory with the vehicle's body as the collision check
measures it, the obstacles and the steering plotted with matplotlib.

    PYTHONPATH=build/python python3 examples/python/tracking_obstacles.py [--out DIR]
"""

import argparse
import pathlib

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import pathmpc  # noqa: E402


def body_corners(pose, vehicle):
    """The body rectangle's corners (closed) at pose (x, y, yaw) of the rear-axle centre: the
    rectangle that the metrics' collision check measures."""
    x, y, yaw = pose
    front, rear, half = vehicle.length - vehicle.rear_overhang, vehicle.rear_overhang, \
        vehicle.width / 2
    local = np.array([[-rear, -half], [front, -half], [front, half], [-rear, half], [-rear, -half]])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.column_stack([x + c * local[:, 0] - s * local[:, 1],
                            y + s * local[:, 0] + c * local[:, 1]])


def regular_poses(run, spacing):
    """Poses of the motion (the rows' first pose, then the plant's internal steps) about
    `spacing` metres of rear-axle travel apart."""
    log, trace = run["log"], run["trace"]
    xs = np.concatenate([log["x"][:1], trace["x"]])
    ys = np.concatenate([log["y"][:1], trace["y"]])
    yaws = np.concatenate([log["yaw"][:1], trace["yaw"]])
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs), np.diff(ys)))])
    picked, next_at = [], 0.0
    for i, d in enumerate(travelled):
        if d >= next_at:
            picked.append((xs[i], ys[i], yaws[i]))
            next_at = d + spacing
    return picked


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
    controller.reset(plant.steering)

    run = pathmpc.run_closed_loop(controller, plant, path,
                                  pathmpc.SimulationSettings(speed=0.5,
                                                             distance=path.length - 1.5))
    log, metrics = run["log"], run["metrics"]
    print(f"{len(log['t'])} steps, {run['termination']}, collisions {metrics['collisions']}, "
          f"body clearance {metrics['min_clearance_m']:.3f} m (over the whole motion), "
          f"median step {metrics['step_time_median_us']:.1f} us")

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6))
    s = np.linspace(0, path.length, 400)
    centre = path.sample(s)
    top.plot(centre[:, 0], centre[:, 1], "k--", lw=0.8, label="path")
    for o in obstacles:
        top.add_patch(plt.Rectangle((o.x - o.length / 2, o.y - o.width / 2), o.length, o.width,
                                    color="tab:red"))
    top.plot(log["x"], log["y"], "tab:blue", label="rear axle")
    # The body about every body length, and at each obstacle's closest approach (between the
    # samples where the motion has it), where its clearance_m is measured.
    for i, pose in enumerate(regular_poses(run, vehicle.length)):
        b = body_corners(pose, vehicle)
        top.plot(b[:, 0], b[:, 1], color="tab:blue", lw=0.5, alpha=0.7,
                 label="body" if i == 0 else None)
    for i, o in enumerate(metrics["obstacles"]):
        b = body_corners(o["closest_pose"], vehicle)
        top.plot(b[:, 0], b[:, 1], color="tab:orange", lw=1.8,
                 label="body at closest approach" if i == 0 else None)
        top.annotate(f"{o['clearance_m']:.3f} m", (b[:, 0].mean(), b[:, 1].max()),
                     textcoords="offset points", xytext=(0, 4), ha="center", fontsize=7)
    top.set_aspect("equal")
    top.legend(fontsize=7)
    bottom.plot(log["t"], np.degrees(log["steering_command"]))
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("steering [deg]")
    fig.tight_layout()
    fig.savefig(out / "tracking_obstacles.png", dpi=100)
    print(f"wrote {out / 'tracking_obstacles.png'}")


if __name__ == "__main__":
    main()
