"""Prints the README's and docs/experiment.md's table of a `demo --out` run's results.json:

    python tools/results_table.py results/results.json [--stairs]

One row per retiming: duration, speed-up, rows and solve time, verified (at the grid points),
the worst contact-force margin and exact ZMP margin at the grid points and at every sample of
the verification (every `verify_dt`: 1 ms by default). `--stairs`: the stairs scene's columns
(no ZMP; the binding constraints instead).
"""

import argparse
import json
import sys


def rows(records: list, stairs: bool) -> list:
    out = []
    for r in records:
        if "duration" not in r:
            if "error" in r:
                why = r["error"].split(":")[0]
                out.append(f"| {r['robot']} | {r['set']} | — | — | reference {why} |" + " |" * 6)
            continue
        # The retimings alone: not the uniform controls of --simulate, nor the smooth ones.
        smooth = r.get("path_jerk") is not None or r.get("joint_jerk") is not None
        if r.get("mode") not in ("paper", "exact") or smooth:
            continue
        margins = f"{r['grid_margin']:.1e} / {r['margin']:.1e}"
        on = "on" if r["windows"] else "off"
        verified = "yes" if r["verified"] else "no"
        timing = f"{r['duration']:.2f} | {r['speedup']:.2f}x"
        if stairs:
            binds = ", ".join(f"{b['constraint']} {b['points']}" for b in r["binding"])
            out.append(
                f"| {r['set']} | {on} | {timing} | {r['solve_seconds']:.2f} | {verified} |"
                f" {margins} | {binds} |"
            )
            continue
        zmp = r.get("grid_zmp_margin")
        zmp = "—" if zmp is None else f"{zmp * 1e3:.2f} / {r['zmp_margin'] * 1e3:.2f}"
        paper = f"{r['paper_speedup']:.1f}x" if r.get("paper_speedup") else "—"
        out.append(
            f"| {r['robot']} | {r['set']} | {r['mode']} | {on} | {timing} | {paper} |"
            f" {r['solve_seconds']:.2f} | {verified} | {margins} | {zmp} |"
        )
    return out


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("results")
    parser.add_argument("--stairs", action="store_true")
    args = parser.parse_args()
    records = json.loads(open(args.results).read())
    dt = next((r["verify_dt"] for r in records if "verify_dt" in r), None)
    every = f"every {dt * 1e3:g} ms" if dt else "all samples"
    if args.stairs:
        print(
            f"| set | windows | duration (s) | speed-up | rows+solve (s) | verified |"
            f" worst margin: grid / {every} | binds (grid points of 1001) |"
        )
        print("|---|---|---|---|---|---|---|---|")
    else:
        print(
            "| robot | set | mode | windows | duration (s) | speed-up | paper | rows+solve (s) |"
            f" verified | worst margin: grid / {every} | exact ZMP margin (mm): grid / {every} |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows(records, args.stairs)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
