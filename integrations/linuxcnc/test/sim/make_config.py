#!/usr/bin/python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""make_config.py SAMPLE_DIR OUT_DIR KINS: a headless copy of LinuxCNC's hexapod-sim config
(SAMPLE_DIR, as installed by linuxcnc-uspace) in OUT_DIR, for KINS = genhexkins or hexakins.

Generated at test time from the installed sample, so that nothing of LinuxCNC's is kept in
this repository. What changes: the display is hexa_display.py (no X: no axis, no PyVCP
panel, no vismach hexagui, no post-GUI HAL file, no Tk tool-change dialog), sampler.hal logs
the joint commands, and for hexakins [KINS] KINEMATICS and kinematics.hal's setp prefix are
renamed: the two lines a user changes (docs/linuxcnc.md)."""

import re
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    sample, out, kins = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
    if kins not in ("genhexkins", "hexakins"):
        sys.exit(f"make_config.py: KINS must be genhexkins or hexakins, got {kins!r}")
    if out.exists():
        shutil.rmtree(out)
    shutil.copytree(sample, out)
    ini = (out / "hexapod.ini").read_text()
    lines = []
    for line in ini.splitlines():
        key = line.split("=", 1)[0].strip()
        value = line.split("=", 1)[1].strip() if "=" in line else ""
        if key in ("PYVCP", "POSTGUI_HALFILE", "INTRO_GRAPHIC", "INTRO_TIME"):
            continue
        if key == "HALCMD" and "hexagui" in value:
            continue
        if key == "DISPLAY":
            line = f"DISPLAY = {HERE / 'hexa_display.py'}"
        elif key == "HALFILE" and value.startswith("LIB:basic_sim.tcl"):
            line = "HALFILE = LIB:basic_sim.tcl -no_use_hal_manualtoolchange"
        elif key == "HALFILE" and value == "kinematics.hal":
            line += f"\nHALFILE = {HERE / 'sampler.hal'}"
        elif key == "KINEMATICS" and kins == "hexakins":
            line = re.sub(r"\bgenhexkins\b", "hexakins", line)
        lines.append(line)
    (out / "hexapod.ini").write_text("\n".join(lines) + "\n")
    if kins == "hexakins":
        hal = (out / "kinematics.hal").read_text()
        (out / "kinematics.hal").write_text(re.sub(r"\bgenhexkins\.", "hexakins.", hal))
    (out / "hexapod.tbl").write_text("T1 P1 D0.125 Z0.511 ;1/8 end mill\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
