"""LinuxCNC's genhexkins.so loaded with ctypes outside LinuxCNC: `load()` compiles the HAL
and RTAPI stubs (genhexkins_stub.c) with cc into a temporary directory, loads them
RTLD_GLOBAL, then genhexkins.so, and runs its rtapi_app_main, which creates its pins and
sets its default geometry (genhexkins.h: the 6-3 design in inches, base joints 0=5, 1=2,
3=4 coinciding). Poses are genhexkins' EmcPose: X Y Z in machine units, A B C in degrees,
R = Rz(C) Ry(B) Rx(A).

The installed genhexkins (LinuxCNC 2.9) is a switchkins module: its kinematicsForward runs
genhexkins' Newton-Raphson from the pose passed in, then (for the `skgui` pins of the
vismach GUI) a second time from that answer. Times of `kinematicsForward` include both, as
LinuxCNC's motion controller pays them."""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

SEARCH = ("/usr/lib/linuxcnc/modules/genhexkins.so", "/usr/lib/linuxcnc/rtlib/genhexkins.so")
STUB_SOURCE = Path(__file__).with_name("genhexkins_stub.c")


class EmcPose(ctypes.Structure):
    _fields_ = [(name, ctypes.c_double) for name in ("x", "y", "z", "a", "b", "c", "u", "v", "w")]


def find() -> str | None:
    """The path of genhexkins.so, or None when LinuxCNC is not installed."""
    env = os.environ.get("GENHEXKINS_SO")
    for path in ((env,) if env else ()) + SEARCH:
        if Path(path).is_file():
            return path
    return None


@dataclass
class Genhexkins:
    lib: ctypes.CDLL
    stub: ctypes.CDLL
    path: str

    def pin(self, name: str, ctype: type = ctypes.c_double) -> ctypes._SimpleCData:
        cell = self.stub.stub_pin(f"genhexkins.{name}".encode())
        if not cell:
            raise KeyError(f"genhexkins has no pin {name!r}")
        return ctype.from_address(cell)  # type: ignore[attr-defined, no-any-return]

    def ik(self, pose: ArrayLike) -> Array:
        """Strut lengths of one pose (X Y Z, A B C in degrees)."""
        p = np.asarray(pose, dtype=float)
        pos = EmcPose(*p, 0.0, 0.0, 0.0)
        joints = (ctypes.c_double * 6)()
        flags = ctypes.c_ulong(0), ctypes.c_ulong(0)
        rc = self.lib.kinematicsInverse(
            ctypes.byref(pos), joints, ctypes.byref(flags[0]), ctypes.byref(flags[1])
        )
        if rc != 0:
            raise RuntimeError(f"genhexkins kinematicsInverse returned {rc}")
        return np.array(joints[:])

    def fk(self, lengths: ArrayLike, guess: ArrayLike) -> tuple[Array, int, int]:
        """The pose from strut lengths, starting from `guess`; (pose, status, iterations of
        the Newton-Raphson loop)."""
        g = np.asarray(guess, dtype=float)
        pos = EmcPose(*g, 0.0, 0.0, 0.0)
        joints = (ctypes.c_double * 6)(*np.asarray(lengths, dtype=float))
        flags = ctypes.c_ulong(0), ctypes.c_ulong(0)
        most = self.pin("max-iterations", ctypes.c_uint32)
        most.value = 0
        rc = self.lib.kinematicsForward(
            joints, ctypes.byref(pos), ctypes.byref(flags[0]), ctypes.byref(flags[1])
        )
        # not last-iterations: switchkins runs the forward kinematics a second time for its
        # GUI pins (from the answer, one iteration), which overwrites it
        it = int(most.value)
        return np.array([pos.x, pos.y, pos.z, pos.a, pos.b, pos.c]), int(rc), it

    def time_ik(self, poses: ArrayLike) -> tuple[float, Array]:
        """Seconds for the inverse kinematics of every pose, called from C; the lengths."""
        p = np.asarray(poses, dtype=float)
        arr = (EmcPose * len(p))(*[EmcPose(*row, 0.0, 0.0, 0.0) for row in p])
        out = np.zeros((len(p), 6))
        s = self.stub.stub_time_inverse(
            self.lib.kinematicsInverse, len(p), arr, out.ctypes.data_as(ctypes.c_void_p)
        )
        return float(s), out

    def time_fk(self, lengths: ArrayLike, guesses: ArrayLike) -> tuple[float, Array]:
        """Seconds for the forward kinematics of every row, each from its guess, called
        from C; the poses."""
        g = np.asarray(guesses, dtype=float)
        arr = (EmcPose * len(g))(*[EmcPose(*row, 0.0, 0.0, 0.0) for row in g])
        lv = np.ascontiguousarray(lengths, dtype=float)
        s = self.stub.stub_time_forward(
            self.lib.kinematicsForward, len(g), lv.ctypes.data_as(ctypes.c_void_p), arr
        )
        poses = np.array([[e.x, e.y, e.z, e.a, e.b, e.c] for e in arr])
        return float(s), poses


def load(path: str | None = None) -> Genhexkins:
    """genhexkins.so with its pins created and its defaults set. Raises FileNotFoundError
    when LinuxCNC (or cc) is missing."""
    so = path or find()
    if so is None:
        raise FileNotFoundError("genhexkins.so not found (is linuxcnc-uspace installed?)")
    cc = shutil.which("cc")
    if cc is None:
        raise FileNotFoundError("cc not found: it compiles the HAL stubs genhexkins.so needs")
    tmp = Path(tempfile.mkdtemp(prefix="hexapod-compare-"))
    stub_so = tmp / "libgenhexkins_stub.so"
    subprocess.run(
        [cc, "-O2", "-shared", "-fPIC", "-o", str(stub_so), str(STUB_SOURCE)],
        check=True,
        capture_output=True,
    )
    stub = ctypes.CDLL(str(stub_so), mode=ctypes.RTLD_GLOBAL)
    stub.stub_pin.restype = ctypes.c_void_p
    stub.stub_pin.argtypes = [ctypes.c_char_p]
    stub.stub_time_inverse.restype = ctypes.c_double
    stub.stub_time_inverse.argtypes = [
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.c_void_p,
        ctypes.c_void_p,
    ]
    stub.stub_time_forward.restype = ctypes.c_double
    stub.stub_time_forward.argtypes = stub.stub_time_inverse.argtypes
    lib = ctypes.CDLL(so, mode=ctypes.RTLD_GLOBAL)
    rc = lib.rtapi_app_main()
    if rc != 0:
        raise RuntimeError(f"genhexkins rtapi_app_main returned {rc}")
    shutil.rmtree(tmp, ignore_errors=True)
    k = Genhexkins(lib, stub, so)
    # switchkins starts the first forward kinematics after a switch from its last pose (all
    # zeros at load), whatever the caller passes: spend that call here
    k.fk(k.ik([0.0, 0.0, 25.0, 0.0, 0.0, 0.0]), [0.0, 0.0, 25.0, 0.0, 0.0, 0.0])
    return k
