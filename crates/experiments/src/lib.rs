//! The paper's experiments: scenarios, runs, metrics, figures, report.
#![deny(missing_docs)]

pub mod analysis;
pub mod metrics;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod runs;
