"""A tour of hexapod on the paper's own numbers: `python -m hexapod.demo` (or `make demo`).

Prints the default machine's strut lengths at home, the inverse kinematics example of the
paper (eq. 30 -> eq. 31) and the forward kinematics example (Table III), side by side with
the paper's printed values (`hexapod.paper`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hexapod import Machine
from hexapod.paper import L_EQ31, L_EQ31_PRINTED, Q0_TABLE3, Q_EQ30, Q_HOME, TABLE3

TABLE3_ROWS = np.vstack([Q0_TABLE3, TABLE3])
"""Table III as printed: the guess q_0, then the iterates q_1 ... q_3."""

COORDS = ("X", "Y", "Z", "phi", "theta", "psi")


def _row(values: NDArray[np.float64], fmt: str = "{:>11.7f}") -> str:
    return " ".join(fmt.format(v) for v in values)


def section(title: str) -> None:
    print()
    print(title)
    print("-" * len(title))


def main() -> None:
    m = Machine.ingersoll()
    print(f"hexapod demo: {m!r}")
    print("Units: m, rad. q = (X, Y, Z, phi, theta, psi), z-x-z Euler angles, world Y up.")

    section("Strut lengths at home q_home = (0, 0.3, 0, 0, -pi/2, 0)")
    l_home = m.ik(Q_HOME)
    print("l (m):", _row(l_home, "{:.6f}"))

    section("Inverse kinematics, eq. 30 -> eq. 31")
    print("q (eq. 30):", _row(Q_EQ30, "{:.4f}"))
    l30 = m.ik(Q_EQ30)
    print(f"{'strut':>5} {'computed':>10} {'paper':>8} {'diff':>9}")
    for i, (got, paper) in enumerate(zip(l30, L_EQ31_PRINTED, strict=True)):
        print(f"{i + 1:>5} {got:>10.6f} {paper:>8.4f} {got - paper:>+9.1e}")
    print(f"(the paper prints l2 = {L_EQ31_PRINTED[1]:.4f}; the exact value is {L_EQ31[1]:.6f})")

    section("Forward kinematics, Table III (Newton-Raphson, eqs. 27-29)")
    print("l given: the exact lengths of eq. 30; guess q0 =", _row(Q0_TABLE3, "{:.2f}"))
    r = m.fk(l30, guess=Q0_TABLE3, tol=1e-6, history=True, method="euler")
    hist = r.history
    if hist is None:  # history=True always records it
        raise RuntimeError("fk(history=True) returned no history")
    print(f"converged: {r.converged} after {r.iterations} iterations, residual {r.residual:.1e} m")
    print(f"{'k':>2} {'':>9} " + " ".join(f"{c:>11}" for c in COORDS))
    for k, q in enumerate(hist):
        print(f"{k:>2} {'computed':>9} {_row(q)}")
        if k < len(TABLE3_ROWS):
            print(f"{'':>2} {'Table III':>9} {_row(TABLE3_ROWS[k])}")
            print(f"{'':>2} {'max diff':>9} {np.max(np.abs(q - TABLE3_ROWS[k])):>11.1e}")

    section("Forward kinematics on the pose itself (the default method)")
    guess = Q_EQ30.copy()
    guess[4] = 0.0
    print("from a guess with theta = 0, on the z-x-z singular set, where eqs. 27-29 cannot step:")
    r = m.fk(l30, guess=guess)
    print(f"converged: {r.converged} after {r.iterations} iterations,", end=" ")
    print(f"max |q - q(eq. 30)| = {np.max(np.abs(r.q - Q_EQ30)):.1e}")
    xyz = Machine.from_dict({**m.to_dict(), "orientation": "xyz", "home": None})
    q_xyz = xyz.pose(Q_EQ30[:3], r.rotation)
    print("the same pose as roll, pitch, yaw about the fixed X, Y, Z (orientation 'xyz'):")
    print("q =", _row(q_xyz, "{:.6f}"), "; same strut lengths:", end=" ")
    print(bool(np.allclose(xyz.ik(q_xyz), l30, rtol=0, atol=1e-12)))

    section("Statics: actuator forces F (N) that hold the platform still (eq. 72)")
    print("F > 0 pushes the platform away from the base; the platform hangs, so F < 0.")
    zero = np.zeros(6)
    print("(the same for SS, US and SU: at rest gravity has no moment about a strut's axis,")
    print(" so the U joints carry none)")
    print(f"{'pose':>8} " + " ".join(f"{f'F{i + 1}':>9}" for i in range(6)))
    for label, q in (("home", Q_HOME), ("eq. 30", Q_EQ30)):
        f = m.inverse_dynamics(q, zero, zero)
        print(f"{label:>8} " + " ".join(f"{x:>9.2f}" for x in f))

    section("Dynamics at eq. 30 moving: M(q), h(q, qd) and forward dynamics (eqs. 76-77)")
    qd = np.array([0.1, -0.05, 0.08, 0.05, -0.02, 0.1])
    qdd = np.array([0.5, 0.2, -0.3, 0.1, 0.2, -0.1])
    f = m.inverse_dynamics(Q_EQ30, qd, qdd)
    print("qd  =", _row(qd, "{:.3f}"), " qdd =", _row(qdd, "{:.3f}"))
    print("F   =", " ".join(f"{x:.2f}" for x in f), "N")
    mm = m.mass_matrix(Q_EQ30)
    print("eig M(q) =", " ".join(f"{x:.3f}" for x in np.linalg.eigvalsh(mm)))
    back = m.forward_dynamics(Q_EQ30, qd, f)
    print(f"forward_dynamics(F) recovers qdd to {np.max(np.abs(back - qdd)):.1e}")
    kin, _ = m.energy(Q_EQ30, qd)
    print(f"kinetic energy {kin:.4f} J = qd^T M qd / 2 = {0.5 * qd @ mm @ qd:.4f} J")

    section("Joint friction at the same motion (section 10, eqs. 97-111)")
    fr = m.friction or {}
    print(f"Coulomb friction in the spherical joints: mu = {fr.get('coefficient')},", end=" ")
    print(f"ball radius {fr.get('ball_radius')} m")
    d = m.inverse_dynamics_details(Q_EQ30, qd, qdd, friction=True)
    print("F   =", " ".join(f"{x:.2f}" for x in d.F), "N")
    print("F - F(frictionless) =", " ".join(f"{x:+.2f}" for x in d.F - f), "N")
    print(f"friction power {d.friction_power:.4f} W = -(F - F0) . ldot =", end=" ")
    ldot = m.jacobian_inv(Q_EQ30) @ qd
    print(f"{-(d.F - f) @ ldot:.4f} W; fixed point: {d.iterations} iterations")
    back = m.forward_dynamics(Q_EQ30, qd, d.F, friction=True)
    print(f"forward_dynamics(F, friction=True) recovers qdd to {np.max(np.abs(back - qdd)):.1e}")


if __name__ == "__main__":
    main()
