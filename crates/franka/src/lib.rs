//! A virtual Franka Research 3 that libfranka clients drive over FCI
//! (protocol version 10): the project's flexible-joint simulator with the
//! robot's own joint torque loop (3) and internal gravity compensation,
//! behind the TCP service and the 1 kHz UDP state/command loop.
//!
//! - [`plant`]: the adapter to the simulator (the only module that names it).
//! - [`robot`]: the robot's behaviour per cycle: motions, reflexes, state.
//! - [`server`]: sockets, the real-time and lockstep loops, fault injection.
//! - [`rt`]: real-time priority and locked memory, where permitted.
//!
//! And the client side, a controller of the project on a Franka arm (real
//! or virtual):
//! - [`driver`]: [`FrankaRobot`], the robot side of the controller
//!   interface (state → `Input`, `Output` → command, gravity, limits).
//! - [`run`]: `impedance run franka`: set-up, the 1 kHz loop, watchdog,
//!   smooth stop, CSV and `summary.json`.
//! - [`ring`]: the lock-free ring from the loop to the log writer.
//! - [`bench`]: `impedance bench franka`.
#![deny(missing_docs)]

pub mod bench;
pub mod driver;
pub mod plant;
pub mod ring;
pub mod robot;
pub mod rt;
pub mod run;
pub mod server;

pub use driver::FrankaRobot;

pub use plant::{FlexiblePlant, PlantError};
pub use robot::VirtualRobot;
pub use server::{serve, Clock, ServeError, Server, ServerConfig};
