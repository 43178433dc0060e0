//! The machines that come with the library, by name: the paper's (`"ingersoll"`, built by
//! [`Machine::ingersoll`]) and complete machine files of other designs, embedded in the
//! library so that they are there wherever it is installed (`machines/*.toml` in this crate).

use crate::error::{HexaError, Result};
use crate::model::machine::{JointCode, Machine};

/// The example machine files: name and TOML text.
const FILES: [(&str, &str); 1] = [("desk", include_str!("../../machines/desk.toml"))];

/// The names [`example`] knows: `"ingersoll"` (the paper's machine, S-S struts), and
/// `"desk"` (a desk-size Z-up 6-6 hexapod in roll-pitch-yaw, with every table).
pub const EXAMPLES: [&str; 2] = ["ingersoll", "desk"];

/// The example machine `name` (one of [`EXAMPLES`]).
pub fn example(name: &str) -> Result<Machine> {
    if name == "ingersoll" {
        return Ok(Machine::ingersoll(JointCode::SS));
    }
    match FILES.iter().find(|(n, _)| *n == name) {
        Some((_, text)) => Machine::from_toml_str(text),
        None => Err(HexaError::InvalidArgument {
            argument: "name",
            message: format!(
                "no example machine {name:?}; the examples are {}",
                EXAMPLES.map(|n| format!("{n:?}")).join(", ")
            ),
        }),
    }
}

/// The machine file of example `name`, as shipped (comments included), or `None` for the
/// built-in `"ingersoll"` and unknown names.
pub fn example_file(name: &str) -> Option<&'static str> {
    FILES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The machine file of example `name` as text: the shipped file with its comments, or, for
/// the built-in `"ingersoll"`, the file it writes.
pub fn example_toml(name: &str) -> Result<String> {
    match example_file(name) {
        Some(text) => Ok(text.to_owned()),
        None => example(name)?.to_toml_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_example_loads_and_unknown_names_are_refused() {
        for name in EXAMPLES {
            let m = example(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(crate::model::rules::warnings(&m).is_empty(), "{name}");
            assert_eq!(example_file(name).is_some(), name != "ingersoll");
        }
        assert_eq!(example("desk").unwrap().name(), "desk");
        for name in EXAMPLES {
            let text = example_toml(name).unwrap();
            assert_eq!(
                Machine::from_toml_str(&text).unwrap(),
                example(name).unwrap()
            );
        }
        assert!(example_toml("nope").is_err());
        let err = example("nope").unwrap_err().to_string();
        assert!(err.contains("\"ingersoll\", \"desk\""), "{err}");
    }
}
