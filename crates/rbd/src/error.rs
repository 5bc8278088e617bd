//! Error types of the dynamics core.

use thiserror::Error;

/// A chain description that cannot become a [`crate::Model`].
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// The chain has a different number of joints than the model type.
    #[error("the chain has {found} joints, the model expects {expected}")]
    DofMismatch {
        /// `N` of the model type.
        expected: usize,
        /// Joints in the description.
        found: usize,
    },
    /// A NaN or infinity where a finite number is required.
    #[error("non-finite number in {element}")]
    NonFinite {
        /// The element holding it.
        element: String,
    },
    /// A joint axis of zero or non-finite length.
    #[error("joint `{joint}` has an invalid axis {axis:?}")]
    BadAxis {
        /// Joint name.
        joint: String,
        /// The axis as given.
        axis: [f64; 3],
    },
    /// Negative mass.
    #[error("{body} has negative mass {mass}")]
    NegativeMass {
        /// The body.
        body: String,
        /// The mass, kg.
        mass: f64,
    },
    /// A rotational inertia with a negative eigenvalue.
    #[error("{body} has an inertia that is not positive (smallest eigenvalue {min_eigenvalue:e} kg m^2)")]
    InertiaNotPositive {
        /// The body.
        body: String,
        /// Smallest eigenvalue of the inertia about the centre of mass.
        min_eigenvalue: f64,
    },
    /// A frame attached to a body that does not exist.
    #[error("frame `{frame}` refers to body {body}, which does not exist")]
    BadFrameBody {
        /// Frame name.
        frame: String,
        /// Body index.
        body: usize,
    },
    /// A frame name that the model does not have.
    #[error("unknown frame `{name}`")]
    UnknownFrame {
        /// The name asked for.
        name: String,
    },
}

/// A numerical failure of an algorithm (a singular matrix).
#[derive(Debug, Error, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum DynamicsError {
    /// The joint-space inertia matrix is not positive definite (a massless
    /// chain end, or invalid input).
    #[error("the joint-space inertia matrix is not positive definite")]
    MassNotPositiveDefinite,
    /// `J M⁻¹ Jᵀ` is singular: the Jacobian has lost rank.
    #[error("J M^-1 J^T is singular (the Jacobian has lost rank)")]
    SingularJacobian,
}
