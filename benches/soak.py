"""Soak test: `make soak` (`.venv/bin/python benches/soak.py [--calls N] [--threads T]`).

T threads (default 4) share one Machine and, in turn, a machine each, and repeat a fixed
mixed workload of batch calls — kinematics (ik, J⁻¹, its rate, fk), dynamics (inverse and
forward, with and without joint friction, the mass matrix), the coupled state derivative and
simulation steps — until N evaluations in all (default 10⁷; a batch of k rows counts k, a
simulation of s RK4 steps counts s). It checks that

- no call raises,
- every repetition of the workload gives the same checksum as the first one, in every
  thread (bitwise: a digest of the result arrays' bytes),
- the resident set size stops growing: after the first tenth of the run it grows by less
  than 8 MiB (no leak of arrays, records or errors).

Exit status 0 when all hold, 1 otherwise, with the figures printed either way. Not part of
`make test` (about a minute on two cores).
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import threading
import time

import numpy as np

import hexapod
from hexapod import trajectory


def _rss_mib() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * 4096 / 2**20


class Workload:
    """One repetition of the mixed workload on fixed inputs."""

    def __init__(self, seed: int) -> None:
        rng = np.random.default_rng(seed)
        home = np.asarray(hexapod.Machine.ingersoll().home)
        n = 500
        self.q = home + rng.uniform(-1, 1, (n, 6)) * [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]
        self.qd = rng.uniform(-1, 1, (n, 6)) * 0.3
        self.qdd = rng.uniform(-1, 1, (n, 6)) * 2.0
        self.x = np.hstack([self.q, self.qd, rng.uniform(-5, 5, (n, 6))])
        self.v = rng.uniform(-20, 20, (n, 6))
        self.guess = np.tile(home, (n, 1))
        self.traj = trajectory.tilted_circle("scurve")

    def run(self, m: hexapod.Machine) -> tuple[str, int]:
        """The digest of the results and the number of evaluations."""
        h = hashlib.blake2b(digest_size=16)
        n = self.q.shape[0]
        calls = 0
        results = [
            m.ik(self.q),
            m.jacobian_inv(self.q),
            m.jacobian_inv_dot(self.q, self.qd),
            m.fk(m.ik(self.q), guess=self.guess).q,
            m.inverse_dynamics(self.q, self.qd, self.qdd),
            m.mass_matrix(self.q),
            m.state_derivative(self.x, self.v),
        ]
        calls += 8 * n  # fk took its own ik
        f = m.inverse_dynamics(self.q, self.qd, self.qdd, friction=True)
        results += [f, m.forward_dynamics(self.q, self.qd, f, friction=True)]
        results.append(m.forward_dynamics(self.q, self.qd, results[4]))
        calls += 3 * n
        results.append(m.state_derivative(self.x[:100], self.v[:100], friction=True))
        calls += 100
        r = m.simulate(0.05, 1e-3, self.traj)
        results += [r.q, r.current]
        calls += 50
        for a in results:
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest(), calls


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=float, default=1e7, help="evaluations in all (1e7)")
    parser.add_argument("--threads", type=int, default=4, help="threads (4)")
    args = parser.parse_args()
    target = int(args.calls)
    shared = hexapod.Machine.ingersoll("SU")
    seeds = [11 + k for k in range(args.threads)]
    loads = [Workload(s) for s in seeds]
    reference = [w.run(shared)[0] for w in loads]
    per_rep = loads[0].run(shared)[1]
    reps = max(1, -(-target // (per_rep * args.threads)))
    failures: list[str] = []
    done = [0] * args.threads
    lock = threading.Lock()

    def worker(k: int) -> None:
        for rep in range(reps):
            m = shared if rep % 2 == 0 else hexapod.Machine.ingersoll("SU")
            try:
                digest, calls = loads[k].run(m)
            except Exception as e:
                with lock:
                    failures.append(f"thread {k} repetition {rep}: {type(e).__name__}: {e}")
                return
            if digest != reference[k]:
                with lock:
                    failures.append(
                        f"thread {k} repetition {rep}: checksum {digest} != {reference[k]}"
                    )
                return
            done[k] += calls

    start = time.perf_counter()
    rss0 = _rss_mib()
    threads = [threading.Thread(target=worker, args=(k,)) for k in range(args.threads)]
    for t in threads:
        t.start()
    samples: list[tuple[int, float]] = []
    while any(t.is_alive() for t in threads):
        time.sleep(0.5)
        samples.append((sum(done), _rss_mib()))
        if sys.stderr.isatty():
            print(
                f"\r{sum(done) / 1e6:6.2f} M evaluations, RSS {samples[-1][1]:.1f} MiB",
                end="",
                file=sys.stderr,
            )
    for t in threads:
        t.join()
    if sys.stderr.isatty():
        print(file=sys.stderr)
    elapsed = time.perf_counter() - start
    total = sum(done)
    settled = [rss for n, rss in samples if n >= total / 10] or [_rss_mib()]
    growth = max(settled) - settled[0]
    print(
        f"{total:,} evaluations in {elapsed:.1f} s on {args.threads} threads "
        f"({reps} repetitions each), {total / elapsed / 1e6:.2f} M/s"
    )
    print(
        f"RSS {rss0:.1f} MiB at the start, {settled[0]:.1f} after a tenth of the run, "
        f"{max(settled):.1f} at most after it: growth {growth:.2f} MiB"
    )
    print(f"checksums: {'identical in every repetition' if not failures else 'see below'}")
    ok = not failures and growth < 8.0 and total >= target
    for f in failures:
        print("FAILED:", f)
    if growth >= 8.0:
        print(f"FAILED: RSS grew by {growth:.2f} MiB")
    print("soak:", "passed" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
