//! Cartesian impedance control of redundant, flexible-joint arms: the
//! joint torque loop (3), the passive (19)–(20), inertia-shaping (13) and
//! basic impedance laws, null-space stiffness (14) with the projections N1
//! (15), N2 (17) and N3 (18), and the constant, factorization (27) and
//! double-diagonalization (28) damping designs, with quaternion or
//! roll-pitch-yaw orientation errors, singularity softening, torque and
//! torque-rate limits and smooth changes of setpoint and gains.
//!
//! Equation numbers are those of Albu-Schäffer, Ott, Frese, Hirzinger,
//! *Cartesian Impedance Control of Redundant Robots: Recent Results with the
//! DLR-Light-Weight-Arms*, ICRA 2003.
#![deny(missing_docs)]

pub mod bench;
pub mod config;
pub mod damping;
pub mod impedance;
pub mod linalg;
pub mod orientation;
pub mod torque;

pub use config::{CartesianLaw, ConfigError, ControllerConfig, Projection, Settings};
pub use damping::{DampingDesign, DesignError};
pub use impedance::{Diagnostics, ImpedanceController, Input, Output};
pub use orientation::OrientationError;
pub use torque::JointTorqueController;
