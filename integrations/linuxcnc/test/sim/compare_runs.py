#!/usr/bin/python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""compare_runs.py GENHEXKINS.log HEXAKINS.log: the joint commands of two runs of the sim
config, servo cycle by servo cycle, equal to 1e-9 in. Exit status 1 otherwise.

Each log holds every servo cycle from LinuxCNC's start. Where the machine stands still
(before homing, after it, at each exact stop, and while the task synchronises for G43.1 and
G49) the number of cycles depends on when the task, a user-space program, gets round to the
next command, and differs between runs. So the cycles compared are the moving ones: those
whose commands differ from the previous moving cycle's by more than MOVED (1e-7 in: above
the rounding by which the two modules' FK-then-IK of the homed joints differ, far below one
cycle's motion). Both runs must have the same number of them, and each equal to 1e-9 in."""

import sys

TOL = 1e-9
MOVED = 1e-7


def read(path: str) -> list[list[float]]:
    rows: list[list[float]] = []
    last = None
    with open(path) as f:
        for line in f:
            if line.startswith("# overruns"):
                if int(line.split()[2]) != 0:
                    sys.exit(f"compare_runs.py: {path}: the sampler overran: cycles were lost")
                continue
            n, *values = line.split()
            if last is not None and int(n) != last + 1:
                sys.exit(f"compare_runs.py: {path}: sample {last + 1} missing")
            last = int(n)
            rows.append([float(v) for v in values])
    return rows


def dist(a: list[float], b: list[float]) -> float:
    return max(abs(x - y) for x, y in zip(a, b, strict=True))


def moving(rows: list[list[float]]) -> list[list[float]]:
    kept: list[list[float]] = []
    for r in rows:
        if not kept or dist(r, kept[-1]) > MOVED:
            kept.append(r)
    return kept


def main() -> int:
    a_path, b_path = sys.argv[1], sys.argv[2]
    a_all, b_all = read(a_path), read(b_path)
    a, b = moving(a_all), moving(b_all)
    worst, where = 0.0, 0
    for i, (x, y) in enumerate(zip(a, b, strict=False)):
        if dist(x, y) > worst:
            worst, where = dist(x, y), i
    home = next((r for r in a if any(v != 0.0 for v in r)), a[0])
    reach = max(dist(r, home) for r in a if any(v != 0.0 for v in r))
    print(
        f"compare_runs.py: {len(a_all)} and {len(b_all)} servo cycles logged, {len(a)} and "
        f"{len(b)} moving; the struts move up to {reach:.4f} in from home; max "
        f"|genhexkins - hexakins| joint command = {worst:.3g} in (moving cycle {where}; "
        f"limit {TOL:g})"
    )
    if len(a) != len(b):
        print("compare_runs.py: FAILED: the runs have different numbers of moving cycles")
        return 1
    if len(a) < 1000 or reach < 1.0:
        print("compare_runs.py: FAILED: the program barely moved the machine")
        return 1
    if not worst <= TOL:
        print("compare_runs.py: FAILED")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
