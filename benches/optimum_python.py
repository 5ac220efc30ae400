"""What the discretisation's optimum costs against the greedy solve, in one run.

    pip install "./python[test]"     # kinoretime, example-robot-data (Panda)
    python benches/optimum_python.py [--repeat 5] [--humanoid]

On the 20 Panda paths of `python/tests/test_retimer.py` (joint velocity and acceleration
limits) at N = 20, 100 and 1000: per path the best of `--repeat` calls of `solve()` and of
`solve(optimal=True)`, taking turns, and the range and median of their ratio over the paths
whose greedy pass met a steep top (`docs/method.md` §7). With `--humanoid`, kino4's flat demo
(exact and paper mode) and its stairs at N = 1000, P1 and P2, with and without windows: the
durations of both solves and their times, the rows shared.
"""

import argparse
import sys
from pathlib import Path as FsPath

import numpy as np

sys.path.insert(0, str(FsPath(__file__).resolve().parents[1] / "python" / "tests"))
sys.path.insert(0, str(FsPath(__file__).resolve().parent))
from jerk_python import best_of  # noqa: E402  (the benches' timing helper)


def panda(repeat):
    from test_retimer import PANDA_PATHS, panda_retimer

    for n in (20, 100, 1000):
        ratios = []
        for ss, wp, robot in PANDA_PATHS[:20]:
            retimer = panda_retimer(ss, wp, robot, n)
            greedy, optimal = np.inf, np.inf
            for _ in range(repeat):
                t, default = best_of(retimer.solve, 1)
                greedy = min(greedy, t)
                t, _ = best_of(lambda: retimer.solve(optimal=True), 1)
                optimal = min(optimal, t)
            if default.steep:
                ratios.append(optimal / greedy)
        print(
            f"Panda N = {n}: {len(ratios)} of 20 steep; optimal / greedy solve"
            f" {min(ratios):.1f}-{max(ratios):.1f}x, median {np.median(ratios):.1f}x"
        )


def humanoid(repeat):
    from kinoretime import experiment

    refs = {
        "flat": experiment.reference(experiment.HUMANOIDS["kino4"]()),
        "stairs": experiment.stairs_reference(),
    }
    print("| scene, mode | set | windows | default | optimal | solve: default, optimal |")
    print("|---|---|---|---|---|---|")
    for scene, modes in (("flat", ("exact", "paper")), ("stairs", ("exact",))):
        for mode in modes:
            for name in ("P1", "P2"):
                for windows in (True, False):
                    _, _, retimer = experiment.retime(refs[scene], name, mode, windows)
                    t_default, default = best_of(retimer.solve, repeat)
                    t_optimal, optimal = best_of(lambda: retimer.solve(optimal=True), repeat)
                    gain = optimal.duration / default.duration - 1
                    program = " (the program's)" if default.optimum else ""
                    print(
                        f"| {scene}, {mode} | {name} | {'on' if windows else 'off'}"
                        f" | {default.duration:.3f} s{program}"
                        f" | {optimal.duration:.3f} s ({100 * gain:+.2f} %)"
                        f" | {1e3 * t_default:.0f} ms, {1e3 * t_optimal:.0f} ms |"
                    )


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--humanoid", action="store_true")
    args = parser.parse_args()
    panda(args.repeat)
    if args.humanoid:
        humanoid(args.repeat)


if __name__ == "__main__":
    main()
