#!/bin/sh
# SPDX-License-Identifier: GPL-2.0-or-later
# run_sim.sh KINS WORKDIR: LinuxCNC's hexapod sim config, headless (make_config.py), with
# kinematics KINS (genhexkins or hexakins), running hexapod_moves.ngc; the joint commands of
# every servo cycle into WORKDIR/KINS.log, LinuxCNC's output into WORKDIR/KINS.out.
set -eu
kins=$1
work=$(realpath -m "$2")
here=$(dirname "$(realpath "$0")")
sample=${HEXA_LINUXCNC_SAMPLE:-/usr/share/doc/linuxcnc/examples/sample-configs/sim/axis/vismach/hexapod-sim}
mkdir -p "$work"
/usr/bin/python3 "$here/make_config.py" "$sample" "$work/$kins" "$kins"
# rtapi_app refuses to run as root unless given a user to drop to (its real uid; it keeps
# euid 0) and the path of its control socket.
if [ "$(id -u)" = 0 ]; then
    export RTAPI_UID="${RTAPI_UID:-65534}"
    if [ -z "${RTAPI_FIFO_PATH:-}" ]; then
        # The socket is made as RTAPI_UID, which must reach it: under /tmp itself, not under
        # WORKDIR, whose parents (a clone in a mktemp -d folder, mode 700) it may not enter.
        fifo_dir=$(mktemp -d /tmp/hexakins-rtapi.XXXXXX)
        chmod 1777 "$fifo_dir"
        trap 'rm -rf "$fifo_dir"' EXIT
        export RTAPI_FIFO_PATH="$fifo_dir/fifo"
    fi
fi
export HEXA_SIM_OUT="$work/$kins.log" HEXA_SIM_NGC="$here/hexapod_moves.ngc"
rm -f "$HEXA_SIM_OUT"
cd "$work/$kins"
status=0
timeout 150 linuxcnc hexapod.ini > "$work/$kins.out" 2>&1 || status=$?
# Once in a CI run (of some twenty) linuxcnc exited 255 at once having printed nothing at all,
# not even its first line, and the same run passed when repeated: a start that never began is
# retried once, and said; a run that started and failed is not.
if [ ! -s "$HEXA_SIM_OUT" ] && [ ! -s "$work/$kins.out" ]; then
    echo "run_sim.sh: $kins: linuxcnc exited $status without any output; retrying once" >&2
    sleep 2
    status=0
    timeout 150 linuxcnc hexapod.ini > "$work/$kins.out" 2>&1 || status=$?
fi
if [ ! -s "$HEXA_SIM_OUT" ]; then
    echo "run_sim.sh: $kins: no log (linuxcnc exit status $status); its output:" >&2
    tail -40 "$work/$kins.out" >&2
    exit 1
fi
echo "run_sim.sh: $kins: $(grep -vc '^#' "$HEXA_SIM_OUT") servo cycles logged (linuxcnc exit status $status)"
