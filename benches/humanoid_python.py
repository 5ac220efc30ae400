"""Humanoid rows and verification, the Python calls, against Pinocchio's C++ RNEA on the same
robot in one run (issue 20's figures).

    pip install pin cmeel-eigen cmeel-urdfdom-headers example-robot-data; g++
    python benches/humanoid_python.py [--robot g1|talos|kino4] [--rounds 5]

The demo's stepping reference on N = 1000 grid points (and the support switches), P2's
contacts (μ = 0.8, f_min = 10 N per sole corner) and torque limits, one thread:

- exact mode with the segment middles (the default) and paper mode (its three samples):
  `Retimer.contact_stability`'s own seconds, per grid point, in RNEA-times;
- one exact verification of a state: `Retimed.verify_contacts` of P2's exact retiming through
  the switches at 50 Hz (the margin LP at every sample and grid point, the torque-ratio LP at
  every sample and where a grid point's may be the worst), its wall time per state, in
  RNEA-times.

Pinocchio's RNEA (free-flyer base) is timed by `benches/pinocchio/rnea.cpp` built against the
pip wheel (`build.sh`, -O3 -march=native); the programs take turns in each round and the
ratios are taken within a round (this machine's speed swings from minute to minute). Prints
the median over the rounds.
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import kinoretime as kr  # noqa: E402
import numpy as np  # noqa: E402
from kinoretime import experiment  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent


def rnea_ns(program: pathlib.Path, urdf: str) -> float:
    line = subprocess.run(
        [str(program), f"robot=free:{urdf}"], check=True, capture_output=True, text=True
    ).stdout.split()
    return float(line[1])


def rows_seconds(ref, params, mode: str) -> float:
    retimer = kr.Retimer(ref.path, ref.grid(1000))
    schedule = ref.schedule(params["mu"], params["f_min"])
    tau = ref.robot.effort_limit * params["torque"]
    return retimer.contact_stability(ref.robot, schedule, tau, mode=mode, threads=1).seconds


def verification(ref, params, result) -> tuple[float, int]:
    """Seconds of one `verify_contacts` at 50 Hz and the states it checked."""
    schedule = ref.schedule(params["mu"], params["f_min"])
    tau = ref.robot.effort_limit * params["torque"]
    started = time.perf_counter()
    report = result.verify_contacts(ref.robot, schedule, tau, dt=0.02, threads=1)
    seconds = time.perf_counter() - started
    # Every interior grid point is checked twice, with the s̈ of either adjacent segment.
    return seconds, report.samples


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--robot", choices=sorted(experiment.HUMANOIDS), default="g1")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    out = pathlib.Path(tempfile.mkdtemp())
    print("building Pinocchio's RNEA timing program (about a minute)...", flush=True)
    subprocess.run(
        ["bash", str(HERE / "pinocchio/build.sh"), str(HERE / "pinocchio/rnea.cpp"), str(out)],
        check=True,
    )
    program = out / "rnea-native"
    humanoid = experiment.HUMANOIDS[args.robot]()
    ref = experiment.reference(humanoid)
    params = experiment.PARAMETER_SETS["P2"]
    _, (result, _), _ = experiment.retime(ref, "P2", "exact", windows=False)
    points = len(ref.grid(1000))
    rounds = []
    for _ in range(args.rounds):
        rnea = rnea_ns(program, humanoid.urdf) * 1e-9
        exact = rows_seconds(ref, params, "exact")
        paper = rows_seconds(ref, params, "paper")
        verify, states = verification(ref, params, result)
        rounds.append(
            (
                rnea * 1e9,
                exact / points / rnea,
                paper / points / rnea,
                verify / states / rnea,
                exact,
                paper,
                verify / states,
            )
        )
    m = np.median(np.array(rounds), axis=0)
    print(
        f"{args.robot}: {points} grid points, one thread, median of {args.rounds} rounds;"
        f" Pinocchio's C++ RNEA {m[0]:.0f} ns"
    )
    print(f"  exact rows (segment middles): {m[4]:.3f} s, {m[1]:.0f} RNEA-times per grid point")
    print(f"  paper rows (three samples):   {m[5]:.3f} s, {m[2]:.0f} RNEA-times per grid point")
    print(
        f"  exact verification:           {m[6] * 1e6:.1f} µs, {m[3]:.1f} RNEA-times per state"
        " (a whole verify_contacts)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
