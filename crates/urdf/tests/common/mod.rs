//! Comparison of the dynamics with a Pinocchio fixture file.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use impedance_rbd::inspect::evaluate_case;
use impedance_rbd::Model;
use impedance_urdf::{load_chain, LoadOptions};
use nalgebra::{DMatrix, SVector};
use serde_json::Value;

/// Repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().expect("rows").iter().map(vector).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// max|a − b| / max(1, max|b|).
pub fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape(), "shape mismatch");
    let scale = b.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
    (a - b).iter().fold(0.0_f64, |m, x| m.max(x.abs())) / scale
}

fn dm<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

fn col(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(v.len(), 1, v)
}

/// Worst error per field over all cases.
#[derive(Debug, Default)]
pub struct Report {
    pub worst: Vec<(String, f64, usize)>,
    pub cases: usize,
}

impl Report {
    fn record(&mut self, field: &str, err: f64, case: usize, tol: f64, failures: &mut Vec<String>) {
        if err.is_nan() || err > tol {
            failures.push(format!(
                "case {case} field {field}: error {err:e} > {tol:e}"
            ));
        }
        match self.worst.iter_mut().find(|(f, _, _)| f == field) {
            Some(w) if err > w.1 => {
                w.1 = err;
                w.2 = case;
            }
            Some(_) => {}
            None => self.worst.push((field.to_string(), err, case)),
        }
    }
}

/// Loads `fixture` (path relative to the repo root), builds the model from
/// its URDF, ee frame and locks, and compares every field of every case.
/// Panics with the list of failures.
pub fn check_fixture<const N: usize>(fixture: &str) -> Report {
    let root = repo_root();
    let text = std::fs::read_to_string(root.join(fixture)).expect("fixture readable");
    let fx: Value = serde_json::from_str(&text).expect("fixture is JSON");
    // The URDF path is relative to the repository root (or to the fixture).
    let rel = fx["urdf"].as_str().expect("urdf path");
    let mut urdf = root.join(rel);
    if !urdf.exists() {
        urdf = root.join(fixture).parent().expect("dir").join(rel);
    }
    let mut opts = LoadOptions::new(fx["ee_frame"].as_str().expect("ee_frame"));
    for l in fx["locked_joints"].as_array().expect("locked_joints") {
        opts = opts.lock(
            l["name"].as_str().expect("name"),
            l["value"].as_f64().expect("value"),
        );
    }
    let chain = load_chain(&urdf, &opts).expect("URDF loads");
    let model: Model<N> = chain.into_model().expect("model builds");
    let names: Vec<&str> = fx["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|v| v.as_str().expect("name"))
        .collect();
    assert_eq!(
        model
            .joint_names()
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
        names,
        "joint order"
    );
    let mut data = model.make_data();
    let mut report = Report::default();
    let mut failures = Vec::new();
    let sv = |v: &Value| SVector::<f64, N>::from_column_slice(&vector(v));
    for case in fx["cases"].as_array().expect("cases") {
        let id = case["id"].as_u64().expect("id") as usize;
        let r = &case["results"];
        let out = evaluate_case(
            &model,
            &mut data,
            &sv(&case["q"]),
            &sv(&case["qd"]),
            &sv(&case["qdd"]),
            &sv(&case["tau"]),
        );
        let tol = 1e-9;
        let mut rec = |f: &str, e: f64, t: f64| report.record(f, e, id, t, &mut failures);
        rec("M", rel_err(&dm(&out.m), &matrix(&r["M"])), tol);
        rec("g", rel_err(&dm(&out.g), &col(&vector(&r["g"]))), tol);
        rec("nle", rel_err(&dm(&out.nle), &col(&vector(&r["nle"]))), tol);
        rec("C", rel_err(&dm(&out.c), &matrix(&r["C"])), tol);
        rec(
            "tau_rnea",
            rel_err(&dm(&out.tau_rnea), &col(&vector(&r["tau_rnea"]))),
            tol,
        );
        let qdd = out.qdd_aba.expect("M positive definite");
        rec(
            "qdd_aba",
            rel_err(&dm(&qdd), &col(&vector(&r["qdd_aba"]))),
            tol,
        );
        rec(
            "ee_pose.position",
            rel_err(
                &dm(&out.ee_position),
                &col(&vector(&r["ee_pose"]["position"])),
            ),
            tol,
        );
        rec(
            "ee_pose.rotation",
            rel_err(&dm(&out.ee_rotation), &matrix(&r["ee_pose"]["rotation"])),
            tol,
        );
        rec("J", rel_err(&dm(&out.j), &matrix(&r["J"])), tol);
        rec(
            "Jdot_qd",
            rel_err(&dm(&out.jdot_qd), &col(&vector(&r["Jdot_qd"]))),
            tol,
        );
        rec(
            "sigma_J",
            rel_err(&dm(&out.sigma_j), &col(&vector(&r["sigma_J"]))),
            tol,
        );
        let singular = case["singular"].as_bool().expect("singular");
        let rank = case["rank_J"].as_u64().expect("rank") as usize;
        rec("rank_J", (out.rank_j as f64 - rank as f64).abs(), 0.0);
        if !singular {
            rec("N1", rel_err(&dm(&out.n1), &matrix(&r["N1"])), tol);
        }
        match (&out.lambda, r["Lambda"].is_null()) {
            (Some(l), false) => {
                let cond = r["cond_Lambda"].as_f64().expect("cond");
                let tl = tol.max(1e-14 * cond);
                rec("Lambda", rel_err(&dm(l), &matrix(&r["Lambda"])), tl);
                let n3 = out.n3.expect("N3 with Lambda");
                rec("N3", rel_err(&dm(&n3), &matrix(&r["N3"])), tl);
                let oc = out.cond_lambda.expect("cond");
                rec("cond_Lambda", ((oc - cond) / cond).abs(), 1e-4);
            }
            (None, true) => {}
            (mine, _) => {
                rec("Lambda_nullness", 1.0, 0.0);
                let _ = mine;
            }
        }
        report.cases += 1;
    }
    assert!(
        failures.is_empty(),
        "{fixture}: {} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    report
}
