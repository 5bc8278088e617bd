//! Cartesian impedance control of redundant, flexible-joint arms.
#![deny(missing_docs)]

pub mod torque;

pub use torque::JointTorqueController;
