# SPDX-License-Identifier: GPL-2.0-or-later
# LinuxCNC kinematics module hexakins (integrations/linuxcnc/, GPL-2.0-or-later), included
# by the top Makefile.
#
#   make linuxcnc       install linuxcnc-uspace and linuxcnc-uspace-dev when halcompile is
#                       missing (apt-get, ~2 min), build the core's C ABI as a static library
#                       with panic = "abort" (cargo --profile rt), build hexakins.so and
#                       install it into LinuxCNC's module directory (/usr/lib/linuxcnc/modules:
#                       rtapi_app loads modules from there only)
#   make linuxcnc-test  (a) compare_kins: genhexkins.so and hexakins.so side by side on 1,000
#                       poses (IK to 1e-12 in, FK to 1e-9), with iterations and ns per call;
#                       (b) LinuxCNC's hexapod sim config run headless once with each module:
#                       joint commands of every servo cycle equal to 1e-9 in

# Included by the top Makefile; its default goal is left alone wherever this is included.
LINUXCNC_SAVED_GOAL := $(.DEFAULT_GOAL)

LINUXCNC_DIR := integrations/linuxcnc
LINUXCNC_WORK := target/linuxcnc
LINUXCNC_PACKAGES := linuxcnc-uspace linuxcnc-uspace-dev
# root needs no sudo (CI); anyone else installs the packages and the module with it.
LINUXCNC_SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
LINUXCNC_RTLIB = $(shell sed -n 's/^RTLIBDIR := //p' "$$(halcompile --print-modinc)" | tail -1)

.PHONY: linuxcnc linuxcnc-deps linuxcnc-test linuxcnc-test-kins linuxcnc-test-sim

linuxcnc-deps:
	@command -v halcompile > /dev/null || { \
		echo "make linuxcnc: installing $(LINUXCNC_PACKAGES)"; \
		$(LINUXCNC_SUDO) apt-get install -y --no-install-recommends $(LINUXCNC_PACKAGES) \
		|| { $(LINUXCNC_SUDO) apt-get update \
			&& $(LINUXCNC_SUDO) apt-get install -y --no-install-recommends $(LINUXCNC_PACKAGES); }; }

linuxcnc: linuxcnc-deps
	cargo build -p hexa-ffi --profile rt
	cp target/rt/libhexa_ffi.a $(LINUXCNC_DIR)/libhexa_ffi.a
	$(MAKE) -C $(LINUXCNC_DIR) modules
	$(LINUXCNC_SUDO) install -m 644 $(LINUXCNC_DIR)/hexakins.so $(LINUXCNC_RTLIB)/hexakins.so
	@echo "make linuxcnc: installed $(LINUXCNC_RTLIB)/hexakins.so"

linuxcnc-test: linuxcnc-test-kins linuxcnc-test-sim

$(LINUXCNC_WORK)/compare_kins: $(LINUXCNC_DIR)/test/compare_kins.c | linuxcnc-deps
	mkdir -p $(LINUXCNC_WORK)
	cc -O2 -Wall -Wextra -Werror -DULAPI -I/usr/include/linuxcnc -rdynamic -o $@ $< -ldl -lm

# The copy: dlopen loads one path once, and the machine= run needs a second instance.
linuxcnc-test-kins: linuxcnc $(LINUXCNC_WORK)/compare_kins
	cp $(LINUXCNC_DIR)/hexakins.so $(LINUXCNC_WORK)/hexakins_copy.so
	$(LINUXCNC_WORK)/compare_kins $(LINUXCNC_RTLIB)/genhexkins.so $(LINUXCNC_DIR)/hexakins.so \
		$(LINUXCNC_WORK)/hexakins_copy.so $(LINUXCNC_DIR)/test/genhexkins_default.toml
	sed 's/^orientation = "xyz"/orientation = "zxz"/' $(LINUXCNC_DIR)/test/genhexkins_default.toml \
		> $(LINUXCNC_WORK)/zxz.toml
	grep -q '^orientation = "zxz"' $(LINUXCNC_WORK)/zxz.toml
	$(LINUXCNC_WORK)/compare_kins --refuses $(LINUXCNC_DIR)/hexakins.so $(LINUXCNC_WORK)/zxz.toml
	$(LINUXCNC_WORK)/compare_kins --refuses $(LINUXCNC_DIR)/hexakins.so $(LINUXCNC_WORK)/none.toml

linuxcnc-test-sim: linuxcnc
	rm -rf $(LINUXCNC_WORK)/sim
	$(LINUXCNC_DIR)/test/sim/run_sim.sh genhexkins $(LINUXCNC_WORK)/sim
	$(LINUXCNC_DIR)/test/sim/run_sim.sh hexakins $(LINUXCNC_WORK)/sim
	/usr/bin/python3 $(LINUXCNC_DIR)/test/sim/compare_runs.py \
		$(LINUXCNC_WORK)/sim/genhexkins.log $(LINUXCNC_WORK)/sim/hexakins.log

.DEFAULT_GOAL := $(LINUXCNC_SAVED_GOAL)
