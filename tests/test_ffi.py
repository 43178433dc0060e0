"""The C ABI (crates/hexa-ffi) from C and C++, against the Python API.

The Python API computes the expected values (a text file of named records, plus machine
files); `crates/hexa-ffi/tests/c/test_hexa.c`, compiled with `cc -std=c11 -Wall -Wextra
-Werror` against the cdylib (built with the `test-panic` feature), reads them, calls every
function of `hexa.h`, provokes every status code, and exits 1 on any difference. The header
compiles as C++17, and the C example of docs/c-api.md compiles and runs, linked statically.
`make ffi-test` runs this file after the Rust tests of the crate.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import hexapod
from hexapod import control, trajectory

ROOT = Path(__file__).resolve().parents[1]
FFI = ROOT / "crates" / "hexa-ffi"
HEADER_DIR = FFI / "include"

pytestmark = [
    pytest.mark.skipif(
        shutil.which("cargo") is None or shutil.which("cc") is None or shutil.which("c++") is None,
        reason="needs cargo, cc and c++",
    ),
    # The first test builds the library (a minute or two on a fresh clone).
    pytest.mark.timeout(900),
]

# The controllers' parameters, shared with the C program through the records.
PERIOD = 1e-3
SAMPLES = 10


@pytest.fixture(scope="module")
def target_dir() -> Path:
    """Builds libhexa_ffi (debug, with the test hooks) and says where cargo put it."""
    subprocess.run(
        ["cargo", "build", "--quiet", "-p", "hexa-ffi", "--features", "test-panic"],
        cwd=ROOT,
        check=True,
    )
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    return Path(json.loads(meta.stdout)["target_directory"]) / "debug"


class Records:
    """Named arrays of doubles, written one per line: `name n v1 ... vn`."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def add(self, name: str, values: object) -> None:
        flat = np.asarray(values, dtype=np.float64).ravel()
        assert re.fullmatch(r"[A-Za-z0-9_]{1,63}", name), name
        self.lines.append(f"{name} {flat.size} " + " ".join(repr(float(x)) for x in flat))

    def write(self, path: Path) -> None:
        path.write_text("\n".join(self.lines) + "\n")


def kinematics(rec: Records, tag: str, m: hexapod.Machine, dq: np.ndarray) -> None:
    q = m.home + dq
    rec.add(f"{tag}_home", m.home)
    rec.add(f"{tag}_q", q)
    rec.add(f"{tag}_l", m.ik(q))
    rec.add(f"{tag}_jinv", m.jacobian_inv(q))  # row-major, as numpy's ravel
    qd = np.array([0.1, -0.05, 0.08, 0.05, -0.02, 0.1])
    rec.add(f"{tag}_qd", qd)
    rec.add(f"{tag}_ldot", m.strut_velocities(q, qd))
    r = m.fk(m.ik(q))
    assert r.converged
    rec.add(f"{tag}_fk", [*r.q, r.iterations, r.residual])
    guess = q + 0.01
    r = m.fk(m.ik(q), guess=guess, tol=1e-12, max_iter=30)
    assert r.converged
    rec.add(f"{tag}_fkg", [*guess, *r.q, r.iterations, r.residual])


def dynamics(rec: Records, tag: str, m: hexapod.Machine) -> None:
    q = m.home + np.array([0.01, 0.02, -0.01, 0.03, -0.02, 0.01])
    qd = np.array([0.1, -0.05, 0.08, 0.05, -0.02, 0.1])
    qdd = np.array([0.2, 0.1, -0.3, 0.2, 0.1, -0.1])
    rec.add(f"{tag}_dyn", [*q, *qd, *qdd])
    for friction in (False, True):
        k = int(friction)
        f = m.inverse_dynamics(q, qd, qdd, friction=friction)
        rec.add(f"{tag}_id{k}", f)
        rec.add(f"{tag}_fd{k}", m.forward_dynamics(q, qd, f, friction=friction))
        x = np.concatenate([q, qd, np.full(6, 2.0)])
        v = np.full(6, 3.0)
        dt = 1e-3
        rec.add(f"{tag}_xv", [*x, *v, dt])
        rec.add(f"{tag}_xdot{k}", m.state_derivative(x, v, friction=friction))

        def held(t: float, v: np.ndarray = v) -> np.ndarray:
            return v

        run = m.simulate(dt, dt, voltage=held, x0=x, friction=friction)
        assert run.status == "ok" and math.isclose(run.t[-1], dt)
        rec.add(f"{tag}_rk4{k}", np.concatenate([run.q[-1], run.qd[-1], run.current[-1]]))
    # The exact derivatives (frictionless), and the linearisation at a moving state, where
    # every ball slips outside the friction band.
    rec.add(f"{tag}_idd", m.inverse_dynamics_derivatives(q, qd, qdd))
    f = m.inverse_dynamics(q, qd, qdd)
    rec.add(f"{tag}_fdd", m.forward_dynamics_derivatives(q, qd, f))
    x = np.concatenate([q, qd, np.full(6, 2.0)])
    for friction in (False, True):
        a, b = m.linearize(x, np.full(6, 3.0), friction=friction)
        rec.add(f"{tag}_lin{int(friction)}", np.concatenate([a.ravel(), b.ravel()]))
    s = m.step_limit(x)
    rec.add(f"{tag}_steplimit", [*x, s.dt_max, s.eigenvalue.real, s.eigenvalue.imag])


def closed_loop(rec: Records, tag: str, m: hexapod.Machine, traj: hexapod.Trajectory) -> None:
    """Each controller in Python's closed loop: the C program replays its samples."""
    bandwidth, damping = 2 * math.pi * 10, 0.7
    d = control.design_pid(m, bandwidth, damping)
    rec.add(f"{tag}_design", [bandwidth, damping, d.kp, d.ki, d.kd])
    # name: (controller, the parameters the C program builds it from)
    kp, ki, kd = [4e3, 5e3, 6e3, 4e3, 5e3, 6e3], [1e4], [50.0]
    laws: dict[str, tuple[control.Pid | control.ComputedTorque, list[float]]] = {
        "pidm": (
            control.Pid.designed(m, PERIOD, bandwidth, damping, feedforward="model", friction=True),
            [PERIOD, bandwidth, damping, 2, 1],
        ),
        "pidx": (
            control.Pid(m, PERIOD, kp, ki[0], kd[0], feedforward="drive"),
            [PERIOD, *kp, *ki, *kd, 1, 0],
        ),
        "ct": (
            control.ComputedTorque(m, PERIOD, 2 * math.pi * 5, damping=0.7, friction=True),
            [PERIOD, 2 * math.pi * 5, 0.7, 1],
        ),
    }
    for name, (c, params) in laws.items():
        r = m.simulate(SAMPLES * PERIOD, PERIOD, controller=c, reference=traj)
        assert r.status == "ok"
        rec.add(f"{tag}_{name}_params", params)
        for k in range(SAMPLES):
            assert math.isclose(r.t[k], k * PERIOD, abs_tol=1e-15)
            rec.add(f"{tag}_{name}_t{k}", [r.t[k]])
            rec.add(f"{tag}_{name}_ref{k}", np.concatenate(traj.sample(r.t[k])))
            rec.add(f"{tag}_{name}_x{k}", np.concatenate([r.q[k], r.qd[k], r.current[k]]))
            rec.add(f"{tag}_{name}_v{k}", r.command[k])


def write_expected(out: Path) -> None:
    rec = Records()
    dq = np.array([0.02, -0.01, 0.03, 0.05, -0.04, 0.03])
    for joints in ("SS", "US", "SU"):
        m = hexapod.Machine.ingersoll(joints)
        kinematics(rec, f"ingersoll{joints}", m, dq)
        dynamics(rec, f"ingersoll{joints}", m)
    ing = hexapod.Machine.ingersoll()
    closed_loop(rec, "ingersollSS", ing, trajectory.tilted_circle("scurve"))
    desk = hexapod.Machine.example("desk")
    kinematics(rec, "desk", desk, dq * 0.2)
    dynamics(rec, "desk", desk)
    closed_loop(rec, "desk", desk, trajectory.tilted_circle("scurve", desk, radius=0.02))
    (out / "desk.toml").write_text(hexapod.Machine.example_toml("desk"))
    (out / "desk.json").write_text(json.dumps(desk.to_dict(), indent=1))
    (out / "desk_mm.json").write_text(json.dumps(desk.to_dict(units="mm"), indent=1))
    # A kinematics-only machine from arrays: the desk's geometry, Z up, roll-pitch-yaw.
    lo, hi = desk.stroke
    arrays = hexapod.Machine.from_dict(
        {
            "name": "arrays",
            "orientation": "xyz",
            "gravity": [0.0, 0.0, -9.81],
            "platform": {"points": desk.platform_points.tolist()},
            "base": {"points": desk.base_points.tolist()},
            "struts": {"joints": "SS", "length_min": lo, "length_max": hi},
        }
    )
    rec.add("arrays_geometry", [*desk.base_points.ravel(), *desk.platform_points.ravel(), lo, hi])
    kinematics(rec, "arrays", arrays, dq * 0.2)
    # The U-joint machine from arrays with every optional argument: its axes, Y-up gravity
    # and its home, checked by its strut lengths at ingersollUS_q.
    us = hexapod.Machine.ingersoll("US")
    du = us.to_dict()
    rec.add(
        "arrays_us",
        [
            *us.base_points.ravel(),
            *us.platform_points.ravel(),
            *np.ravel(du["struts"]["u_axes"]),
            *du["gravity"],
            *us.home,
            *us.stroke,
        ],
    )
    # The desk's tables, for hexa_machine_with_tables on that machine: the desk again.
    dd = desk.to_dict()
    pl, p1, p2 = dd["platform"], dd["struts"]["part1"], dd["struts"]["part2"]
    rec.add(
        "desk_mass",
        [pl["mass"], *pl["com"], *np.ravel(pl["inertia"]), *p1.values(), *p2.values()],
    )
    act = dd["actuator"]
    rec.add(
        "desk_actuator",
        [v for k, v in act.items() if k not in ("voltage_max", "current_max")]
        + [act.get("voltage_max", 0.0), act.get("current_max", 0.0)],
    )
    rec.add("desk_friction", list(dd["friction"].values()))
    # The error cases that need numbers from Python: a strut of zero length, the angle
    # convention's singular set, a U axis along its strut.
    q0 = np.r_[ing.base_points[0] - ing.platform_points[0], 0.0, 0.0, 0.0]
    with pytest.raises(hexapod.DegenerateStrutError):
        ing.ik(q0)
    rec.add("err_degenerate_q", q0)
    qs = ing.home.copy()
    qs[4] = 0.0
    with pytest.raises(hexapod.SingularError):
        ing.forward_dynamics(qs, np.ones(6), np.ones(6))
    rec.add("err_singular_q", qs)
    d = ing.to_dict()
    d["struts"]["joints"] = "US"
    axes = np.tile([1.0, 0.0, 0.0], (6, 1))
    axes[0] = ing.strut_unit_vectors(ing.home)[0]
    d["struts"]["u_axes"] = axes.tolist()
    mu = hexapod.Machine.from_dict(d)
    with pytest.raises(hexapod.UJointSingularError):
        mu.inverse_dynamics(ing.home, np.zeros(6), np.zeros(6))
    (out / "ujoint.toml").write_text(mu.to_toml_str())
    rec.write(out / "expected.txt")


def test_the_c_program_calls_every_function_of_the_header() -> None:
    """A function added to hexa.h without a call in test_hexa.c fails here."""
    header = (HEADER_DIR / "hexa.h").read_text()
    declared = set(re.findall(r"^[A-Za-z][\w *]*?\b(hexa_\w+)\(", header, flags=re.M))
    assert len(declared) >= 35, declared
    program = (FFI / "tests" / "c" / "test_hexa.c").read_text()
    # Calls only: a name in a comment is not a call.
    program = re.sub(r"/\*.*?\*/|//[^\n]*", "", program, flags=re.S)
    missing = sorted(f for f in declared if not re.search(rf"\b{f}\(", program))
    assert missing == []


def compile_and_run(args: list[str], run: list[str]) -> subprocess.CompletedProcess[str]:
    subprocess.run(args, check=True, capture_output=False)
    return subprocess.run(run, capture_output=True, text=True, timeout=300)


def test_c_program_matches_the_python_api_and_provokes_every_code(
    target_dir: Path, tmp_path: Path
) -> None:
    write_expected(tmp_path)
    exe = tmp_path / "test_hexa"
    r = compile_and_run(
        [
            "cc",
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-DHEXA_TEST_HOOKS",
            f"-I{HEADER_DIR}",
            str(FFI / "tests" / "c" / "test_hexa.c"),
            "-o",
            str(exe),
            f"-L{target_dir}",
            f"-Wl,-rpath,{target_dir}",
            "-lhexa_ffi",
            "-lm",
        ],
        [str(exe), str(tmp_path)],
    )
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    # The program counts its checks; a silent early exit would not print this.
    assert re.search(r"test_hexa: all \d+ checks passed", r.stdout)


def test_header_compiles_as_cpp17(target_dir: Path, tmp_path: Path) -> None:
    exe = tmp_path / "test_header_cpp"
    r = compile_and_run(
        [
            "c++",
            "-std=c++17",
            "-Wall",
            "-Wextra",
            "-Werror",
            f"-I{HEADER_DIR}",
            str(FFI / "tests" / "c" / "test_header.cpp"),
            "-o",
            str(exe),
            f"-L{target_dir}",
            f"-Wl,-rpath,{target_dir}",
            "-lhexa_ffi",
        ],
        [str(exe)],
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip() == "hexa.h as C++17: ok"


def test_the_manuals_example_compiles_and_links_statically(
    target_dir: Path, tmp_path: Path
) -> None:
    """docs/c-api.md's example, as printed there, against libhexa_ffi.a."""
    text = (ROOT / "docs" / "c-api.md").read_text()
    blocks = re.findall(r"```c\n(.*?)```", text, flags=re.S)
    examples = [b for b in blocks if "int main" in b]
    assert len(examples) == 1
    src = tmp_path / "example.c"
    src.write_text(examples[0])
    exe = tmp_path / "example"
    r = compile_and_run(
        [
            "cc",
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            f"-I{HEADER_DIR}",
            str(src),
            "-o",
            str(exe),
            str(target_dir / "libhexa_ffi.a"),
            "-lpthread",
            "-ldl",
            "-lm",
        ],
        [str(exe)],
    )
    assert r.returncode == 0, r.stdout + r.stderr
    # The manual shows what it prints.
    shown = re.search(r"prints\n\n```text\n(.*?)```", text, flags=re.S)
    assert shown is not None
    assert r.stdout == shown.group(1)
