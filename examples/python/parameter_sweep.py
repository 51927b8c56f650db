"""A parameter sweep from Python: the thesis's obstacle scenario at several horizons and steering
rates, run in parallel threads (run_scenario releases the GIL), one line per run.

    PYTHONPATH=build/python python3 examples/python/parameter_sweep.py [--out DIR] [--scenario F]
"""

import argparse
import concurrent.futures
import csv
import itertools
import pathlib

import pathmpc

HERE = pathlib.Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for sweep.csv")
    parser.add_argument("--scenario", default=str(HERE.parent / "scenarios" /
                                                  "thesis_obstacles.json"))
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    horizons = [15, 25, 35]
    steer_steps_deg = [2, 3, 6]  # max_steer_increment: pi/90, pi/60, pi/30 per step
    runs = list(itertools.product(horizons, steer_steps_deg))

    def run(case):
        horizon, du_deg = case
        overrides = [f"controller.horizon={horizon}",
                     f"controller.max_steer_increment_deg={du_deg}"]
        return pathmpc.run_scenario(args.scenario, overrides)["summary"]

    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        summaries = list(pool.map(run, runs))

    with open(out / "sweep.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["horizon", "max_steer_increment_deg", "completed", "collisions",
                    "min_clearance_m", "max_abs_e_y_m", "solve_median_us"])
        print(f"{'Np':>3} {'du_max':>7} {'done':>5} {'coll':>4} {'clearance':>10} {'max|e_y|':>9}")
        for (horizon, du), s in zip(runs, summaries):
            row = [horizon, du, s["completed"], s["collisions"],
                   s["min_clearance_m"], s["max_abs_e_y_m"], s["solve_time_median_us"]]
            w.writerow(row)
            print(f"{horizon:>3} {row[1]:>6}° {str(s['completed']):>5} {s['collisions']:>4} "
                  f"{s['min_clearance_m']:>10} {s['max_abs_e_y_m']:>9}")
    print(f"wrote {out / 'sweep.csv'}")


if __name__ == "__main__":
    main()
