"""The exact contact-stability rows of the stairs scene against the flat scene's, per grid
point and per contact point in force, timed alternately in one run (issue 19's cost figure).

    python benches/stairs_rows.py [--rounds 5]

Both scenes are kino4's (`python -m kinoretime demo` and `demo --scene stairs`), P2's
settings, N = 1000 with the segment middles (the default), one thread. Prints, per scene, the
best seconds of the rows, the LPs, the mean contact points in force, the polygon vertices per
grid point, and the ratios stairs / flat of seconds per contact point and per LP.
"""

import argparse

import kinoretime as kr
import numpy as np
from kinoretime import experiment


def rows(ref, params):
    retimer = kr.Retimer(ref.path, ref.grid(1000))
    schedule = ref.schedule(params["mu"], params["f_min"])
    tau = ref.robot.effort_limit * params["torque"]
    stats = retimer.contact_stability(ref.robot, schedule, tau, mode="exact", threads=1)
    return stats, retimer.row_table()


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    params = experiment.PARAMETER_SETS["P2"]
    scenes = {
        "flat": experiment.reference(experiment.kino4()),
        "stairs": experiment.stairs_reference(),
    }
    best = {}
    for _ in range(args.rounds):
        for name, ref in scenes.items():
            stats, table = rows(ref, params)
            if stats.seconds < best.get(name, (np.inf,))[0]:
                best[name] = (stats.seconds, stats.lps, table)
    per_point, per_lp = {}, {}
    for name, ref in scenes.items():
        seconds, lps, table = best[name]
        grid = ref.grid(1000)
        points = ref.contact_points(grid)
        # Polygon edges per grid point: the contact rows that are not padding.
        polygon = np.array([label.startswith("contact stability") for label in table.labels])
        live = (np.abs(table.a[:, polygon]) + np.abs(table.b[:, polygon])) > 0
        edges = float(np.mean(live.sum(axis=1)))
        per_point[name] = seconds / len(grid) / points
        per_lp[name] = seconds / lps
        print(
            f"{name:6s} rows {seconds:.3f} s, {lps} LPs, {points:.2f} contact points,"
            f" {per_point[name] * 1e6:.1f} µs per grid point per contact point,"
            f" {per_lp[name] * 1e6:.1f} µs per LP, {edges:.1f} polygon edges per grid point"
        )
    print(
        f"stairs / flat: {per_point['stairs'] / per_point['flat']:.2f} per contact point,"
        f" {per_lp['stairs'] / per_lp['flat']:.2f} per LP"
    )


if __name__ == "__main__":
    main()
