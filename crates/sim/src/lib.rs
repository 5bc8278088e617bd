//! Flexible-joint robot simulator.
