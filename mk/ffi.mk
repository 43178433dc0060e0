# The C ABI (crates/hexa-ffi, docs/c-api.md):
#
#   make ffi         libhexa_ffi.so and libhexa_ffi.a in target/release/ (a panic is an
#                    error code), and the real-time staticlib in target/rt/ (profile `rt`:
#                    panic = "abort"), the one LinuxCNC links
#   make ffi-header  regenerate crates/hexa-ffi/include/hexa.h with cbindgen (commit it)
#   make ffi-test    the crate's Rust tests (the header is current, no allocation on the
#                    per-call paths, one code per core error), then tests/test_ffi.py: the C
#                    program against the Python API's values and every status code, the
#                    header as C++17, the manual's example linked statically

.PHONY: ffi ffi-header ffi-test

ffi:
	cargo build -p hexa-ffi --release
	cargo build -p hexa-ffi --profile rt

ffi-header:
	HEXA_FFI_WRITE_HEADER=1 cargo test -q -p hexa-ffi --test header

ffi-test: build
	cargo test -p hexa-ffi
	cargo build -p hexa-ffi --features test-panic
	$(VPY) -m pytest -q tests/test_ffi.py
