# hexapod: one entry point for developers and CI (`.ci/run` calls `make lint test`).
#
#   make test    build the extension (release) into .venv, then cargo test + pytest; the
#                same cases on every run (hypothesis derandomized, without an example
#                database; proptest from a fixed seed, in .cargo/config.toml)
#   make fuzz    the property tests with new random cases, once per seed, 10 random seeds
#                (each printed first): hypothesis's profile `fuzz` (ten times the examples)
#                and proptest with PROPTEST_CASES=1024; replay a failure with
#                `make fuzz SEEDS=<seed>`, change the count with FUZZ_RUNS=<n> (a few minutes)
#   make demo    the paper's examples (python -m hexapod.demo), then the Fig. 8 and Fig. 10
#                studies into out/fig8 and out/fig10
#   make lint    rustfmt, clippy, rustdoc (no broken links), ruff, mypy --strict, stubtest;
#                hexa-core without std (lint-core, mk/core.mk)
#   make compare hexapod against Pinocchio, MuJoCo and genhexkins from the same states
#                (installs pin and mujoco into .venv; mk/compare.mk)
#   make linuxcnc, linuxcnc-test  the LinuxCNC kinematics module hexakins, built, installed
#                and compared with genhexkins (integrations/linuxcnc/linuxcnc.mk)
#   make ffi-test  the C ABI's tests (also part of make test; mk/ffi.mk)
#   make fmt     format Rust and Python sources
#   make bench   criterion benches of hexa-core, the Python call overhead, oracle vs Rust
#   make soak    10^7 batch evaluations, then 10^7 single Python calls, across 4 threads:
#                no error, no RSS growth, same checksums (about a minute)
#   make pictures  redraw the pictures of the README and docs/ into docs/img/
#   make rt-report the latency of every per-call C function over 10^6 calls on a pinned
#                thread (p50, p99.9, max), written into BENCHMARKS.md (about a minute)
#
# Needs only cargo and Python 3.11 with pip; everything else goes into .venv.

PYTHON ?= python3.11
VENV := .venv
VPY := $(VENV)/bin/python
# Every cargo invocation (maturin's too) sees the same interpreter, so pyo3's build
# configuration is not recomputed between clippy and the extension build.
export PYO3_PYTHON := $(abspath $(VPY))
export VIRTUAL_ENV := $(abspath $(VENV))

TEST_DEPS := "maturin>=1.9.4,<2" "numpy>=1.26" "pytest>=8" "pytest-timeout>=2.3" "hypothesis>=6.100" "scipy>=1.11" \
	"dask[distributed]>=2024.1"
LINT_DEPS := "ruff>=0.6" "mypy>=1.11"
# The optional extra `plot`, for the demo only: `make test` and `make lint` run without it.
DEMO_DEPS := "matplotlib>=3.8"
DEMO_OUT := out/fig8
DEMO_OUT_10 := out/fig10

RUST_SOURCES := $(shell find crates -name '*.rs' -o -name Cargo.toml) Cargo.toml Cargo.lock
PY_SOURCES := $(shell find python -name '*.py' -o -name '*.pyi') pyproject.toml

.PHONY: all test fuzz demo lint fmt bench soak pictures build clean rt-report

all: test

$(VPY):
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip

$(VENV)/.test-deps: $(VPY) Makefile
	$(VPY) -m pip install --quiet $(TEST_DEPS)
	touch $@

$(VENV)/.lint-deps: $(VENV)/.test-deps
	$(VPY) -m pip install --quiet $(LINT_DEPS)
	touch $@

$(VENV)/.demo-deps: $(VPY) Makefile
	$(VPY) -m pip install --quiet $(DEMO_DEPS)
	touch $@

# The extension, built in release mode and installed into .venv as an editable package
# (the compiled module lands in python/hexapod/, the Python sources are used in place).
$(VENV)/.built: $(VENV)/.test-deps $(RUST_SOURCES) $(PY_SOURCES)
	$(VENV)/bin/maturin develop --release --quiet
	touch $@

build: $(VENV)/.built

test: build
	cargo test -p hexa-core
	cargo test --release -p hexa-core --lib every_instruction_set_gives_the_same_bits
	cargo test -p hexa-ffi
	cargo test -p hexa-py --lib
	$(VPY) -m pytest

FUZZ_RUNS ?= 10
SEEDS ?=
PROPTEST_FUZZ_CASES ?= 1024
fuzz: build
	@seeds="$(SEEDS)"; \
	if [ -z "$$seeds" ]; then \
		seeds=$$(for i in $$(seq $(FUZZ_RUNS)); do od -An -N4 -tu4 /dev/urandom; done); \
	fi; \
	for seed in $$seeds; do \
		echo "make fuzz: seed $$seed (replay: make fuzz SEEDS=$$seed)"; \
		HYPOTHESIS_PROFILE=fuzz $(VPY) -m pytest -q -m hypothesis --hypothesis-seed=$$seed \
			&& PROPTEST_RNG_SEED=$$seed PROPTEST_CASES=$(PROPTEST_FUZZ_CASES) \
				cargo test -q -p hexa-core --lib \
			|| { echo "make fuzz: FAILED with seed $$seed"; exit 1; }; \
	done; \
	echo "make fuzz: clean with seeds" $$seeds

demo: build $(VENV)/.demo-deps
	$(VPY) -m hexapod.demo
	@echo
	$(VPY) -m hexapod study circle --out $(DEMO_OUT)
	@echo
	@echo "make demo: the Fig. 8 study (section 9.1) is in $(DEMO_OUT)/:"
	@echo "  $(DEMO_OUT)/fig8.png  the five strut force components of each strut over t"
	@echo "  $(DEMO_OUT)/fig8.csv  t, the components, F, tau_m, i, v, l, ldot, lddot per strut"
	@echo
	$(VPY) -m hexapod study friction --out $(DEMO_OUT_10)
	@echo
	@echo "make demo: the Fig. 10 study (section 10.1) is in $(DEMO_OUT_10)/:"
	@echo "  $(DEMO_OUT_10)/fig10.png  each strut's force, frictionless and with joint friction"
	@echo "  $(DEMO_OUT_10)/fig10.csv  t, angle, F0, F, their difference, ldot, friction power"

soak: build
	$(VPY) benches/soak.py

# The pictures the README and docs/ show, each from the command a user would run; the CSV
# files beside them are not kept.
IMG := docs/img
pictures: build $(VENV)/.demo-deps
	mkdir -p $(IMG)
	$(VPY) -m hexapod study circle --out $(IMG)/tmp > /dev/null
	$(VPY) -m hexapod study friction --out $(IMG)/tmp > /dev/null
	mv $(IMG)/tmp/fig8.png $(IMG)/tmp/fig10.png $(IMG)/
	$(VPY) -m hexapod workspace --machine desk --out $(IMG)/tmp > /dev/null
	mv $(IMG)/tmp/workspace.png $(IMG)/workspace.png
	$(VPY) -m hexapod draw --trajectory circle --color force --out $(IMG)/tmp/machine.png > /dev/null
	mv $(IMG)/tmp/machine.png $(IMG)/machine.png
	rm -r $(IMG)/tmp

lint: build $(VENV)/.lint-deps lint-core
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
	cargo clippy -p hexa-ffi --all-targets --features test-panic -- -D warnings
	RUSTDOCFLAGS="-D warnings" cargo doc -p hexa-core --no-deps --quiet
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy python/hexapod
	$(VPY) -m mypy.stubtest hexapod._core --allowlist stubtest-allowlist.txt

fmt: $(VENV)/.lint-deps
	cargo fmt --all
	$(VENV)/bin/ruff check --select I --fix .
	$(VENV)/bin/ruff format .

bench: build
	cargo bench -p hexa-core
	$(VPY) benches/python_overhead.py
	$(VPY) benches/oracle_vs_rust.py
	$(VPY) benches/simulate_vs_python.py
	$(VPY) benches/sim_inputs.py
	$(VPY) benches/closed_loop.py
	$(VPY) benches/batch.py

# The staticlib LinuxCNC links (panic = "abort"), timed from C; the table replaces the one
# between the rt-report markers of BENCHMARKS.md.
RT_CALLS ?= 1000000
rt-report:
	cargo build -p hexa-ffi --profile rt
	mkdir -p out
	cc -O2 -std=c11 -Wall -Wextra -Werror -Icrates/hexa-ffi/include benches/rt/rt_report.c \
		target/rt/libhexa_ffi.a -lm -lpthread -ldl -o out/rt_report
	out/rt_report $(RT_CALLS) > out/rt-report.md
	cat out/rt-report.md
	python3 benches/rt/splice.py BENCHMARKS.md out/rt-report.md

clean:
	cargo clean
	rm -rf $(VENV) python/hexapod/*.so out

# Targets of the C ABI, the no_std core, LinuxCNC and the comparisons, each in its own file.
include mk/ffi.mk
include mk/core.mk
include integrations/linuxcnc/linuxcnc.mk
include mk/compare.mk
