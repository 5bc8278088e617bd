//! Cartesian impedance control of redundant, flexible-joint arms: the
//! joint torque loop (3), the passive (19)–(20), inertia-shaping (13) and
//! basic impedance laws, null-space stiffness (14) with the projections N1
//! (15), N2 (17) and N3 (18), and the constant, factorization (27) and
//! double-diagonalization (28) damping designs, with quaternion or
//! roll-pitch-yaw orientation errors, singularity softening, torque and
//! torque-rate limits and smooth changes of setpoint and gains.
//!
//! - [`torque`] and [`friction`]: the joint torque loop (3) with motor
//!   friction compensation (feed-forward or observer);
//! - [`controller`]: the [`Controller`] trait with its [`Input`] and
//!   [`Output`], which the simulator, a robot driver and the bindings drive;
//! - [`robot`]: the robot parameters ([`RobotParams`]), the reduced inertia
//!   (4) and the robot file;
//! - [`impedance`]: the impedance controller, one file per part of the
//!   paper; [`pd`]: a gravity PD; [`factory`]: both from TOML;
//! - [`dynamic`]: [`DynModel`] and [`DynController`] for any number of
//!   joints from 1 to [`MAX_DOF`], on slices.
//!
//! Equation numbers are those of Albu-Schäffer, Ott, Frese, Hirzinger,
//! *Cartesian Impedance Control of Redundant Robots: Recent Results with the
//! DLR-Light-Weight-Arms*, ICRA 2003.
#![deny(missing_docs)]

pub mod config;
pub mod controller;
pub mod damping;
pub mod dof;
pub mod dynamic;
pub mod factory;
pub mod friction;
pub mod impedance;
pub mod linalg;
pub mod orientation;
pub mod pd;
pub mod robot;
pub mod tolerances;
pub mod torque;

pub use config::{CartesianLaw, ConfigError, ControllerConfig, Projection, Settings};
pub use controller::{Controller, Diagnostics, Input, Output};
pub use damping::{DampingDesign, DesignError};
pub use dof::MAX_DOF;
pub use dynamic::{DofVisitor, DynController, DynError, DynModel, DynRobot};
pub use factory::{
    AnyCommand, AnyController, AnyFactory, BuildContext, ControllerFactory, GravityPdFactory,
    ImpedanceFactory,
};
pub use friction::{FrictionCompensation, FrictionCompensationParams, TorqueLoopInput};
pub use impedance::{ImpedanceCommand, ImpedanceController};
pub use orientation::OrientationCoordinates;
pub use pd::{GravityPd, PdCommand, PdGains};
pub use robot::{load_robot, reduced_inertia, robot_dof, Robot, RobotError, RobotParams};
pub use torque::JointTorqueController;

/// The Rust examples of the repository's README, compiled and run as tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeExamples;
