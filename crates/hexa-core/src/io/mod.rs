//! Layer 8, the machine file (TOML; every key in docs/machine-file.md): its serde schema and
//! its conversion to and from `Machine` ([`machine_file`]), and the built-in machines by name
//! ([`examples`]).

pub mod examples;
pub mod machine_file;
