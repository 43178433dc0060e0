"""The models behind `make compare` (benches/compare.py): hexapod's machine rebuilt as a
closed-loop Pinocchio model and as a MuJoCo model, a ctypes loader for LinuxCNC's genhexkins,
and the exact maps between their coordinates and hexapod's (`rates`, `struts`)."""
