//! Running a scenario end to end: set-up, the multi-rate loop with the
//! controller and its events, logging into a preallocated buffer, the CSV
//! and `summary.json`, and the `bench sim` figures.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use impedance_control::{BuildContext, Controller, ControllerFactory, Output};
use nalgebra::{SVector, Vector6};
use serde::Serialize;

use crate::error::SimError;
use crate::faults::{FaultReport, SaturationReport};
use crate::robot::load_robot;
use crate::scenario::Scenario;
use crate::sim::Simulator;
use crate::stability::step_bound;
use crate::trajectory::pose_error;

/// Progress of a run, reported about a hundred times.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Simulated time, s.
    pub t: f64,
    /// Scenario duration, s.
    pub duration: f64,
}

/// The logged signals: a header and a preallocated row-major table.
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    /// Column names with units, e.g. `q1[rad]`.
    pub columns: Vec<String>,
    data: Vec<f64>,
    rows: usize,
    groups: Vec<Group>,
    n_diag: usize,
    joints: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Group {
    Q,
    Qd,
    Theta,
    ThetaDot,
    Tau,
    TauD,
    TauM,
    X,
    Xd,
    Ex,
    Fext,
    Fmeas,
    Diagnostics,
}

impl Log {
    fn new(channels: &[String], n: usize, diagnostics: &[String], capacity: usize) -> Self {
        let mut columns = vec!["t[s]".to_string()];
        let mut groups = Vec::new();
        let joint = |columns: &mut Vec<String>, name: &str, unit: &str| {
            for i in 1..=n {
                columns.push(format!("{name}{i}[{unit}]"));
            }
        };
        let xyz = ["x", "y", "z"];
        for c in channels {
            let g = match c.as_str() {
                "q" => {
                    joint(&mut columns, "q", "rad");
                    Group::Q
                }
                "qd" => {
                    joint(&mut columns, "qd", "rad/s");
                    Group::Qd
                }
                "theta" => {
                    joint(&mut columns, "theta", "rad");
                    Group::Theta
                }
                "theta_dot" => {
                    joint(&mut columns, "theta_dot", "rad/s");
                    Group::ThetaDot
                }
                "tau" => {
                    joint(&mut columns, "tau", "N*m");
                    Group::Tau
                }
                "tau_d" => {
                    joint(&mut columns, "tau_d", "N*m");
                    Group::TauD
                }
                "tau_m" => {
                    joint(&mut columns, "tau_m", "N*m");
                    Group::TauM
                }
                "x" => {
                    columns.extend(xyz.iter().map(|a| format!("x_{a}[m]")));
                    Group::X
                }
                "x_d" => {
                    columns.extend(xyz.iter().map(|a| format!("x_d_{a}[m]")));
                    Group::Xd
                }
                "e_x" => {
                    columns.extend(xyz.iter().map(|a| format!("e_{a}[m]")));
                    columns.extend(xyz.iter().map(|a| format!("e_r{a}[rad]")));
                    Group::Ex
                }
                "f_ext" => {
                    columns.extend(xyz.iter().map(|a| format!("f_ext_{a}[N]")));
                    columns.extend(xyz.iter().map(|a| format!("m_ext_{a}[N*m]")));
                    Group::Fext
                }
                "f_meas" => {
                    columns.extend(xyz.iter().map(|a| format!("f_meas_{a}[N]")));
                    columns.extend(xyz.iter().map(|a| format!("m_meas_{a}[N*m]")));
                    Group::Fmeas
                }
                _ => {
                    columns.extend(diagnostics.iter().cloned());
                    Group::Diagnostics
                }
            };
            groups.push(g);
        }
        let cols = columns.len();
        Self {
            columns,
            data: vec![0.0; cols * capacity],
            rows: 0,
            groups,
            n_diag: diagnostics.len(),
            joints: n,
        }
    }

    /// Number of rows logged.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[f64] {
        let c = self.columns.len();
        &self.data[r * c..(r + 1) * c]
    }

    /// All rows, row-major (`rows() × columns.len()`).
    pub fn data(&self) -> &[f64] {
        &self.data[..self.rows * self.columns.len()]
    }

    /// The logged channels in column order: the name of each (`q`, `qd`,
    /// `theta`, `theta_dot`, `tau`, `tau_d`, `tau_m`, `x`, `x_d`, `e_x`,
    /// `f_ext`, `f_meas`, `diagnostics`; the `[log] channels` names) and the
    /// range of its columns (`t` is column 0).
    pub fn channels(&self) -> Vec<(&'static str, std::ops::Range<usize>)> {
        let n = self.joints;
        let mut start = 1;
        self.groups
            .iter()
            .map(|g| {
                let (name, width) = match g {
                    Group::Q => ("q", n),
                    Group::Qd => ("qd", n),
                    Group::Theta => ("theta", n),
                    Group::ThetaDot => ("theta_dot", n),
                    Group::Tau => ("tau", n),
                    Group::TauD => ("tau_d", n),
                    Group::TauM => ("tau_m", n),
                    Group::X => ("x", 3),
                    Group::Xd => ("x_d", 3),
                    Group::Ex => ("e_x", 6),
                    Group::Fext => ("f_ext", 6),
                    Group::Fmeas => ("f_meas", 6),
                    Group::Diagnostics => ("diagnostics", self.n_diag),
                };
                start += width;
                (name, start - width..start)
            })
            .collect()
    }

    /// Index of the column named `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of column `c` over all rows.
    pub fn series(&self, c: usize) -> impl Iterator<Item = f64> + '_ {
        (0..self.rows).map(move |r| self.row(r)[c])
    }

    fn push<const N: usize, C: Controller<N>>(
        &mut self,
        sim: &Simulator<N>,
        controller: &C,
        e_x: &Vector6<f64>,
    ) {
        let c = self.columns.len();
        let n_diag = self.n_diag;
        if (self.rows + 1) * c > self.data.len() {
            return;
        }
        let row = &mut self.data[self.rows * c..(self.rows + 1) * c];
        row[0] = sim.time();
        let mut k = 1;
        fn put(row: &mut [f64], k: &mut usize, v: &[f64]) {
            row[*k..*k + v.len()].copy_from_slice(v);
            *k += v.len();
        }
        let s = &sim.plant.state;
        let tr = sim.truth();
        for g in &self.groups {
            match g {
                Group::Q => put(row, &mut k, s.q.as_slice()),
                Group::Qd => put(row, &mut k, s.qd.as_slice()),
                Group::Theta => put(row, &mut k, s.theta.as_slice()),
                Group::ThetaDot => put(row, &mut k, s.theta_dot.as_slice()),
                Group::Tau => {
                    let tau = if sim.plant.mode == crate::plant::PlantMode::Flexible {
                        sim.plant.spring_torque()
                    } else {
                        sim.reading().tau
                    };
                    put(row, &mut k, tau.as_slice())
                }
                Group::TauD => put(row, &mut k, sim.tau_d().as_slice()),
                Group::TauM => put(row, &mut k, sim.tau_m().as_slice()),
                Group::X => put(row, &mut k, tr.x.trans.as_slice()),
                Group::Xd => put(row, &mut k, sim.setpoint().pose.trans.as_slice()),
                Group::Ex => put(row, &mut k, e_x.as_slice()),
                Group::Fext => put(row, &mut k, tr.f_ext.as_slice()),
                Group::Fmeas => put(row, &mut k, sim.ft_reading().as_slice()),
                Group::Diagnostics => {
                    controller.diagnostics(&mut row[k..k + n_diag]);
                    k += n_diag;
                }
            }
        }
        self.rows += 1;
    }

    /// Writes the table as CSV (header row, then one line per row).
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write_csv(&self, path: &Path) -> Result<(), SimError> {
        let f = std::fs::File::create(path).map_err(|e| SimError::io(path, &e))?;
        let mut w = std::io::BufWriter::new(f);
        let io = |e: std::io::Error| SimError::io(path, &e);
        write_csv_header(&mut w, &self.columns).map_err(io)?;
        for r in 0..self.rows {
            write_csv_row(&mut w, self.row(r)).map_err(io)?;
        }
        w.flush().map_err(io)?;
        Ok(())
    }
}

/// Writes the CSV header line of `columns`, as [`Log::write_csv`] does
/// (for a log written row by row, e.g. a robot driver's).
///
/// # Errors
/// The writer's.
pub fn write_csv_header(w: &mut impl Write, columns: &[String]) -> std::io::Result<()> {
    writeln!(w, "{}", columns.join(","))
}

/// Writes one CSV data line, as [`Log::write_csv`] does.
///
/// # Errors
/// The writer's.
pub fn write_csv_row(w: &mut impl Write, row: &[f64]) -> std::io::Result<()> {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            w.write_all(b",")?;
        }
        write!(w, "{v}")?;
    }
    w.write_all(b"\n")
}

/// Errors and extremes tracked over a run (true signals, at controller ticks).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunStats {
    /// Largest `‖p − p_d‖`, m.
    pub max_pos_error_m: f64,
    /// Largest `‖log(R R_dᵀ)‖`, rad.
    pub max_rot_error_rad: f64,
    /// `‖p − p_d‖` at the end, m.
    pub final_pos_error_m: f64,
    /// Rotation error at the end, rad.
    pub final_rot_error_rad: f64,
    /// Largest `‖F_ext‖` (force part), N.
    pub max_force_n: f64,
    /// Per joint, the largest `|q̇| / q̇_max`.
    pub max_velocity_ratio: Vec<f64>,
    /// Per joint, the largest `|τ| / τ_max` of the joint torque.
    pub max_torque_ratio: Vec<f64>,
    /// Per joint, the largest `|τ_d|` the controller commanded, N·m.
    pub max_tau_d_nm: Vec<f64>,
}

/// Final plant state, for `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FinalState {
    /// Time, s.
    pub t: f64,
    /// rad.
    pub q: Vec<f64>,
    /// rad/s.
    pub qd: Vec<f64>,
    /// rad.
    pub theta: Vec<f64>,
    /// rad/s.
    pub theta_dot: Vec<f64>,
    /// Joint torque `K(θ − q)` (flexible) or transmitted torque, N·m.
    pub tau: Vec<f64>,
    /// End-effector position, m.
    pub x: [f64; 3],
    /// External wrench on the end effector, `[N; N·m]`.
    pub f_ext: [f64; 6],
}

/// Loop rates of the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RatesSummary {
    /// Plant step rate, Hz.
    pub plant_hz: f64,
    /// Torque loop, Hz.
    pub torque_hz: f64,
    /// Cartesian controller, Hz.
    pub controller_hz: f64,
    /// F/T sensor period, s.
    pub ft_period_s: f64,
}

/// What a run did: the contents of `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// `completed` or `failed`.
    pub status: String,
    /// The error of a failed run.
    pub error: Option<String>,
    /// Scenario name.
    pub scenario: String,
    /// Scenario file.
    pub scenario_file: String,
    /// Robot name.
    pub robot: String,
    /// Robot file.
    pub robot_file: String,
    /// Joints.
    pub dof: usize,
    /// The controller's `type`.
    pub controller: String,
    /// Plant mode.
    pub plant_mode: String,
    /// Integrator name.
    pub integrator: String,
    /// Plant step, s.
    pub dt: f64,
    /// Largest stable step by the bound of [`crate::stability`], s.
    pub dt_max: f64,
    /// Highest undamped joint mode at the initial state, Hz.
    pub highest_mode_hz: f64,
    /// Rates.
    pub rates: RatesSummary,
    /// Scenario duration, s.
    pub duration: f64,
    /// Simulated time reached, s.
    pub simulated: f64,
    /// Plant steps taken.
    pub steps: u64,
    /// Wall-clock time of the loop, s.
    pub wall_time_s: f64,
    /// `simulated / wall_time_s`.
    pub realtime_factor: f64,
    /// The CSV written (empty if none).
    pub csv: String,
    /// CSV rows.
    pub rows: usize,
    /// CSV columns.
    pub columns: usize,
    /// Controller cycles run.
    pub controller_cycles: u64,
    /// Controller cycles lost.
    pub lost_cycles: u64,
    /// Controller events applied.
    pub events_applied: usize,
    /// Non-finite `τ_d` commands replaced by the previous one.
    pub nonfinite_commands: u64,
    /// Injected faults and what they did.
    pub faults: Vec<FaultReport>,
    /// Joints whose `τ_m` saturated.
    pub saturation: Vec<SaturationReport>,
    /// Errors and extremes.
    pub stats: RunStats,
    /// Final state.
    pub final_state: FinalState,
}

/// A scenario set up in memory: simulator, controller, events and log.
pub struct Run<const N: usize, C: Controller<N>> {
    /// The simulator.
    pub sim: Simulator<N>,
    /// The controller.
    pub controller: C,
    /// What the controller wrote at its last cycle.
    pub output: Output<N>,
    /// Commands of events the controller refused (e.g. a ξ out of range for
    /// a design), in the order they were handled.
    pub event_errors: Vec<String>,
    /// The log.
    pub log: Log,
    /// Statistics so far.
    pub stats: RunStats,
    /// The scenario.
    pub scenario: Scenario,
    /// Time, whether it is the first command of its `[[events]]` entry, and
    /// the command.
    events: Vec<(f64, bool, C::Command)>,
    next_event: usize,
    events_applied: usize,
    decimation: u64,
    dt_max: f64,
    omega_max: f64,
    controller_type: String,
}

impl<const N: usize, C: Controller<N>> Run<N, C> {
    /// Loads the robot, builds simulator and controller (through `F`),
    /// parses the events and preallocates the log.
    ///
    /// # Errors
    /// Any input error, naming the file and the key.
    pub fn new<F: ControllerFactory<N, Controller = C>>(
        scenario: &Scenario,
    ) -> Result<Self, SimError> {
        if !scenario.robot_file.is_file() {
            return Err(SimError::invalid(
                &scenario.file.display().to_string(),
                "robot",
                format!("no such file: {}", scenario.robot_file.display()),
            ));
        }
        let robot = load_robot::<N>(&scenario.robot_file)?;
        let mut sim = Simulator::new(scenario, robot)?;
        let file = scenario.file.display().to_string();
        let config = toml::Value::Table(scenario.spec.controller.clone());
        let controller = F::build(
            &BuildContext {
                model: &sim.plant.model,
                robot: &sim.plant.params,
                torque_loop: sim.plant.mode != crate::plant::PlantMode::Rigid,
                period: sim.controller_dt,
            },
            &config,
        )
        .map_err(|source| SimError::Controller {
            file: file.clone(),
            key: "controller".into(),
            source,
        })?;
        let mut events = Vec::with_capacity(scenario.spec.events.len());
        for (i, e) in scenario.spec.events.iter().enumerate() {
            let mut table = e.clone();
            let t = table
                .remove("t")
                .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|k| k as f64)))
                .unwrap_or(0.0);
            let commands = F::parse_event(&toml::Value::Table(table)).map_err(|source| {
                SimError::Controller {
                    file: file.clone(),
                    key: format!("events[{i}]"),
                    source,
                }
            })?;
            events.extend(
                commands
                    .into_iter()
                    .enumerate()
                    .map(|(k, c)| (t, k == 0, c)),
            );
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        let decimation = scenario.spec.log.decimation;
        let ticks = sim.total_steps / sim.schedule.controller + 1;
        let capacity = (ticks / decimation + 2) as usize;
        let log = Log::new(
            &scenario.spec.log.channels,
            N,
            &controller.diagnostic_names(),
            capacity,
        );
        let integrator = sim.plant.integrator;
        let bound = step_bound(&mut sim.plant, integrator);
        let controller_type = scenario
            .spec
            .controller
            .get("type")
            .and_then(|v| v.as_str())
            .unwrap_or("")
            .to_string();
        Ok(Self {
            sim,
            controller,
            output: Output::default(),
            event_errors: Vec::new(),
            log,
            stats: RunStats {
                max_velocity_ratio: vec![0.0; N],
                max_torque_ratio: vec![0.0; N],
                max_tau_d_nm: vec![0.0; N],
                ..Default::default()
            },
            scenario: scenario.clone(),
            events,
            next_event: 0,
            events_applied: 0,
            decimation,
            dt_max: bound.dt_max,
            omega_max: bound.omega_max,
            controller_type,
        })
    }

    /// One plant step: events, controller, torque loop, statistics, log
    /// row, integration. Does not allocate.
    ///
    /// # Errors
    /// As [`Simulator::integrate`].
    pub fn step(&mut self) -> Result<(), SimError> {
        let sim = &mut self.sim;
        let mut tau_d = *sim.tau_d();
        let due = sim.prepare();
        let t = sim.time();
        if due {
            while self.next_event < self.events.len()
                && self.events[self.next_event].0 <= t + 0.5 * sim.plant.dt
            {
                let (_, first, command) = &self.events[self.next_event];
                if let Err(e) = self.controller.apply(command) {
                    self.event_errors.push(e.to_string());
                }
                self.events_applied += usize::from(*first);
                self.next_event += 1;
            }
            self.controller.update(sim.input(), &mut self.output);
            tau_d = self.output.tau_d;
        }
        sim.command(&tau_d);
        if sim.is_controller_tick() {
            let e = pose_error(&sim.truth().x, &sim.setpoint().pose);
            let st = &mut self.stats;
            let ep = e.fixed_rows::<3>(0).norm();
            let er = e.fixed_rows::<3>(3).norm();
            st.max_pos_error_m = st.max_pos_error_m.max(ep);
            st.max_rot_error_rad = st.max_rot_error_rad.max(er);
            st.final_pos_error_m = ep;
            st.final_rot_error_rad = er;
            st.max_force_n = st
                .max_force_n
                .max(sim.truth().f_ext.fixed_rows::<3>(0).norm());
            let p = &sim.robot.params;
            let tau: SVector<f64, N> = if sim.plant.mode == crate::plant::PlantMode::Flexible {
                sim.plant.spring_torque()
            } else {
                sim.reading().tau
            };
            for i in 0..N {
                let v = sim.plant.state.qd[i].abs() / p.qd_max[i];
                if v > st.max_velocity_ratio[i] {
                    st.max_velocity_ratio[i] = v;
                }
                let r = tau[i].abs() / p.tau_max[i];
                if r > st.max_torque_ratio[i] {
                    st.max_torque_ratio[i] = r;
                }
                if tau_d[i].abs() > st.max_tau_d_nm[i] {
                    st.max_tau_d_nm[i] = tau_d[i].abs();
                }
            }
            let tick = sim.plant.step / sim.schedule.controller;
            if tick.is_multiple_of(self.decimation) {
                self.log.push(sim, &self.controller, &e);
            }
        }
        sim.integrate()
    }

    /// Runs to the end of the scenario, reporting progress about a hundred
    /// times. Returns the wall-clock time of the loop, s.
    ///
    /// # Errors
    /// As [`Run::step`]; the run stops at the first error.
    pub fn run(&mut self, progress: &mut dyn FnMut(Progress)) -> Result<f64, SimError> {
        let start = Instant::now();
        let total = self.sim.total_steps;
        let every = (total / 100).max(1);
        let duration = self.scenario.spec.duration;
        while !self.sim.done() {
            self.step()?;
            if self.sim.plant.step.is_multiple_of(every) {
                progress(Progress {
                    t: self.sim.time(),
                    duration,
                });
            }
        }
        Ok(start.elapsed().as_secs_f64())
    }

    /// The summary of the run so far.
    pub fn summary(&mut self, wall: f64, csv: &str, error: Option<&SimError>) -> Summary {
        let sim = &mut self.sim;
        let s = &self.scenario.spec;
        let simulated = sim.time();
        let (x, _, f) = sim.plant.ee_state();
        let st = sim.plant.state;
        let tau = if sim.plant.mode == crate::plant::PlantMode::Flexible {
            sim.plant.spring_torque()
        } else {
            sim.reading().tau
        };
        Summary {
            status: if error.is_some() {
                "failed"
            } else {
                "completed"
            }
            .into(),
            error: error.map(|e| e.to_string()),
            scenario: self.scenario.name.clone(),
            scenario_file: self.scenario.file.display().to_string(),
            robot: sim.robot.name.clone(),
            robot_file: sim.robot.file.display().to_string(),
            dof: N,
            controller: self.controller_type.clone(),
            plant_mode: sim.plant.mode.name().into(),
            integrator: sim.plant.integrator.name().into(),
            dt: sim.plant.dt,
            dt_max: self.dt_max,
            highest_mode_hz: self.omega_max / (2.0 * std::f64::consts::PI),
            rates: RatesSummary {
                plant_hz: 1.0 / sim.plant.dt,
                torque_hz: s.rates.torque,
                controller_hz: s.rates.controller,
                ft_period_s: s.rates.ft_period,
            },
            duration: s.duration,
            simulated,
            steps: sim.plant.step,
            wall_time_s: wall,
            realtime_factor: if wall > 0.0 { simulated / wall } else { 0.0 },
            csv: csv.into(),
            rows: self.log.rows(),
            columns: self.log.columns.len(),
            controller_cycles: sim.cycles(),
            lost_cycles: sim.lost_cycles(),
            events_applied: self.events_applied,
            nonfinite_commands: sim.nonfinite_commands(),
            faults: sim.faults().iter().map(|f| f.report(N)).collect(),
            saturation: sim
                .saturation()
                .iter()
                .filter(|r| r.count > 0)
                .cloned()
                .collect(),
            stats: self.stats.clone(),
            final_state: FinalState {
                t: simulated,
                q: st.q.iter().copied().collect(),
                qd: st.qd.iter().copied().collect(),
                theta: st.theta.iter().copied().collect(),
                theta_dot: st.theta_dot.iter().copied().collect(),
                tau: tau.iter().copied().collect(),
                x: [x.trans.x, x.trans.y, x.trans.z],
                f_ext: [f[0], f[1], f[2], f[3], f[4], f[5]],
            },
        }
    }
}

/// Writes `summary` as pretty JSON to `path` (through a temporary name, so a
/// reader never sees half a file), as [`run_scenario`] writes `summary.json`.
///
/// # Errors
/// Serialisation or I/O failures, naming the file.
pub fn write_summary<S: Serialize>(path: &Path, summary: &S) -> Result<(), SimError> {
    let text = serde_json::to_string_pretty(summary).map_err(|e| SimError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let tmp = path.with_extension("json.partial");
    std::fs::write(&tmp, text + "\n").map_err(|e| SimError::io(&tmp, &e))?;
    std::fs::rename(&tmp, path).map_err(|e| SimError::io(path, &e))
}

/// Runs `scenario` with the controller of factory `F` and writes
/// `out_dir/<name>.csv` and `out_dir/summary.json`.
///
/// The log lives in memory during the run; the CSV is written to a
/// temporary name and renamed at the end. A failed run (e.g. a non-finite
/// state) leaves no `<name>.csv` (a stale one from an earlier run is
/// removed) and a `summary.json` with `"status": "failed"` and the error.
///
/// # Errors
/// Input errors (before anything is written), run-time errors, I/O errors.
pub fn run_scenario<const N: usize, F: ControllerFactory<N>>(
    scenario: &Scenario,
    out_dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Summary, SimError> {
    Run::<N, F::Controller>::new::<F>(scenario)?.run_to_dir(out_dir, progress)
}

impl<const N: usize, C: Controller<N>> Run<N, C> {
    /// Runs to the end and writes `out_dir/<name>.csv` and
    /// `out_dir/summary.json`, as [`run_scenario`] describes.
    ///
    /// # Errors
    /// Run-time errors and I/O errors.
    pub fn run_to_dir(
        &mut self,
        out_dir: &Path,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Summary, SimError> {
        std::fs::create_dir_all(out_dir).map_err(|e| SimError::io(out_dir, &e))?;
        let name = self.scenario.name.clone();
        let csv = out_dir.join(format!("{name}.csv"));
        let summary_path = out_dir.join("summary.json");
        match self.run(progress) {
            Ok(wall) => {
                let tmp = out_dir.join(format!(".{name}.csv.partial"));
                let written = self
                    .log
                    .write_csv(&tmp)
                    .and_then(|()| std::fs::rename(&tmp, &csv).map_err(|e| SimError::io(&csv, &e)));
                if let Err(e) = written {
                    let _ = std::fs::remove_file(&tmp);
                    let _ = std::fs::remove_file(&csv);
                    let summary = self.summary(wall, "", Some(&e));
                    let _ = write_summary(&summary_path, &summary);
                    return Err(e);
                }
                let summary = self.summary(wall, &csv.display().to_string(), None);
                write_summary(&summary_path, &summary)?;
                Ok(summary)
            }
            Err(e) => {
                let _ = std::fs::remove_file(&csv);
                let summary = self.summary(0.0, "", Some(&e));
                write_summary(&summary_path, &summary)?;
                Err(e)
            }
        }
    }
}

/// [`run_scenario`] for a scenario file.
///
/// # Errors
/// As [`Scenario::load`] and [`run_scenario`].
pub fn run_scenario_file<const N: usize, F: ControllerFactory<N>>(
    path: &Path,
    out_dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Summary, SimError> {
    run_scenario::<N, F>(&Scenario::load(path)?, out_dir, progress)
}

/// The `bench sim` figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchSim {
    /// Median wall time of one plant step (integrator with all dynamics
    /// evaluations, friction and environment), ns.
    pub ns_per_step: f64,
    /// Simulated time over wall time of the whole run (controller, torque
    /// loop, sensors, logging included; set-up excluded).
    pub realtime_factor: f64,
    /// Largest `|q_i − q_fine,i|` over all joints and controller ticks
    /// against the same run with a 4× finer plant step, rad.
    pub max_q_error_rad: f64,
    /// Plant step rate of the run, Hz.
    pub plant_hz: f64,
    /// Integrator of the run.
    pub integrator: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Wall time of the run, s.
    pub wall_s: f64,
}

/// The benchmark scenario of this repository (`scenarios/sim/bench.toml`).
pub fn default_bench_scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/sim/bench.toml")
}

/// Times a scenario (by default [`default_bench_scenario`]: the LWR-like arm
/// for 10 s with setpoint steps, at the default integrator and step) and
/// compares its joint trajectory with a run at a 4× finer step.
///
/// # Errors
/// Any error of loading or running the scenario.
pub fn bench_sim<const N: usize, F: ControllerFactory<N>>(
    scenario: &Path,
) -> Result<BenchSim, SimError> {
    let sc = Scenario::load(scenario)?;
    let mut fine_spec = sc.spec.clone();
    let rate = 1.0 / sc.dt();
    fine_spec.integrator.rate = Some(4.0 * rate);
    fine_spec.integrator.dt = None;
    let fine_sc = Scenario::from_spec(fine_spec, &sc.file)?;
    // Plant step alone, from the initial state under the initial torque.
    let mut run = Run::<N, F::Controller>::new::<F>(&sc)?;
    let ns_per_step = {
        let mut plant = run.sim.plant.clone();
        let tau_m = *run.sim.tau_m();
        let x0 = plant.state;
        let batch = 2000;
        let mut samples = Vec::with_capacity(15);
        for _ in 0..15 {
            plant.state = x0;
            plant.step = 0;
            let t = Instant::now();
            for _ in 0..batch {
                plant.advance(&tau_m)?;
            }
            samples.push(t.elapsed().as_nanos() as f64 / batch as f64);
        }
        samples.sort_by(f64::total_cmp);
        samples[samples.len() / 2]
    };
    let wall = run.run(&mut |_| {})?;
    let mut fine = Run::<N, F::Controller>::new::<F>(&fine_sc)?;
    fine.run(&mut |_| {})?;
    let (a, b) = (&run.log, &fine.log);
    let cols: Vec<usize> = (1..=N)
        .filter_map(|i| a.column(&format!("q{i}[rad]")))
        .collect();
    if cols.len() != N {
        return Err(SimError::invalid(
            &sc.file.display().to_string(),
            "log.channels",
            "the bench compares joint positions: log the `q` channel",
        ));
    }
    let mut err: f64 = 0.0;
    for r in 0..a.rows().min(b.rows()) {
        for &c in &cols {
            err = err.max((a.row(r)[c] - b.row(r)[c]).abs());
        }
    }
    Ok(BenchSim {
        ns_per_step,
        realtime_factor: run.sim.time() / wall,
        max_q_error_rad: err,
        plant_hz: rate,
        integrator: run.sim.plant.integrator.name().into(),
        duration_s: run.sim.time(),
        wall_s: wall,
    })
}
