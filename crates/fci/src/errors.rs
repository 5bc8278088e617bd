//! The error and reflex flags of [`RobotState`](crate::RobotState):
//! `errors` (the errors active now; libfranka's `current_errors`) and
//! `reflex_reason` (what aborted the last motion; libfranka's
//! `last_motion_errors`). 41 flags, one byte each, in the order below.

/// Declares [`ErrorFlag`] from one list, in index order: each variant
/// with the name libfranka prints for it.
macro_rules! error_flags {
    ($($flag:ident => $name:literal,)*) => {
        /// One flag, by its index in the arrays. Names are those libfranka prints.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u8)]
        #[allow(missing_docs)]
        pub enum ErrorFlag {
            $($flag,)*
        }

        impl ErrorFlag {
            /// Every flag in index order.
            pub const ALL: [ErrorFlag; Self::COUNT] = [$(ErrorFlag::$flag,)*];

            /// The name libfranka prints for the flag.
            pub fn name(self) -> &'static str {
                match self {
                    $(ErrorFlag::$flag => $name,)*
                }
            }
        }
    };
}

error_flags! {
    JointPositionLimitsViolation => "joint_position_limits_violation",
    CartesianPositionLimitsViolation => "cartesian_position_limits_violation",
    SelfCollisionAvoidanceViolation => "self_collision_avoidance_violation",
    JointVelocityViolation => "joint_velocity_violation",
    CartesianVelocityViolation => "cartesian_velocity_violation",
    ForceControlSafetyViolation => "force_control_safety_violation",
    JointReflex => "joint_reflex",
    CartesianReflex => "cartesian_reflex",
    MaxGoalPoseDeviationViolation => "max_goal_pose_deviation_violation",
    MaxPathPoseDeviationViolation => "max_path_pose_deviation_violation",
    CartesianVelocityProfileSafetyViolation => "cartesian_velocity_profile_safety_violation",
    JointPositionMotionGeneratorStartPoseInvalid => "joint_position_motion_generator_start_pose_invalid",
    JointMotionGeneratorPositionLimitsViolation => "joint_motion_generator_position_limits_violation",
    JointMotionGeneratorVelocityLimitsViolation => "joint_motion_generator_velocity_limits_violation",
    JointMotionGeneratorVelocityDiscontinuity => "joint_motion_generator_velocity_discontinuity",
    JointMotionGeneratorAccelerationDiscontinuity => "joint_motion_generator_acceleration_discontinuity",
    CartesianPositionMotionGeneratorStartPoseInvalid => "cartesian_position_motion_generator_start_pose_invalid",
    CartesianMotionGeneratorElbowLimitViolation => "cartesian_motion_generator_elbow_limit_violation",
    CartesianMotionGeneratorVelocityLimitsViolation => "cartesian_motion_generator_velocity_limits_violation",
    CartesianMotionGeneratorVelocityDiscontinuity => "cartesian_motion_generator_velocity_discontinuity",
    CartesianMotionGeneratorAccelerationDiscontinuity => "cartesian_motion_generator_acceleration_discontinuity",
    CartesianMotionGeneratorElbowSignInconsistent => "cartesian_motion_generator_elbow_sign_inconsistent",
    CartesianMotionGeneratorStartElbowInvalid => "cartesian_motion_generator_start_elbow_invalid",
    ForceControllerDesiredForceToleranceViolation => "force_controller_desired_force_tolerance_violation",
    StartElbowSignInconsistent => "start_elbow_sign_inconsistent",
    CommunicationConstraintsViolation => "communication_constraints_violation",
    PowerLimitViolation => "power_limit_violation",
    CartesianMotionGeneratorJointPositionLimitsViolation => "cartesian_motion_generator_joint_position_limits_violation",
    CartesianMotionGeneratorJointVelocityLimitsViolation => "cartesian_motion_generator_joint_velocity_limits_violation",
    CartesianMotionGeneratorJointVelocityDiscontinuity => "cartesian_motion_generator_joint_velocity_discontinuity",
    CartesianMotionGeneratorJointAccelerationDiscontinuity => "cartesian_motion_generator_joint_acceleration_discontinuity",
    CartesianPositionMotionGeneratorInvalidFrame => "cartesian_position_motion_generator_invalid_frame_flag",
    ControllerTorqueDiscontinuity => "controller_torque_discontinuity",
    JointP2PInsufficientTorqueForPlanning => "joint_p2p_insufficient_torque_for_planning",
    TauJRangeViolation => "tau_J_range_violation",
    InstabilityDetected => "instability_detected",
    JointMoveInWrongDirection => "joint_move_in_wrong_direction",
    CartesianSplineViolation => "cartesian_spline_motion_generator_violation",
    JointViaPlanLimitViolation => "joint_via_motion_generator_planning_joint_limit_violation",
    BaseAccelerationInitializationTimeout => "base_acceleration_initialization_timeout",
    BaseAccelerationInvalidReading => "base_acceleration_invalid_reading",
}

impl ErrorFlag {
    /// Number of flags.
    pub const COUNT: usize = 41;

    /// Index in the flag arrays.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A set of flags, as the 41 bytes of the state carry it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ErrorFlags(pub [bool; ErrorFlag::COUNT]);

impl Default for ErrorFlags {
    fn default() -> Self {
        Self::NONE
    }
}

impl ErrorFlags {
    /// No flag set.
    pub const NONE: ErrorFlags = ErrorFlags([false; ErrorFlag::COUNT]);

    /// Sets a flag.
    pub fn set(&mut self, f: ErrorFlag) {
        self.0[f.index()] = true;
    }

    /// Whether a flag is set.
    pub fn has(&self, f: ErrorFlag) -> bool {
        self.0[f.index()]
    }

    /// Whether any flag is set.
    pub fn any(&self) -> bool {
        self.0.iter().any(|&b| b)
    }

    /// The flags that are set, in index order.
    pub fn iter(&self) -> impl Iterator<Item = ErrorFlag> + '_ {
        ErrorFlag::ALL.into_iter().filter(|f| self.has(*f))
    }
}

impl std::fmt::Display for ErrorFlags {
    /// `["name", "name"]`, as libfranka prints them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[")?;
        for (i, e) in self.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "\"{}\"", e.name())?;
        }
        write!(f, "]")
    }
}
