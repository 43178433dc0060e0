"""hexapod against Pinocchio, MuJoCo and LinuxCNC's genhexkins, from the same states in one
run (`make compare`, issue 17 part 5).

1. Pinocchio (PyPI `pin`): the same machine as a closed-loop model (free-flyer platform, six
   strut chains, 3-D loop constraints; benches/compare/pinocchio_model.py), forward dynamics
   by `constraintDynamics` against `Machine.forward_dynamics`, and the strut forces Pinocchio
   needs for an acceleration against `Machine.inverse_dynamics`; median time per call.
2. MuJoCo (PyPI `mujoco`): the same machine as a free platform and twelve strut bodies with
   equality constraints (benches/compare/mujoco_model.py); one RK4 step of MuJoCo against one
   RK4 step of hexapod's rigid-body dynamics (the classical RK4 around `forward_dynamics` with
   the forces held: hexapod's own `simulate` integrates the drives, driven by voltages), the
   pose difference, the constraint error MuJoCo's soft constraints leave, time per step.
3. genhexkins (LinuxCNC, when installed): IK and FK on its default geometry (inches) from the
   same poses, with times (benches/compare/genhexkins.py loads it with ctypes); and, when
   `make linuxcnc` has built them, integrations/linuxcnc's hexakins.so against genhexkins.so
   by that directory's own C test program (compare_kins).

Run `python benches/compare.py [--quick] [--json PATH]`. Needs `pin` and `mujoco`
(`make compare` installs them into .venv); a section whose library is missing says so and is
skipped.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import hexapod

sys.path.insert(0, str(Path(__file__).resolve().parent))

from compare import rates, struts

Row = tuple[str, str, str, str, str]

JOINT_CODES = ("SS", "US", "SU")
DT = 1e-4  # s, the step of both integrators
LONG_STEPS = 1000  # the second MuJoCo comparison: 0.1 s at DT
INCH = 0.0254


def medians_us(
    calls: dict[str, tuple[Callable[[], object], int]], repeats: int
) -> dict[str, float]:
    """For each named (function, number): the median over `repeats` of the mean time of
    `number` calls, in microseconds. The functions take turns within each repeat, so that a
    slow spell of this shared machine slows them alike and their ratios hold."""
    for fn, _ in calls.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeats):
        for name, (fn, number) in calls.items():
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            times[name].append((time.perf_counter() - t0) / number)
    return {name: statistics.median(t) * 1e6 for name, t in times.items()}


def states(m: hexapod.Machine, count: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The eq. 30 pose with fixed rates, then seeded random states near home."""
    rng = np.random.default_rng(2003)
    out = [
        (
            np.array([0.2, 0.3, -0.4, 0.1, -1.4, 0.1]),
            np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2]),
            np.array([0.5, 0.2, -0.3, 0.1, 0.4, -0.2]),
        )
    ]
    while len(out) < count:
        q = m.home + rng.uniform(-1, 1, 6) * [0.2, 0.2, 0.2, 0.2, 0.2, 0.2]
        if not bool(m.in_workspace(q)):
            continue
        out.append((q, rng.uniform(-0.3, 0.3, 6), rng.uniform(-1.0, 1.0, 6)))
    return out


def fmt(x: float, unit: str = "") -> str:
    return f"{x:.3g}{unit}"


def ratio(other: float, ours: float) -> str:
    return f"x{other / ours:.1f}" if ours > 0 else "-"


def print_table(title: str, rows: list[Row]) -> None:
    head = ("state", "figure", "hexapod", "other", "other / hexapod")
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(5)]
    print(f"\n{title}\n")
    for r in [head, tuple("-" * w for w in widths), *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())


# --- 1. Pinocchio -----------------------------------------------------------------------


def pinocchio_section(quick: bool, result: dict[str, Any]) -> None:
    try:
        import pinocchio

        from compare import pinocchio_model
    except ImportError as e:
        print(f"\n1. Pinocchio: skipped ({e}); `make compare` installs PyPI `pin`")
        result["pinocchio"] = {"skipped": str(e)}
        return
    number, repeats = (200, 5) if quick else (2000, 9)
    batch = 10_000
    rows: list[Row] = []
    out: dict[str, Any] = {"version": pinocchio.__version__}
    for code in JOINT_CODES:
        m = hexapod.Machine.ingersoll(code)
        pm = pinocchio_model.build(struts.machine_model(m))
        fd_err = fd_rel = id_err = id_rel = back_rel = 0.0
        n_states = 5 if quick else 20
        for q, qd, qdd in states(m, n_states):
            forces = m.inverse_dynamics(q, qd, qdd)
            ours = m.forward_dynamics(q, qd, forces)
            theirs = pm.forward_dynamics(q, qd, forces)
            fd_err = max(fd_err, float(np.max(np.abs(ours - theirs))))
            fd_rel = max(fd_rel, float(np.max(np.abs(ours - theirs)) / np.max(np.abs(ours))))
            back_rel = max(back_rel, float(np.max(np.abs(theirs - qdd)) / np.max(np.abs(qdd))))
            f_pin = pm.inverse_dynamics(q, qd, qdd)
            id_err = max(id_err, float(np.max(np.abs(f_pin - forces))))
            id_rel = max(id_rel, float(np.max(np.abs(f_pin - forces)) / np.max(np.abs(forces))))
        q, qd, qdd = states(m, 1)[0]
        forces = m.inverse_dynamics(q, qd, qdd)
        qp, vp = pm.state(q, qd)
        tau = pm.tau(forces)
        qs, qds, fs = np.tile(q, (batch, 1)), np.tile(qd, (batch, 1)), np.tile(forces, (batch, 1))
        t = medians_us(
            {
                "pin": (lambda: pm.forward(qp, vp, tau), number),  # noqa: B023
                "fd": (lambda: m.forward_dynamics(q, qd, forces), number),  # noqa: B023
                "id": (lambda: m.inverse_dynamics(q, qd, qdd), number),  # noqa: B023
                "fd_batch": (lambda: m.forward_dynamics(qs, qds, fs), 1),  # noqa: B023
            },
            repeats,
        )
        t_pin, t_fd, t_id, t_fd_batch = t["pin"], t["fd"], t["id"], t["fd_batch"] / batch
        many, one = f"{code}, {n_states} states", f"{code}, eq. 30"
        rows += [
            (many, "FD max |Δq̈| (m/s², rad/s²)", "", fmt(fd_err), ""),
            (many, "FD max |Δq̈| / max |q̈|", "", fmt(fd_rel), ""),
            (many, "ID: Pinocchio FD of our F(q̈), max |Δq̈| / max |q̈|", "", fmt(back_rel), ""),
            (many, "ID max |ΔF| (N), F from 7 Pinocchio FD", "", fmt(id_err), ""),
            (many, "ID max |ΔF| / max |F|", "", fmt(id_rel), ""),
            (one, "FD µs/call from Python", fmt(t_fd), fmt(t_pin), ratio(t_pin, t_fd)),
            (
                one,
                "FD µs/row, batch of 10⁴",
                fmt(t_fd_batch),
                fmt(t_pin),
                ratio(t_pin, t_fd_batch),
            ),
            (one, "ID µs/call from Python", fmt(t_id), "- (no closed-loop ID)", ""),
        ]
        out[code] = {
            "fd_max_abs": fd_err,
            "fd_max_rel": fd_rel,
            "id_max_abs": id_err,
            "id_max_rel": id_rel,
            "us_pinocchio_constraint_dynamics": t_pin,
            "us_hexapod_forward_dynamics": t_fd,
            "us_hexapod_forward_dynamics_batch_row": t_fd_batch,
            "us_hexapod_inverse_dynamics": t_id,
            "id_back_through_pinocchio_fd_rel": back_rel,
            "ratio_fd_single": t_pin / t_fd,
            "ratio_fd_batch": t_pin / t_fd_batch,
        }
    print_table(
        f"1. Pinocchio {pinocchio.__version__} constraintDynamics (closed loop, exact KKT, "
        "mu = 0) against hexapod, Machine.ingersoll(joints)",
        rows,
    )
    result["pinocchio"] = out


# --- 2. MuJoCo --------------------------------------------------------------------------


def rk4_step(m: hexapod.Machine, x: np.ndarray, forces: np.ndarray, h: float) -> np.ndarray:
    """One classical RK4 step of (q, qd) under forward dynamics, the strut forces held."""

    def f(s: np.ndarray) -> np.ndarray:
        return np.concatenate([s[6:], m.forward_dynamics(s[:6], s[6:], forces)])

    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def pose_difference(
    m: hexapod.Machine, x: np.ndarray, pos: np.ndarray, rot: np.ndarray
) -> tuple[float, float]:
    """(position difference in m, rotation difference in rad) of the platform."""
    return (
        float(np.linalg.norm(pos - x[:3])),
        rates.rotation_angle(rot, m.rotation(x[:6])),
    )


def mujoco_section(quick: bool, result: dict[str, Any]) -> None:
    try:
        import mujoco

        from compare import mujoco_model
    except ImportError as e:
        print(f"\n2. MuJoCo: skipped ({e}); `make compare` installs PyPI `mujoco`")
        result["mujoco"] = {"skipped": str(e)}
        return
    number, repeats = (100, 5) if quick else (1000, 9)
    rows: list[Row] = []
    out: dict[str, Any] = {"version": mujoco.__version__, "dt": DT}
    for code in JOINT_CODES:
        m = hexapod.Machine.ingersoll(code)
        mj = mujoco_model.build(struts.machine_model(m), DT)
        worst: dict[str, float] = {}

        def keep(key: str, value: float, worst: dict[str, float] = worst) -> None:
            worst[key] = max(worst.get(key, 0.0), value)

        n_states = 3 if quick else 10
        for q, qd, qdd in states(m, n_states):
            forces = m.inverse_dynamics(q, qd, qdd)
            mj.set_state(q, qd, forces)
            a = mj.platform_acceleration(q, qd)
            keep("fd_rel", float(np.max(np.abs(a - qdd)) / np.max(np.abs(qdd))))
            x = rk4_step(m, np.concatenate([q, qd]), forces, DT)
            mj.set_state(q, qd, forces)
            mj.step()
            dp, dr = pose_difference(m, x, *mj.platform_pose())
            keep("step_pos", dp)
            keep("step_rot", dr)
            keep("step_moved", float(np.linalg.norm(x[:3] - q[:3])))
            keep("step_constraint", mj.constraint_error())
            x = np.concatenate([q, qd])
            for _ in range(LONG_STEPS):
                x = rk4_step(m, x, forces, DT)
            mj.set_state(q, qd, forces)
            mj.step(LONG_STEPS)
            dp, dr = pose_difference(m, x, *mj.platform_pose())
            keep("long_pos", dp)
            keep("long_rot", dr)
            keep("long_constraint", mj.constraint_error())
        q, qd, qdd = states(m, 1)[0]
        forces = m.inverse_dynamics(q, qd, qdd)
        x0 = np.concatenate([q, qd])
        mj.set_state(q, qd, forces)
        t = medians_us(
            {
                "ours": (lambda: rk4_step(m, x0, forces, DT), number),  # noqa: B023
                "mj": (lambda: mujoco.mj_step(mj.model, mj.data), number),  # noqa: B023
                "mj_n": (lambda: mujoco.mj_step(mj.model, mj.data, 100), 1),  # noqa: B023
            },
            repeats,
        )
        t_ours, t_mj, t_mj_n = t["ours"], t["mj"], t["mj_n"] / 100
        w = worst
        many, one = f"{code}, {n_states} states", f"{code}, eq. 30"
        rows += [
            (many, "FD max |Δq̈| / max |q̈| (mj_forward)", "", fmt(w["fd_rel"]), ""),
            (many, "1 step: platform moved (m)", fmt(w["step_moved"]), "", ""),
            (many, "1 step: |Δ position| (m)", "", fmt(w["step_pos"]), ""),
            (many, "1 step: Δ rotation (rad)", "", fmt(w["step_rot"]), ""),
            (many, "1 step: loop-closure error (m)", "0 (exact)", fmt(w["step_constraint"]), ""),
            (many, f"{LONG_STEPS} steps: |Δ position| (m)", "", fmt(w["long_pos"]), ""),
            (many, f"{LONG_STEPS} steps: Δ rotation (rad)", "", fmt(w["long_rot"]), ""),
            (
                many,
                f"{LONG_STEPS} steps: loop-closure error (m)",
                "0 (exact)",
                fmt(w["long_constraint"]),
                "",
            ),
            (
                one,
                "µs/step from Python (ours: RK4 loop, 4 FD)",
                fmt(t_ours),
                fmt(t_mj),
                ratio(t_mj, t_ours),
            ),
            (
                one,
                "µs/step, mj_step(n=100) / 100",
                fmt(t_ours),
                fmt(t_mj_n),
                ratio(t_mj_n, t_ours),
            ),
        ]
        out[code] = {
            **w,
            "us_hexapod_rk4_step": t_ours,
            "us_mujoco_step": t_mj,
            "us_mujoco_step_in_100": t_mj_n,
        }
    print_table(
        f"2. MuJoCo {mujoco.__version__}, one RK4 step of dt = {DT:g} s from the same state "
        f"and forces (worst of the states; connect constraints solref = (2 dt, 1), solimp "
        f"{mujoco_model.SOLIMP[0]})",
        rows,
    )
    result["mujoco"] = out


# --- 3. genhexkins ----------------------------------------------------------------------


def genhexkins_section(quick: bool, result: dict[str, Any]) -> None:
    from compare import genhexkins as gk

    try:
        k = gk.load()
    except (FileNotFoundError, OSError, RuntimeError) as e:
        print(f"\n3. genhexkins: skipped ({e})")
        result["genhexkins"] = {"skipped": str(e)}
        return
    from hexapod.linuxcnc import read_linuxcnc

    m = hexapod.Machine.from_dict(read_linuxcnc("").machine)
    n = 200 if quick else 1000
    repeats = 5 if quick else 9
    # a smooth path through the default sim's workspace, sampled like a servo loop: each
    # row's FK starts from the previous row's pose
    t = np.linspace(0.0, 2 * np.pi, n)
    home_in = np.concatenate([m.home[:3] / INCH, np.degrees(m.home[3:])])
    amp = np.array([3.0, 2.0, 1.5, 5.0, 4.0, 8.0])  # in, deg
    poses = home_in + amp * np.column_stack(
        [np.sin(t), np.sin(2 * t), np.cos(3 * t), np.sin(t + 1), np.cos(2 * t + 2), np.sin(t)]
    )
    q = np.column_stack([poses[:, :3] * INCH, np.radians(poses[:, 3:])])
    l_gen = np.array([k.ik(p) for p in poses])
    l_hex = m.ik(q) / INCH
    ik_err = float(np.max(np.abs(l_gen - l_hex)))
    guesses = np.vstack([poses[:1], poses[:-1]])
    tol = 1e-9 * INCH  # genhexkins stops at 1e-9 in on every strut; this is as strict (2-norm)
    fk_gen, it_gen = [], []
    for lv, g in zip(l_gen, guesses, strict=True):
        p, rc, it = k.fk(lv, g)
        if rc != 0:
            raise RuntimeError(f"genhexkins kinematicsForward returned {rc}")
        fk_gen.append(p)
        it_gen.append(it)
    fk_gen_a = np.array(fk_gen)
    g_q = np.column_stack([guesses[:, :3] * INCH, np.radians(guesses[:, 3:])])
    r = [m.fk(lv * INCH, guess=gq, tol=tol) for lv, gq in zip(l_gen, g_q, strict=True)]
    fk_hex = np.array([np.concatenate([x.q[:3] / INCH, np.degrees(x.q[3:])]) for x in r])
    it_hex = [int(x.iterations) for x in r]
    conv = all(bool(x.converged) for x in r)

    def pose_err(a: np.ndarray) -> tuple[float, float]:
        return float(np.max(np.abs(a[:, :3] - poses[:, :3]))), float(
            np.max(np.abs(a[:, 3:] - poses[:, 3:]))
        )

    g_pos, g_ang = pose_err(fk_gen_a)
    h_pos, h_ang = pose_err(fk_hex)
    d_pos = float(np.max(np.abs(fk_gen_a[:, :3] - fk_hex[:, :3])))
    # times
    p0, l0, g0, gq0 = poses[n // 2], l_gen[n // 2], guesses[n // 2], g_q[n // 2]
    q0 = q[n // 2]
    num = 200 if quick else 2000
    l_m, l0_m = l_gen * INCH, l0 * INCH
    # the C loops time themselves (clock_gettime around their n calls)
    c_ik: list[float] = []
    c_fk: list[float] = []
    t = medians_us(
        {
            "ik_py": (lambda: k.ik(p0), num),
            "fk_py": (lambda: k.fk(l0, g0), num),
            "ik_h": (lambda: m.ik(q0), num),
            "fk_h": (lambda: m.fk(l0_m, guess=gq0, tol=tol), num),
            "ik_hb": (lambda: m.ik(q), 1),
            "fk_hb": (lambda: m.fk(l_m, guess=g_q, tol=tol), 1),
            "ik_c": (lambda: c_ik.append(k.time_ik(poses)[0]), 1),
            "fk_c": (lambda: c_fk.append(k.time_fk(l_gen, guesses)[0]), 1),
        },
        repeats,
    )
    t_ik_py, t_fk_py, t_ik_h, t_fk_h = t["ik_py"], t["fk_py"], t["ik_h"], t["fk_h"]
    t_ik_hb, t_fk_hb = t["ik_hb"] / n, t["fk_hb"] / n
    t_ik_c = statistics.median(c_ik) / n * 1e6
    t_fk_c = statistics.median(c_fk) / n * 1e6
    s = f"path, {n} poses"
    rows: list[Row] = [
        (s, "IK max |Δl| (in), genhexkins - hexapod", "", fmt(ik_err), ""),
        (s, "FK max |Δ position| vs true pose (in)", fmt(h_pos), fmt(g_pos), ""),
        (s, "FK max |Δ angle| vs true pose (deg)", fmt(h_ang), fmt(g_ang), ""),
        (s, "FK max |Δ position| genhexkins - hexapod (in)", "", fmt(d_pos), ""),
        (
            s,
            "FK iterations, mean (max)",
            f"{np.mean(it_hex):.2f} ({max(it_hex)})",
            f"{np.mean(it_gen):.2f} ({max(it_gen)})",
            "",
        ),
        (
            s,
            "IK µs/call: hexapod from Python, genhexkins via ctypes",
            fmt(t_ik_h),
            fmt(t_ik_py),
            ratio(t_ik_py, t_ik_h),
        ),
        (
            s,
            "IK µs/pose: hexapod batch, genhexkins C loop",
            fmt(t_ik_hb),
            fmt(t_ik_c),
            ratio(t_ik_c, t_ik_hb),
        ),
        (
            s,
            "FK µs/call: hexapod from Python, genhexkins via ctypes",
            fmt(t_fk_h),
            fmt(t_fk_py),
            ratio(t_fk_py, t_fk_h),
        ),
        (
            s,
            "FK µs/pose: hexapod batch, genhexkins C loop",
            fmt(t_fk_hb),
            fmt(t_fk_c),
            ratio(t_fk_c, t_fk_hb),
        ),
    ]
    print_table(
        f"3. genhexkins ({k.path}), its default geometry in inches, {n} poses along a path "
        f"(FK from the previous pose; all converged: hexapod {conv}, genhexkins True)",
        rows,
    )
    result["genhexkins"] = {
        "path": k.path,
        "poses": n,
        "ik_max_abs_in": ik_err,
        "fk_hexapod_pos_err_in": h_pos,
        "fk_hexapod_angle_err_deg": h_ang,
        "fk_genhexkins_pos_err_in": g_pos,
        "fk_genhexkins_angle_err_deg": g_ang,
        "fk_difference_pos_in": d_pos,
        "iterations_hexapod_mean": float(np.mean(it_hex)),
        "iterations_hexapod_max": max(it_hex),
        "iterations_genhexkins_mean": float(np.mean(it_gen)),
        "iterations_genhexkins_max": max(it_gen),
        "us_ik_hexapod": t_ik_h,
        "us_ik_hexapod_batch_row": t_ik_hb,
        "us_ik_genhexkins_ctypes": t_ik_py,
        "us_ik_genhexkins_c": t_ik_c,
        "us_fk_hexapod": t_fk_h,
        "us_fk_hexapod_batch_row": t_fk_hb,
        "us_fk_genhexkins_ctypes": t_fk_py,
        "us_fk_genhexkins_c": t_fk_c,
    }


ROOT = Path(__file__).resolve().parents[1]
LINUXCNC_DIR = ROOT / "integrations" / "linuxcnc"


def hexakins_section(result: dict[str, Any]) -> None:
    """When integrations/linuxcnc/ has built hexakins.so and its C test program compare_kins
    (`make linuxcnc`), run it: hexapod as a LinuxCNC module against genhexkins, both loaded
    by one C program, with its own figures and times."""
    from compare import genhexkins as gk

    module = LINUXCNC_DIR / "hexakins.so"
    # COMPARE_KINS names the program when it is built elsewhere
    found = [Path(os.environ["COMPARE_KINS"])] if "COMPARE_KINS" in os.environ else []
    found += LINUXCNC_DIR.rglob("compare_kins")
    programs = [p for p in found if p.is_file() and os.access(p, os.X_OK)]
    so = gk.find()
    if so is None or not module.is_file() or not programs:
        why = "no genhexkins.so" if so is None else "hexakins.so or compare_kins not built"
        print(f"\n3b. hexakins (integrations/linuxcnc) against genhexkins: skipped ({why})")
        result["hexakins"] = {"skipped": why}
        return
    run = subprocess.run(
        [str(programs[0]), so, str(module)], capture_output=True, text=True, timeout=300
    )
    print(f"\n3b. hexakins against genhexkins, by {programs[0]}\n")
    print(run.stdout.rstrip())
    if run.returncode != 0:
        print(f"(exit status {run.returncode}: {run.stderr.strip()})")
    result["hexakins"] = {"returncode": run.returncode, "output": run.stdout}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer states and repeats")
    parser.add_argument("--json", metavar="PATH", help="also write every figure to PATH")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    result: dict[str, Any] = {"hexapod": hexapod.__version__, "numpy": np.__version__}
    print(f"hexapod {hexapod.__version__}, numpy {np.__version__}, Python {sys.version.split()[0]}")
    pinocchio_section(args.quick, result)
    mujoco_section(args.quick, result)
    genhexkins_section(args.quick, result)
    hexakins_section(result)
    result["seconds"] = time.perf_counter() - t0
    print(f"\n{result['seconds']:.0f} s")
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2) + "\n")
        print(f"figures written to {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
