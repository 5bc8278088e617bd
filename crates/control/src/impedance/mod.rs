//! The Cartesian impedance controller: every law of the paper, every
//! null-space projection and damping design, switchable at run time.
//!
//! One cycle ([`ImpedanceController::update`]), from joint state to desired
//! joint torque, without allocation, I/O or panics, is a sequence of named
//! steps (the private `cycle` method):
//!
//! 1. model terms at `(q, q̇)`: ee pose, `J`, `J̇`, `J̇ q̇`, `M`, `C`, `C q̇ + g`
//!    (the dynamics crate);
//! 2. [`inertia`]: `M̄ = M + (I + K_T)⁻¹ B` (4), `Λ = (J M̄⁻¹ Jᵀ)⁻¹` (12)
//!    softened near singularities, `σ_min(J)`;
//! 3. smoothing (`smoothing.rs`): gains and setpoint one period further;
//! 4. pose error `e`, `T` and twist error `ṽ = J q̇ − v_d` (5) (see
//!    [`crate::orientation`]);
//! 5. `D_d` from the damping design, (27) or (28) (see [`crate::damping`]);
//! 6. [`laws`]: the Cartesian force `F` of the passive law (19), inertia
//!    shaping (13) or the basic law;
//! 7. [`nullspace`]: `N τ_N` of (14) with N1 (15), N2 (17) or N3 (18), the
//!    excitation limiter and the projection blend;
//! 8. `τ_d = Jᵀ (F + F_cmd) + C q̇ + g + N τ_N` (20), (14), then the limits (`limits.rs`);
//! 9. diagnostics.
//!
//! A non-finite input (or an `x_d` whose rotation is not a rotation
//! matrix), or a failure inside the cycle (a factorisation, a torque or
//! storage that overflowed), yields gravity compensation of the last finite
//! `q`, flagged and counted; never a NaN. Before any finite `q` (no
//! [`ImpedanceController::reset`], a first input with a NaN position) the
//! fallback is zero torque: the controller does not know the pose to
//! compensate.

pub mod inertia;
pub mod laws;
mod limits;
pub mod nullspace;
mod smoothing;

use nalgebra::{Matrix6, SMatrix, SVector, Vector3, Vector6};

use impedance_rbd::{all_terms_with_coriolis, Data, Model, Placement};

use crate::config::{CartesianLaw, ConfigError, ControllerConfig, Projection, Settings};
use crate::controller::{Controller, Diagnostics, Input, Output};
use crate::damping::{DampingDesign, DampingState, DesignInput};
use crate::linalg::{SmallestEigen, WarmEigen, WarmSvd};
use crate::orientation::PoseError;
use crate::robot::reduced_motor_inertia;

use inertia::InertiaStep;
use nullspace::NullspaceStep;
use smoothing::sqrt_spd;

/// Quantities of the last cycle, for analysis and tests. Cartesian
/// quantities are in world axes at the end effector, `[translational;
/// rotational]`.
#[derive(Clone, Debug)]
pub struct CycleTerms<const N: usize> {
    /// `M̄ = M + (I + K_T)⁻¹ B` (4), N×N, kg·m².
    pub m_bar: SMatrix<f64, N, N>,
    /// `Λ` (12) used (softened near singularities), 6×6, kg and kg·m².
    pub lambda: Matrix6<f64>,
    /// `Λ⁻¹` consistent with `lambda`, 1/kg and 1/(kg·m²).
    pub lambda_inv: Matrix6<f64>,
    /// `Λ^½` (factorization design; stale under the others), √kg, √kg·m.
    pub lambda_sqrt: Matrix6<f64>,
    /// `Yᵀ = J M̄⁻¹` (6×N; `Y = M̄⁻¹ Jᵀ`), 1/(kg·m) and 1/(kg·m²).
    pub y_t: SMatrix<f64, 6, N>,
    /// `D_d` of the damping design, N·s/m and N·m·s/rad.
    pub d: Matrix6<f64>,
    /// `C̄ ṽ = ½ Λ̇ ṽ` (passive law (19)), N and N·m.
    pub cbar_v: Vector6<f64>,
    /// Pose error `e`, m and rad.
    pub e: Vector6<f64>,
    /// Twist error `ṽ = J q̇ − v_d`, m/s and rad/s.
    pub v_err: Vector6<f64>,
    /// Cartesian force `F` of the law, N and N·m.
    pub f: Vector6<f64>,
    /// Projected null-space torque `N τ_N` (14), N·m.
    pub tau_null: SVector<f64, N>,
}

/// The Cartesian impedance controller for an `N`-joint arm.
///
/// Load a URDF, read a configuration, then loop over
/// [`ImpedanceController::update`] with the measured state:
///
/// ```
/// use impedance_control::{ControllerConfig, ImpedanceController, Input, Output};
/// use impedance_urdf::{load_model, LoadOptions};
/// use nalgebra::SVector;
///
/// let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/lwr/lwr.urdf");
/// let model = load_model::<7>(urdf, &LoadOptions::new("lwr_tcp")).expect("URDF");
/// let config = ControllerConfig::from_toml_str(
///     r#"
///     law = "passive"
///     projection = "n3"
///     [stiffness]
///     translational = [1000, 1000, 1000]   # N/m
///     rotational = [100, 100, 100]         # N·m/rad
///     [reduced_inertia]                    # M̄ = M + (I + K_T)⁻¹ B
///     motor_inertia = [3.1, 3.2, 2.01, 1.92, 0.776, 0.391, 0.399]
///     torque_gain = 4.0
///     "#,
///     "example",
/// )
/// .expect("configuration");
/// let mut controller = ImpedanceController::new(&model, &config).expect("checked");
///
/// // Hold the pose the arm starts in, 2 cm higher.
/// let q = SVector::<f64, 7>::from_column_slice(&[0.0, -0.5, 0.2, 1.6, 0.0, -1.0, 0.0]);
/// let mut data = model.make_data();
/// impedance_rbd::forward_kinematics(&model, &mut data, &q);
/// let mut x_d = data.o_m_ee;
/// x_d.trans.z += 0.02;
///
/// let mut out = Output::default();
/// for k in 0..10 {
///     let mut input = Input::hold(q, SVector::zeros(), x_d);
///     input.t = k as f64 * 1e-3; // s, the time stamp of the measurement
///     input.dt = 1e-3; // s, the measured period
///     controller.update(&input, &mut out); // no allocation
///     assert!(!out.diagnostics.fallback);
/// }
/// // τ_d (N·m) for the joint torque loop, and what the cycle saw.
/// assert!(out.tau_d.iter().all(|t| t.is_finite()));
/// assert!((out.diagnostics.position_error - 0.02).abs() < 1e-9);
/// ```
#[derive(Clone, Debug)]
pub struct ImpedanceController<const N: usize> {
    model: Model<N>,
    data: Data<N>,
    settings: Settings<N>,
    // Run-time targets (what commands set) and their smoothed values.
    k_target: Matrix6<f64>,
    k: Matrix6<f64>,
    k_sqrt: Matrix6<f64>,
    k_eig: WarmEigen<6>,
    xi_target: Vector6<f64>,
    xi: Vector6<f64>,
    k_n_target: SVector<f64, N>,
    d_n_target: SVector<f64, N>,
    k_n: SVector<f64, N>,
    d_n: SVector<f64, N>,
    b_scaled: SVector<f64, N>,
    /// True once the smoothed gains have reached their targets.
    gains_settled: bool,
    // Setpoint filter: pose, twist and acceleration.
    x_f: Placement,
    v_f: Vector6<f64>,
    a_f: Vector6<f64>,
    setpoint_initialized: bool,
    // Projection blending.
    previous_projection: Projection,
    blend: f64,
    // Decompositions kept from cycle to cycle.
    svd: WarmSvd<N>,
    jjt_min: SmallestEigen<6>,
    /// `Pᵀ = Jᵀ L⁻ᵀ` with `J Jᵀ = L Lᵀ`, so that `N1 = I − Pᵀ P`; valid
    /// when `J Jᵀ` could be factorised.
    n1_factor: SMatrix<f64, N, 6>,
    n1_factor_valid: bool,
    use_svd: bool,
    null_dir: SVector<f64, N>,
    damping: DampingState,
    // Last outputs.
    tau_prev: SVector<f64, N>,
    tau_prev_valid: bool,
    q_last_finite: SVector<f64, N>,
    /// Whether `q_last_finite` holds a measured pose (from `reset` or an input).
    has_pose: bool,
    /// The period of this cycle, s (measured, or the configured one).
    dt: f64,
    terms: CycleTerms<N>,
    diag: Diagnostics,
}

impl<const N: usize> ImpedanceController<N> {
    /// Builds a controller for `model` from a configuration. Allocates.
    ///
    /// # Errors
    /// The first configuration problem, naming its key.
    pub fn new(model: &Model<N>, config: &ControllerConfig) -> Result<Self, ConfigError> {
        let settings = config.settings::<N>()?;
        Ok(Self::from_settings(model, settings))
    }

    /// Builds a controller from checked settings. Allocates.
    pub fn from_settings(model: &Model<N>, settings: Settings<N>) -> Self {
        let mut k_eig = WarmEigen::default();
        let k_sqrt = sqrt_spd(&settings.stiffness, &mut k_eig);
        let b_scaled = reduced_motor_inertia(&settings.motor_inertia, &settings.torque_gain);
        let mut damping = DampingState::default();
        damping.masses = settings.masses;
        let data = model.make_data();
        Self {
            model: model.clone(),
            data,
            k_target: settings.stiffness,
            k: settings.stiffness,
            k_sqrt,
            k_eig,
            xi_target: settings.xi,
            xi: settings.xi,
            k_n_target: settings.k_n,
            d_n_target: settings.d_n,
            k_n: settings.k_n,
            d_n: settings.d_n,
            b_scaled,
            gains_settled: true,
            x_f: Placement::identity(),
            v_f: Vector6::zeros(),
            a_f: Vector6::zeros(),
            setpoint_initialized: false,
            previous_projection: settings.projection,
            blend: 1.0,
            svd: WarmSvd::default(),
            jjt_min: SmallestEigen::default(),
            n1_factor: SMatrix::zeros(),
            n1_factor_valid: false,
            use_svd: true,
            null_dir: SVector::zeros(),
            damping,
            tau_prev: SVector::zeros(),
            tau_prev_valid: false,
            q_last_finite: SVector::zeros(),
            has_pose: false,
            dt: settings.period,
            terms: CycleTerms {
                m_bar: SMatrix::zeros(),
                lambda: Matrix6::zeros(),
                lambda_inv: Matrix6::zeros(),
                lambda_sqrt: Matrix6::zeros(),
                y_t: SMatrix::zeros(),
                d: Matrix6::zeros(),
                cbar_v: Vector6::zeros(),
                e: Vector6::zeros(),
                v_err: Vector6::zeros(),
                f: Vector6::zeros(),
                tau_null: SVector::zeros(),
            },
            diag: Diagnostics {
                law: settings.law,
                projection: settings.projection,
                design: settings.design,
                ..Diagnostics::default()
            },
            settings,
        }
    }

    /// Forgets run-time state (decompositions, filters, counters) and takes
    /// the measured joint positions `q` (rad) as the posture the fallback
    /// holds until the first valid cycle; keeps the configuration and the
    /// current targets. `_qd` (rad/s) is not needed by this controller.
    pub fn reset(&mut self, q: &SVector<f64, N>, _qd: &SVector<f64, N>) {
        if q.iter().all(|x| x.is_finite()) {
            self.q_last_finite = *q;
            self.has_pose = true;
        }
        self.gains_settled = true;
        self.svd = WarmSvd::default();
        self.jjt_min = SmallestEigen::default();
        self.null_dir = SVector::zeros();
        self.damping.reset(self.settings.masses.is_some());
        self.setpoint_initialized = false;
        self.tau_prev_valid = false;
        self.blend = 1.0;
        self.k = self.k_target;
        self.k_sqrt = sqrt_spd(&self.k, &mut self.k_eig);
        self.xi = self.xi_target;
        self.k_n = self.k_n_target;
        self.d_n = self.d_n_target;
        self.diag = Diagnostics {
            law: self.settings.law,
            projection: self.settings.projection,
            design: self.settings.design,
            ..Diagnostics::default()
        };
    }

    /// The model the controller uses.
    pub fn model(&self) -> &Model<N> {
        &self.model
    }

    /// The checked settings.
    pub fn settings(&self) -> &Settings<N> {
        &self.settings
    }

    /// Terms of the last cycle.
    pub fn terms(&self) -> &CycleTerms<N> {
        &self.terms
    }

    /// The dynamics workspace of the last cycle (ee pose, J, M, C, ...).
    pub fn data(&self) -> &Data<N> {
        &self.data
    }

    /// Switches the Cartesian law (takes effect at the next cycle).
    pub fn set_law(&mut self, law: CartesianLaw) -> Result<(), ConfigError> {
        if law == CartesianLaw::InertiaShaping && self.settings.lambda_d_inv.is_none() {
            return Err(ConfigError::Invalid {
                key: "inertia_shaping.lambda_d",
                reason: "the inertia_shaping law needs a desired inertia".into(),
            });
        }
        self.settings.law = law;
        Ok(())
    }

    /// Switches the null-space projection, blended over `nullspace.switch_time`.
    pub fn set_projection(&mut self, projection: Projection) {
        if projection == self.settings.projection {
            return;
        }
        self.previous_projection = self.settings.projection;
        self.settings.projection = projection;
        self.blend = if self.settings.switch_time > 0.0 {
            0.0
        } else {
            1.0
        };
    }

    /// Switches the damping design (checks ξ against it).
    ///
    /// # Errors
    /// [`ConfigError::XiOutOfRange`] if the current ξ do not suit the design.
    pub fn set_damping_design(&mut self, design: DampingDesign) -> Result<(), ConfigError> {
        design.check_xi(&self.xi_target)?;
        if design != self.settings.design {
            self.settings.design = design;
            self.damping.reassign();
        }
        Ok(())
    }

    /// New stiffness target (approached with the `smoothing.stiffness` time constant).
    ///
    /// # Errors
    /// If `k` is not symmetric positive definite.
    pub fn set_stiffness(&mut self, k: &Matrix6<f64>) -> Result<(), ConfigError> {
        crate::config::check_stiffness(k, "stiffness")?;
        self.k_target = *k;
        self.gains_settled = false;
        Ok(())
    }

    /// New damping ratios (approached like the stiffness).
    ///
    /// # Errors
    /// If a ratio does not suit the current design.
    pub fn set_damping_ratios(&mut self, xi: &Vector6<f64>) -> Result<(), ConfigError> {
        self.settings.design.check_xi(xi)?;
        self.xi_target = *xi;
        self.gains_settled = false;
        self.damping.reassign();
        Ok(())
    }

    /// New null-space gains and rest posture.
    pub fn set_nullspace(
        &mut self,
        k_n: &SVector<f64, N>,
        d_n: &SVector<f64, N>,
        q_n: &SVector<f64, N>,
    ) {
        self.k_n_target = *k_n;
        self.gains_settled = false;
        self.d_n_target = *d_n;
        self.settings.q_n = *q_n;
    }

    /// Current (smoothed) stiffness.
    pub fn stiffness(&self) -> &Matrix6<f64> {
        &self.k
    }

    /// One control cycle: `out.tau_d` (N·m) from the measured joint state
    /// and the setpoint of `input`, over its measured period. No
    /// allocation, no I/O, no panic; a non-finite input, an `x_d` rotation
    /// that is not a rotation matrix (within
    /// [`crate::tolerances::ROTATION_TOL`]) or an internal failure gives
    /// the fallback ([`Diagnostics::fallback`]).
    pub fn update(&mut self, input: &Input<N>, out: &mut Output<N>) {
        self.dt = input.period_or(self.settings.period);
        self.diag.cycles += 1;
        self.diag.fallback = false;
        if !input_is_usable(input) {
            self.diag.rejected_inputs += 1;
            if input.q.iter().all(|x| x.is_finite()) {
                self.q_last_finite = input.q;
                self.has_pose = true;
            }
            self.fallback(out);
            return;
        }
        self.q_last_finite = input.q;
        self.has_pose = true;
        if !self.cycle(input, out) {
            self.diag.internal_failures += 1;
            self.fallback(out);
        }
    }

    /// The steps of one cycle (see the module documentation); `false` if a
    /// factorisation fails or the torque or the storage is not finite
    /// (nothing is emitted then).
    fn cycle(&mut self, input: &Input<N>, out: &mut Output<N>) -> bool {
        all_terms_with_coriolis(&self.model, &mut self.data, &input.q, &input.qd);
        let Some(inertia) = self.cartesian_inertia() else {
            return false;
        };
        let t = &mut self.terms;
        if !self
            .damping
            .prepare(self.settings.design, &t.lambda_inv, &mut t.lambda_sqrt)
        {
            return false;
        }
        self.smooth_gains();
        let (x_d, v_d, a_d) = self.smooth_setpoint(input);
        let pe = self
            .settings
            .orientation
            .pose_error(&self.data.o_m_ee, &x_d);
        self.terms.e = pe.e;
        self.terms.v_err = self.data.j * input.qd - v_d;
        self.terms.d = self.damping_matrix();
        let ke = self.k * pe.e;
        let spring = pe.t_transpose_times(&ke);
        let u = self.terms.lambda * self.terms.v_err;
        let d = self.terms.d;
        self.terms.f = self.cartesian_force(input, &a_d, &d, &spring, &u);
        let null = self.nullspace_torque(&input.q, &input.qd);
        self.terms.tau_null = null.tau_null;
        let j = &self.data.j;
        let tau = j.tr_mul(&(self.terms.f + input.f_cmd)) + self.data.nle + null.tau_null;
        let storage = 0.5 * self.terms.v_err.dot(&u) + 0.5 * pe.e.dot(&ke);
        if !(tau.sum() + storage).is_finite() {
            return false;
        }
        self.emit(tau, out);
        self.track_null_direction(&null.n1_direction);
        self.record(&inertia, &pe, storage, &null);
        out.diagnostics = self.diag;
        true
    }

    /// `D_d` of the configured design for this cycle's `Λ`, `K_d`, `ξ`; on a
    /// design failure the previous `D_d`, counted as an internal failure.
    fn damping_matrix(&mut self) -> Matrix6<f64> {
        let input = DesignInput {
            lambda: &self.terms.lambda,
            lambda_sqrt: &self.terms.lambda_sqrt,
            lambda_inv: &self.terms.lambda_inv,
            k: &self.k,
            k_sqrt: &self.k_sqrt,
            xi: &self.xi,
        };
        match self.damping.design(self.settings.design, &input) {
            Ok(d) => *d,
            Err(_) => {
                self.diag.internal_failures += 1;
                self.damping.d
            }
        }
    }

    /// This cycle's diagnostics (the limits are recorded by `emit`).
    fn record(
        &mut self,
        inertia: &InertiaStep,
        pe: &PoseError,
        storage: f64,
        null: &NullspaceStep<N>,
    ) {
        let e = &pe.e;
        let d = &mut self.diag;
        d.law = self.settings.law;
        d.projection = self.settings.projection;
        d.design = self.settings.design;
        d.sigma_min_j = inertia.sigma_min;
        d.cond_lambda = inertia.cond_lambda;
        d.lambda_regularized = inertia.regularized;
        d.storage = storage;
        d.position_error = Vector3::new(e[0], e[1], e[2]).norm();
        d.orientation_error = pe.angle;
        d.nullspace_error = null.delta.dot(&null.n1_delta).max(0.0).sqrt();
        d.nullspace_coordinate = self.null_dir.dot(&null.delta);
        d.nullspace_energy = null.energy;
        d.nullspace_damping_scale = null.damping_scale;
        d.damping_projected = self.damping.projected;
    }

    /// Jacobi sweeps of the last double-diagonalization update.
    pub fn modes_sweeps(&self) -> usize {
        self.damping.modes.sweeps
    }

    /// Whether the last double-diagonalization update was a single
    /// first-order step.
    pub fn modes_first_order(&self) -> bool {
        self.damping.modes.first_order
    }

    /// Mode directions (columns of `W`) and the axis each mode's ξ comes
    /// from, for the double-diagonalization design.
    pub fn modes(&self) -> (&Matrix6<f64>, &[usize; 6]) {
        (&self.damping.modes.vectors, &self.damping.mode_axis)
    }
}

/// One online change of the impedance controller (a scenario's `[[events]]`
/// entry is a sequence of these).
#[derive(Clone, Debug, PartialEq)]
pub enum ImpedanceCommand {
    /// Switch the null-space projection (blended over `nullspace.switch_time`).
    Projection(Projection),
    /// Switch the damping design (ξ checked against it).
    Damping(DampingDesign),
    /// Switch the Cartesian law.
    Law(CartesianLaw),
    /// New damping ratios per axis (x, y, z, roll, pitch, yaw), approached
    /// with the `smoothing.stiffness` time constant.
    DampingRatios(Vector6<f64>),
    /// New stiffness `K_d` (6×6 SPD; N/m, N·m/rad), approached with the
    /// `smoothing.stiffness` time constant.
    Stiffness(Box<Matrix6<f64>>),
}

/// Names of the diagnostic channels of [`ImpedanceController`]; the second,
/// `design[…]`, is completed with the codes of [`DampingDesign::ALL`]
/// (`design[0=const,1=fact,2=dd]`) by [`Controller::diagnostic_names`]. The
/// codes of the first three are the positions in [`Projection::ALL`],
/// [`DampingDesign::ALL`] and [`CartesianLaw::ALL`].
pub const IMPEDANCE_DIAGNOSTICS: [&str; 14] = [
    "projection[1=N1,2=N2,3=N3]",
    "design",
    "law[0=passive,1=shaping,2=basic]",
    "sigma_min_J[-]",
    "cond_Lambda[-]",
    "storage[J]",
    "pos_error[m]",
    "rot_error[rad]",
    "null_error[rad]",
    "null_coord[rad]",
    "null_energy[J]",
    "null_damping_scale[-]",
    "saturated[joints]",
    "fallback[0/1]",
];

/// Whether the signals the controller uses (the time stamp and the
/// measured torque are not used by it) are finite and the rotation of `x_d`
/// is a rotation matrix ([`crate::orientation::is_rotation`]). Finite means
/// that their sum is: a NaN or an infinity anywhere makes it NaN or
/// infinite, and so do values so large (near `f64::MAX`) that they overflow
/// together, which no measurement or setpoint can be. One addition per
/// value, without a branch.
#[inline]
fn input_is_usable<const N: usize>(input: &Input<N>) -> bool {
    let sum = input.q.sum()
        + input.qd.sum()
        + input.x_d.rot.sum()
        + input.x_d.trans.sum()
        + input.v_d.sum()
        + input.a_d.sum()
        + input.f_cmd.sum()
        + input.f_ext.map_or(0.0, |f| f.sum());
    sum.is_finite() && crate::orientation::is_rotation(&input.x_d.rot)
}

impl<const N: usize> Controller<N> for ImpedanceController<N> {
    type Command = ImpedanceCommand;

    fn reset(&mut self, q: &SVector<f64, N>, qd: &SVector<f64, N>) {
        ImpedanceController::reset(self, q, qd);
    }

    fn update(&mut self, input: &Input<N>, output: &mut Output<N>) {
        ImpedanceController::update(self, input, output);
    }

    fn apply(&mut self, command: &ImpedanceCommand) -> Result<(), ConfigError> {
        match command {
            ImpedanceCommand::Projection(p) => {
                self.set_projection(*p);
                Ok(())
            }
            ImpedanceCommand::Damping(d) => self.set_damping_design(*d),
            ImpedanceCommand::Law(l) => self.set_law(*l),
            ImpedanceCommand::DampingRatios(xi) => self.set_damping_ratios(xi),
            ImpedanceCommand::Stiffness(k) => self.set_stiffness(k),
        }
    }

    fn diagnostic_names(&self) -> Vec<String> {
        let designs: Vec<String> = DampingDesign::ALL
            .iter()
            .map(|d| format!("{}={}", d.code(), d.label()))
            .collect();
        IMPEDANCE_DIAGNOSTICS
            .iter()
            .map(|s| match *s {
                "design" => format!("design[{}]", designs.join(",")),
                other => other.to_string(),
            })
            .collect()
    }

    fn diagnostics(&self, out: &mut [f64]) {
        let d = &self.diag;
        let values = [
            d.projection.code(),
            d.design.code(),
            d.law.code(),
            d.sigma_min_j,
            d.cond_lambda,
            d.storage,
            d.position_error,
            d.orientation_error,
            d.nullspace_error,
            d.nullspace_coordinate,
            d.nullspace_energy,
            d.nullspace_damping_scale,
            f64::from(d.saturated_joints),
            if d.fallback { 1.0 } else { 0.0 },
        ];
        for (o, v) in out.iter_mut().zip(values) {
            *o = v;
        }
    }
}
