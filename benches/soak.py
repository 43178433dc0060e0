"""Soak test: `make soak` (`.venv/bin/python benches/soak.py [--calls N] [--threads T]`).

T threads (default 4) share one Machine and, in turn, a machine each, in two phases of N
(default 10⁷) each:

- **batch**: a fixed mixed workload of batch calls — kinematics (ik, J⁻¹, its rate, fk),
  dynamics (inverse and forward, with and without joint friction, the mass matrix), the
  coupled state derivative and simulation steps — until N evaluations in all (a batch of
  k rows counts k, a simulation of s RK4 steps counts s);
- **calls**: the same kinds of call one state at a time, each Python call counted once,
  until N calls in all (this phase measures the per-call path and the GIL hand-over).

It checks that

- no call raises,
- every repetition of a workload gives the same checksum as the first one, in every
  thread (bitwise: a digest of the result arrays' bytes),
- the resident set size stops growing: after the first tenth of each phase it grows by
  less than 8 MiB (no leak of arrays, records or errors).

Exit status 0 when all hold, 1 otherwise, with the figures printed either way. Not part of
`make test` (about a minute on two cores).
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import threading
import time
from collections.abc import Callable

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

    def run_calls(self, m: hexapod.Machine) -> tuple[str, int]:
        """The same kinds of call on 40 states one at a time: the digest and the number of
        Python calls."""
        h = hashlib.blake2b(digest_size=16)
        calls = 0
        for k in range(40):
            q, qd, qdd = self.q[k], self.qd[k], self.qdd[k]
            l = m.ik(q)
            f = m.inverse_dynamics(q, qd, qdd)
            out = [
                l,
                m.jacobian_inv(q),
                m.jacobian_inv_dot(q, qd),
                m.fk(l, guess=self.guess[k]).q,
                f,
                m.forward_dynamics(q, qd, f),
                m.state_derivative(self.x[k], self.v[k]),
            ]
            calls += 7
            if k % 4 == 0:
                out.append(m.inverse_dynamics(q, qd, qdd, friction=True))
                out.append(m.simulate(1e-3, 1e-3, self.v[k : k + 1]).q)  # one RK4 step
                calls += 2
            for a in out:
                h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest(), calls


def phase(
    name: str,
    run: Callable[[Workload, hexapod.Machine], tuple[str, int]],
    loads: list[Workload],
    shared: hexapod.Machine,
    target: int,
) -> bool:
    """Run `run` on every workload in its own thread until `target` counts in all; print
    the figures and return whether every check held."""
    reference = [run(w, shared)[0] for w in loads]
    per_rep = run(loads[0], shared)[1]
    reps = max(1, -(-target // (per_rep * len(loads))))
    failures: list[str] = []
    done = [0] * len(loads)
    lock = threading.Lock()

    def worker(k: int) -> None:
        for rep in range(reps):
            m = shared if rep % 2 == 0 else hexapod.Machine.ingersoll("SU")
            try:
                digest, calls = run(loads[k], m)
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
    threads = [threading.Thread(target=worker, args=(k,)) for k in range(len(loads))]
    for t in threads:
        t.start()
    samples: list[tuple[int, float]] = []
    while any(t.is_alive() for t in threads):
        time.sleep(0.5)
        samples.append((sum(done), _rss_mib()))
        if sys.stderr.isatty():
            print(
                f"\r{name}: {sum(done) / 1e6:6.2f} M, RSS {samples[-1][1]:.1f} MiB",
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
    unit = "evaluations" if name == "batch" else "Python calls"
    print(
        f"{name}: {total:,} {unit} in {elapsed:.1f} s on {len(loads)} threads "
        f"({reps} repetitions each), {total / elapsed / 1e6:.2f} M/s"
    )
    print(
        f"{name}: RSS {rss0:.1f} MiB at the start, {settled[0]:.1f} after a tenth of the "
        f"phase, {max(settled):.1f} at most after it: growth {growth:.2f} MiB"
    )
    print(f"{name}: checksums {'identical in every repetition' if not failures else 'differ'}")
    for f in failures:
        print(f"{name}: FAILED:", f)
    if growth >= 8.0:
        print(f"{name}: FAILED: RSS grew by {growth:.2f} MiB")
    return not failures and growth < 8.0 and total >= target


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=float, default=1e7, help="per phase (1e7)")
    parser.add_argument("--threads", type=int, default=4, help="threads (4)")
    parser.add_argument(
        "--phase", choices=("batch", "calls", "both"), default="both", help="(both)"
    )
    args = parser.parse_args()
    target = int(args.calls)
    shared = hexapod.Machine.ingersoll("SU")
    loads = [Workload(11 + k) for k in range(args.threads)]
    ok = True
    if args.phase in ("batch", "both"):
        ok &= phase("batch", Workload.run, loads, shared, target)
    if args.phase in ("calls", "both"):
        ok &= phase("calls", Workload.run_calls, loads, shared, target)
    print("soak:", "passed" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
