//! The checked-in header `include/hexa.h` is what cbindgen makes of the sources today: a
//! changed signature that is not in the header fails here, naming the command that
//! refreshes it.

// A test reports by panicking; the crate denies it in the library's own code only.
#![allow(clippy::panic)]

use std::path::Path;

#[test]
fn checked_in_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml"))
        .unwrap_or_else(|e| panic!("cbindgen.toml: {e}"));
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .unwrap_or_else(|e| panic!("cbindgen: {e}"));
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let path = dir.join("include/hexa.h");
    if std::env::var_os("HEXA_FFI_WRITE_HEADER").is_some() {
        std::fs::write(&path, &fresh).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        return;
    }
    let current = std::fs::read(&path).unwrap_or_default();
    assert!(
        current == fresh,
        "{} is stale (or missing): regenerate it with `make ffi-header` (that is, \
         HEXA_FFI_WRITE_HEADER=1 cargo test -p hexa-ffi --test header) and commit it",
        path.display()
    );
}
