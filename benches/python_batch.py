"""Per-state cost of kinoretime's batched dynamics against a Pinocchio Python loop.

    python benches/python_batch.py            # TALOS (free-flyer) and Panda, 1000 states

Prints µs per state for: kinoretime's one batched call (GIL released, split over the cores),
kinoretime called in a Python loop, and pin.rnea / pin.crba in a Python loop; and the ratios
(< 1: kinoretime faster). Needs pin and example-robot-data.
"""

import os
import sys
import time

# OpenBLAS's worker threads spin after numpy starts them and take a core from the timed
# thread on a small machine; none of the timed calls needs a parallel BLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(
    0, str(__import__("pathlib").Path(__file__).resolve().parents[1] / "python" / "tests")
)
from conftest import Pair  # noqa: E402


def best_of(f, repeat=7):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(n=1000):
    import pinocchio as pin

    print(
        f"{'robot':6s} {'algorithm':5s} {'batch':>8s} {'our loop':>9s} {'pin loop':>9s}"
        f" {'batch/pin':>9s}  (µs per state)"
    )
    for name in ("talos", "panda"):
        pair = Pair(name)
        rng = np.random.default_rng(0)
        states = [pair.rng_state(rng) for _ in range(n)]
        Q, V, A = (np.array([s[k] for s in states]) for k in range(3))
        Qp = np.array([pair.to_pin_q(q) for q in Q])
        r, m, d = pair.robot, pair.model, pair.data
        for algo, ours_batch, ours_one, theirs in (
            (
                "rnea",
                lambda: r.rnea(Q, V, A),
                lambda i: r.rnea(Q[i], V[i], A[i]),
                lambda i: pin.rnea(m, d, Qp[i], V[i], A[i]),
            ),
            (
                "crba",
                lambda: r.mass_matrix(Q),
                lambda i: r.mass_matrix(Q[i]),
                lambda i: pin.crba(m, d, Qp[i]),
            ),
        ):
            batch = best_of(ours_batch) / n * 1e6
            loop = best_of(lambda: [ours_one(i) for i in range(n)]) / n * 1e6
            pin_loop = best_of(lambda: [theirs(i) for i in range(n)]) / n * 1e6
            print(
                f"{name:6s} {algo:5s} {batch:8.2f} {loop:9.2f} {pin_loop:9.2f}"
                f" {batch / pin_loop:9.2f}"
            )


if __name__ == "__main__":
    main()
