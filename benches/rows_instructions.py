"""Instructions of the exact contact rows, counted by valgrind's callgrind: a figure that does
not swing with this machine's speed, for comparing builds and scenes.

    python benches/rows_instructions.py [--scenes flat,stairs,g1] [--same-spacing] [--classes]

Per scene (kino4's flat demo and stairs, and G1's flat demo, which needs example-robot-data):
P2's contacts and torque limits, N = 1000 with the segment middles (the default), one thread;
one `Retimer.contact_stability(mode="exact")` call, run under callgrind in a child process.
Counts the instructions of the row threads (everything under the threads' start, which on one
thread is the rows alone) and prints them per grid point and per contact point in force, and
the stairs / flat ratio of the last (issue 19's cost figure, by instructions).

`--same-spacing` grids each scene with the flat scene's spacing at N = 1000 instead (the
stairs' path is about twice as long, so N = 1000 puts its grid points twice as far apart and
each polygon's warm start farther from the last): it separates what the grid's density costs
from what the scene's contacts cost.

`--classes` counts each class of polygon alone (with `--same-spacing` too): per scene and per
number of contact points in force, the grid points strictly inside the phases of that many
points, each phase on a path of its own through the reference's samples there (the rows of a
class, without the switches). It prints each class's instructions per grid point and per
contact point and its weight in the scene's mean (its grid points times its contact points), and
the stairs' mean priced at the flat scene's class costs where it has them: what the phase mix
alone makes of the ratio.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np

SCENES = ("flat", "stairs", "g1")


def scene_reference(scene: str):
    from kinoretime import experiment

    if scene == "stairs":
        return experiment.stairs_reference()
    return experiment.reference(experiment.HUMANOIDS["g1" if scene == "g1" else "kino4"]())


def segments(ref, same_spacing: bool) -> int:
    """1000, or with `same_spacing` as many as give `ref` the flat scene's spacing at 1000."""
    if not same_spacing:
        return 1000
    from kinoretime import experiment

    flat = experiment.reference(experiment.HUMANOIDS["kino4"]())
    return round(1000 * ref.duration / flat.duration)


def phase_runs(ref, same_spacing: bool, points: int | None = None):
    """Per phase: its contact points in force and the grid points strictly inside it (the grid
    of `segments`); only the phases of `points` contact points if given."""
    grid = ref.grid(segments(ref, same_spacing))
    runs = []
    for a, b, _ in ref.motion.phases:
        inside = grid[(grid > a) & (grid < b)]
        if len(inside) == 0:
            continue
        k = round(ref.contact_points(inside[:1]))
        if points is None or k == points:
            runs.append((k, inside))
    return runs


def child_class(scene: str, points: int, same_spacing: bool) -> None:
    import kinoretime as kr
    from kinoretime import experiment

    ref = scene_reference(scene)
    params = experiment.PARAMETER_SETS["P2"]
    schedule = ref.schedule(params["mu"], params["f_min"])
    tau = ref.robot.effort_limit * params["torque"]
    t, q = ref.motion.t, ref.motion.q
    total = 0
    for _, inside in phase_runs(ref, same_spacing, points):
        # The reference's samples inside the run, and its path's values at the run's ends.
        a, b = inside[0], inside[-1]
        within = (t > a + 1e-9) & (t < b - 1e-9)
        ts = np.r_[a, t[within], b]
        qs = np.vstack([ref.path.eval(a), q[within], ref.path.eval(b)])
        path = kr.Path.from_samples(ts, qs, robot=ref.robot)
        retimer = kr.Retimer(path, inside)
        retimer.contact_stability(ref.robot, schedule, tau, mode="exact", threads=1)
        total += len(inside)
    print(total, points)


def child(scene: str, same_spacing: bool) -> None:
    import kinoretime as kr
    from kinoretime import experiment

    ref = scene_reference(scene)
    params = experiment.PARAMETER_SETS["P2"]
    grid = ref.grid(segments(ref, same_spacing))
    schedule = ref.schedule(params["mu"], params["f_min"])
    tau = ref.robot.effort_limit * params["torque"]
    retimer = kr.Retimer(ref.path, grid)
    retimer.contact_stability(ref.robot, schedule, tau, mode="exact", threads=1)
    print(len(grid), ref.contact_points(grid))


def count(scene: str, options: list[str]) -> tuple[int, int, float]:
    """(instructions of the row threads, grid points, mean contact points in force) of the
    child run with `options`."""
    out = tempfile.mktemp(prefix="callgrind.")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    run = subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable]
        + [__file__, "--child", scene]
        + options,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    )
    points, contacts = run.stdout.split()
    report = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", out], check=True, capture_output=True, text=True
    ).stdout
    os.remove(out)
    for line in report.splitlines():
        if "Thread>::new::thread_start" in line:
            return int(re.sub(r"[^0-9]", "", line.split()[0])), int(points), float(contacts)
    raise RuntimeError("no row threads in the callgrind report")


def classes(scenes: list[str], same_spacing: bool) -> None:
    """Each class's cost alone (`--classes`), and the stairs' mean at the flat scene's."""
    cost, weight, mean = {}, {}, {}
    spacing = ["--same-spacing"] if same_spacing else []
    for scene in scenes:
        runs = phase_runs(scene_reference(scene), same_spacing)
        sizes = sorted({k for k, _ in runs})
        total = sum(k * len(inside) for k, inside in runs)
        for k in sizes:
            instructions, points, _ = count(scene, ["--class", str(k)] + spacing)
            cost[scene, k] = instructions / points / k
            weight[scene, k] = sum(k * len(inside) for j, inside in runs if j == k) / total
            print(
                f"{scene:6s} {k} contact points: {cost[scene, k] / 1e3:.1f} k per grid point per"
                f" contact point ({points} grid points, weight {weight[scene, k]:.3f})"
            )
        mean[scene] = sum(cost[scene, k] * weight[scene, k] for k in sizes)
        print(f"{scene:6s} mean {mean[scene] / 1e3:.1f} k per grid point per contact point")
    if "flat" in scenes and "stairs" in scenes:
        # Each stairs class at the flat scene's cost where it has one (four and eight points).
        mixed = sum(
            cost.get(("flat", k), cost[scene, k]) * w
            for (scene, k), w in weight.items()
            if scene == "stairs"
        )
        print(
            f"stairs / flat of the means: {mean['stairs'] / mean['flat']:.3f}; the stairs' mix at"
            f" the flat scene's class costs: {mixed / mean['flat']:.3f}"
        )


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", default="flat,stairs")
    parser.add_argument("--same-spacing", action="store_true")
    parser.add_argument("--classes", action="store_true")
    parser.add_argument("--child", choices=SCENES)
    parser.add_argument("--class", dest="points", type=int)
    args = parser.parse_args()
    if args.child and args.points is not None:
        child_class(args.child, args.points, args.same_spacing)
        return 0
    if args.child:
        child(args.child, args.same_spacing)
        return 0
    if shutil.which("valgrind") is None:
        print("valgrind is needed (apt install valgrind)", file=sys.stderr)
        return 1
    if args.classes:
        classes(args.scenes.split(","), args.same_spacing)
        return 0
    per_point = {}
    for scene in args.scenes.split(","):
        instructions, points, contacts = count(
            scene, ["--same-spacing"] if args.same_spacing else []
        )
        per_point[scene] = instructions / points / contacts
        print(
            f"{scene:6s} {instructions / 1e6:8.1f} M instructions,"
            f" {instructions / points / 1e3:.0f} k per grid point,"
            f" {per_point[scene] / 1e3:.1f} k per grid point per contact point"
            f" ({contacts:.2f} in force, {points} grid points)"
        )
    if "flat" in per_point and "stairs" in per_point:
        print(f"stairs / flat per contact point: {per_point['stairs'] / per_point['flat']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
