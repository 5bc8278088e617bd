//! Exit codes, and the class of an error that decides its code.
//!
//! | code | meaning |
//! | --- | --- |
//! | 0 | success, and a closed stdout pipe (`impedance … \| head`): the reader has what it wanted |
//! | 1 | failure at run time: an output (stdout or a file) could not be written, a simulation went non-finite |
//! | 2 | bad input: a file, key or value that cannot be used (named in the message), inputs whose results overflow, wrong arguments |
//!
//! An error carries its class in one of two ways: a [`Classified`] layer
//! put on it where the class is known (writing stdout, a failed run), or
//! the variant of a library error that says it ([`SimError::is_input`],
//! also inside [`ReproduceError::Sim`]; [`ReproduceError::Output`]). Everything else is bad
//! input: loading and checking inputs is what most errors are about.

use std::fmt;

use impedance_experiments::reproduce::ReproduceError;
use impedance_sim::SimError;

/// What an error means for the exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// The input cannot be used: exit 2.
    BadInput,
    /// The input was fine but running failed: exit 1.
    Failure,
    /// The reader of stdout went away: exit 0, no message.
    ClosedPipe,
}

impl Class {
    /// The process exit code.
    pub fn code(self) -> u8 {
        match self {
            Class::ClosedPipe => 0,
            Class::Failure => 1,
            Class::BadInput => 2,
        }
    }
}

/// An error with its class.
#[derive(Debug)]
pub struct Classified {
    /// The class.
    pub class: Class,
    /// The error.
    pub error: anyhow::Error,
}

impl fmt::Display for Classified {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&message(&self.error))
    }
}

/// The error and its causes joined by `: `, leaving out a cause whose text
/// the message already ends with (an error that prints its source, as the
/// simulator's controller errors do, would otherwise say it twice).
pub fn message(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.is_empty() {
            text = part;
        } else if !text.ends_with(&part) {
            text.push_str(": ");
            text.push_str(&part);
        }
    }
    text
}

impl std::error::Error for Classified {}

/// Marks `error` as a failure at run time (exit 1).
pub fn failure(error: impl Into<anyhow::Error>) -> anyhow::Error {
    anyhow::Error::new(Classified {
        class: Class::Failure,
        error: error.into(),
    })
}

/// Marks `error` as bad input (exit 2), whatever the library error inside says.
pub fn bad_input(error: impl Into<anyhow::Error>) -> anyhow::Error {
    anyhow::Error::new(Classified {
        class: Class::BadInput,
        error: error.into(),
    })
}

/// The class of a simulator error: reading or checking the inputs is bad
/// input; a run that went non-finite or an output that cannot be written
/// is a failure ([`SimError::is_input`]).
fn sim_class(e: &SimError) -> Class {
    if e.is_input() {
        Class::BadInput
    } else {
        Class::Failure
    }
}

/// The class of `error`: the outermost [`Classified`] layer or classifying
/// library error in its chain, else [`Class::BadInput`].
pub fn class_of(error: &anyhow::Error) -> Class {
    for cause in error.chain() {
        if let Some(c) = cause.downcast_ref::<Classified>() {
            return c.class;
        }
        if let Some(e) = cause.downcast_ref::<SimError>() {
            return sim_class(e);
        }
        if let Some(e) = cause.downcast_ref::<ReproduceError>() {
            return match e {
                ReproduceError::Output { .. } => Class::Failure,
                ReproduceError::Sim { error, .. } => sim_class(error),
                _ => Class::BadInput,
            };
        }
    }
    Class::BadInput
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn the_outermost_class_wins_and_context_keeps_it() {
        let e = failure(anyhow::anyhow!("disk full"));
        assert_eq!(class_of(&e), Class::Failure);
        let e = Err::<(), _>(e)
            .context("writing out.csv")
            .expect_err("an error");
        assert_eq!(class_of(&e), Class::Failure);
        assert_eq!(format!("{e:#}"), "writing out.csv: disk full");
        assert_eq!(class_of(&bad_input(e)), Class::BadInput);
        assert_eq!(class_of(&anyhow::anyhow!("no such key")), Class::BadInput);
    }

    #[test]
    fn a_cause_the_message_already_holds_is_said_once() {
        #[derive(Debug)]
        struct Inner;
        impl fmt::Display for Inner {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("missing field `stiffness`")
            }
        }
        impl std::error::Error for Inner {}
        #[derive(Debug)]
        struct Outer(Inner);
        impl fmt::Display for Outer {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a.toml: `controller`: {}", self.0)
            }
        }
        impl std::error::Error for Outer {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        let e = bad_input(Outer(Inner));
        assert_eq!(
            message(&e),
            "a.toml: `controller`: missing field `stiffness`"
        );
        let e = Err::<(), _>(anyhow::Error::new(Outer(Inner)))
            .context("loading")
            .expect_err("an error");
        assert_eq!(
            message(&e),
            "loading: a.toml: `controller`: missing field `stiffness`"
        );
    }

    #[test]
    fn library_errors_carry_their_class() {
        let run = SimError::NonFinite {
            t: 1.0,
            step: 10,
            what: "q",
        };
        assert_eq!(class_of(&anyhow::Error::new(run)), Class::Failure);
        let invalid = SimError::invalid("a.toml", "duration", "must be positive");
        assert_eq!(class_of(&anyhow::Error::new(invalid)), Class::BadInput);
        let out = ReproduceError::Output {
            path: "out/fig3.png".into(),
            message: "No space left on device".into(),
        };
        assert_eq!(class_of(&anyhow::Error::new(out)), Class::Failure);
        // Reading an input is bad input, writing an output a failure.
        let read = SimError::Io {
            path: "a.toml".into(),
            message: "No such file or directory".into(),
        };
        assert_eq!(class_of(&anyhow::Error::new(read)), Class::BadInput);
        let write = SimError::Output {
            path: "out/a.csv".into(),
            message: "No space left on device".into(),
        };
        assert_eq!(class_of(&anyhow::Error::new(write)), Class::Failure);
        // A run of the reproduction keeps the simulator's class.
        let run = ReproduceError::Sim {
            name: "nullspace".into(),
            error: Box::new(SimError::NonFinite {
                t: 1.0,
                step: 10,
                what: "q",
            }),
        };
        assert_eq!(class_of(&anyhow::Error::new(run)), Class::Failure);
        let bad = ReproduceError::Sim {
            name: "nullspace".into(),
            error: Box::new(SimError::invalid("a.toml", "duration", "must be positive")),
        };
        assert_eq!(class_of(&anyhow::Error::new(bad)), Class::BadInput);
    }
}
