# make compare: hexapod against Pinocchio (closed-loop constraintDynamics: FD, ID), MuJoCo
# (one RK4 step, the constraint error it leaves) and LinuxCNC's genhexkins (IK, FK), from the
# same states in one run (benches/compare.py). Pinocchio (PyPI `pin`) and MuJoCo are
# installed into .venv for this target only; `make test` runs without them (their tests in
# tests/test_compare_models.py skip). genhexkins is used when linuxcnc-uspace is installed.
# COMPARE_ARGS passes options: `make compare COMPARE_ARGS=--quick`.

COMPARE_DEPS := "pin==4.1.0" "mujoco==4.1.0"
COMPARE_ARGS ?= --json out/compare.json

.PHONY: compare

$(VENV)/.compare-deps: $(VENV)/.test-deps mk/compare.mk
	$(VPY) -m pip install --quiet $(COMPARE_DEPS)
	touch $@

compare: build $(VENV)/.compare-deps
	$(VPY) benches/compare.py $(COMPARE_ARGS)
