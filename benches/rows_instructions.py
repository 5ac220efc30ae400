"""Instructions of the exact contact rows, counted by valgrind's callgrind: a figure that does
not swing with this machine's speed, for comparing builds and scenes.

    python benches/rows_instructions.py [--scenes flat,stairs,g1]   # needs valgrind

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
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

SCENES = ("flat", "stairs", "g1")


def child(scene: str, same_spacing: bool) -> None:
    import kinoretime as kr
    from kinoretime import experiment

    if scene == "stairs":
        ref = experiment.stairs_reference()
    else:
        ref = experiment.reference(experiment.HUMANOIDS["g1" if scene == "g1" else "kino4"]())
    n = 1000
    if same_spacing:
        flat = experiment.reference(experiment.HUMANOIDS["kino4"]())
        n = round(1000 * ref.duration / flat.duration)
    params = experiment.PARAMETER_SETS["P2"]
    grid = ref.grid(n)
    schedule = ref.schedule(params["mu"], params["f_min"])
    tau = ref.robot.effort_limit * params["torque"]
    retimer = kr.Retimer(ref.path, grid)
    retimer.contact_stability(ref.robot, schedule, tau, mode="exact", threads=1)
    print(len(grid), ref.contact_points(grid))


def count(scene: str, same_spacing: bool) -> tuple[int, int, float]:
    """(instructions of the row threads, grid points, mean contact points in force)."""
    out = tempfile.mktemp(prefix="callgrind.")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    run = subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable]
        + [__file__, "--child", scene]
        + (["--same-spacing"] if same_spacing else []),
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


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", default="flat,stairs")
    parser.add_argument("--same-spacing", action="store_true")
    parser.add_argument("--child", choices=SCENES)
    args = parser.parse_args()
    if args.child:
        child(args.child, args.same_spacing)
        return 0
    if shutil.which("valgrind") is None:
        print("valgrind is needed (apt install valgrind)", file=sys.stderr)
        return 1
    per_point = {}
    for scene in args.scenes.split(","):
        instructions, points, contacts = count(scene, args.same_spacing)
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
