# SPDX-License-Identifier: GPL-2.0-or-later
# hexakins.so, the LinuxCNC kinematics module: hexakins_glue.c linked with the Rust core's
# C ABI as a static library built with panic = "abort" (`cargo build -p hexa-ffi --profile
# rt`). Use it through linuxcnc.mk (`make linuxcnc` at the top of the project), which puts
# libhexa_ffi.a here first. LinuxCNC's Makefile.modinc (from linuxcnc-uspace-dev) does the
# rest: `make modules` builds hexakins.so, `make install` copies it into LinuxCNC's module
# directory.

obj-m += hexakins.o
hexakins-objs := hexakins_glue.o libhexa_ffi.a

include $(shell halcompile --print-modinc)

# hexa.h, the header of the C ABI.
HEXA_INCLUDE ?= ../../crates/hexa-ffi/include
EXTRA_CFLAGS += -I$(HEXA_INCLUDE) -Wall -Wextra -Werror

hexakins_glue.o: hexakins_glue.c $(wildcard $(HEXA_INCLUDE)/hexa.h)
