# The no_std core (issue 17): hexa-core without its default feature `std` builds and is
# clippy-clean, so a change that needs std on a per-call path fails `make lint`. Without
# an embedded target installed (`rustup target list --installed`) the host build is the check.
.PHONY: lint-core

CORE_NO_STD_TARGETS := $(filter thumbv7em-none-eabihf,$(shell rustup target list --installed 2>/dev/null))

lint-core:
	cargo build -p hexa-core --no-default-features
	cargo clippy -p hexa-core --no-default-features -- -D warnings
	$(foreach t,$(CORE_NO_STD_TARGETS),cargo build -p hexa-core --no-default-features --target $(t) &&) true
