#!/usr/bin/python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""A headless LinuxCNC display program for make linuxcnc-test (b): machine on, home all
joints, run the G-code file $HEXA_SIM_NGC to its end, then leave (which stops LinuxCNC).

Every servo cycle's joint.N.coarse-pos-cmd reaches it through a `sampler` component (the
config's sampler.hal); it writes one line per cycle, the sample number and the six values
in full precision (repr), to $HEXA_SIM_OUT. LinuxCNC starts it as `DISPLAY -ini FILE`."""

import os
import sys
import time

import hal
import linuxcnc

TIMEOUT = 120.0  # s, for each stage


def main() -> int:
    out, ngc = os.environ["HEXA_SIM_OUT"], os.environ["HEXA_SIM_NGC"]
    comp = hal.component("hexasimlog")
    comp.ready()
    stream = hal.stream(comp, hal.sampler_base, "ffffff")
    rows: list[tuple[int, tuple[float, ...]]] = []

    def drain() -> None:
        while True:
            row = stream.read()
            if row is None:
                return
            rows.append((stream.sampleno, row))

    s, c, errors = linuxcnc.stat(), linuxcnc.command(), linuxcnc.error_channel()

    def wait(what: str, done) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < TIMEOUT:
            s.poll()
            drain()
            # An error (a kinematics failure, a limit) aborts the program: no log, exit 1.
            error = errors.poll()
            if error and error[0] in (linuxcnc.OPERATOR_ERROR, linuxcnc.NML_ERROR):
                raise SystemExit(
                    f"hexa_display: LinuxCNC error while waiting for {what}: {error[1]}"
                )
            if done():
                return
            time.sleep(0.005)
        raise SystemExit(f"hexa_display: timed out waiting for {what}")

    c.state(linuxcnc.STATE_ESTOP_RESET)
    c.state(linuxcnc.STATE_ON)
    wait("machine on", lambda: s.task_state == linuxcnc.STATE_ON)
    c.mode(linuxcnc.MODE_MANUAL)
    wait("manual mode", lambda: s.task_mode == linuxcnc.MODE_MANUAL)
    c.home(-1)
    wait("homing", lambda: all(s.homed[j] for j in range(6)))
    c.mode(linuxcnc.MODE_AUTO)
    wait("auto mode", lambda: s.task_mode == linuxcnc.MODE_AUTO)
    c.program_open(ngc)
    c.auto(linuxcnc.AUTO_RUN, 0)
    wait("the program to start", lambda: s.interp_state != linuxcnc.INTERP_IDLE)
    wait("the program to end", lambda: s.interp_state == linuxcnc.INTERP_IDLE)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 0.3:  # a few hundred idle cycles after the end
        drain()
        time.sleep(0.01)
    drain()
    with open(out, "w") as f:
        f.write(f"# overruns {stream.num_overruns}\n")
        for n, row in rows:
            f.write(" ".join([str(n), *map(repr, row)]) + "\n")
    c.state(linuxcnc.STATE_ESTOP)
    print(f"hexa_display: {len(rows)} servo cycles logged to {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
