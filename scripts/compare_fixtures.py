#!/usr/bin/env python3
"""Compare two fixture files case by case.

    python3 scripts/compare_fixtures.py NEW.json REFERENCE.json [--tol 1e-9]

Cases are matched by id and must have the same inputs (q, qd, qdd, tau). Every
field of `results` is compared with the relative error
max|a - b| / max(1, max|b|). Lambda and N3 use max(tol, 1e-14 * cond_Lambda)
since their round-off grows with the conditioning of J M^-1 J^T; the other
fields use `tol`. Prints the largest error per field and exits non-zero if a
tolerance is exceeded or the files disagree on the model description.
"""

import argparse
import json
import sys

import numpy as np

FIELDS = ["M", "g", "nle", "C", "tau_rnea", "qdd_aba", "ee_pose.position", "ee_pose.rotation",
          "J", "Jdot_qd", "sigma_J", "N1", "Lambda", "N3", "cond_Lambda"]


def get(res, key):
    for part in key.split("."):
        res = res[part]
    return res


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return float("inf")
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("new")
    ap.add_argument("ref")
    ap.add_argument("--tol", type=float, default=1e-9)
    args = ap.parse_args()
    a, b = json.load(open(args.new)), json.load(open(args.ref))
    bad = []
    for key in ["joint_names", "locked_joints", "gravity"]:
        if a[key] != b[key]:
            bad.append(f"{key} differs: {a[key]} vs {b[key]}")
    for key in ["lower", "upper", "continuous", "effort"]:
        if a["joint_limits"][key] != b["joint_limits"][key]:
            bad.append(f"joint_limits.{key} differs")
    ref_cases = {c["id"]: c for c in b["cases"]}
    if sorted(ref_cases) != sorted(c["id"] for c in a["cases"]):
        bad.append("case ids differ")
    worst = {f: (0.0, None) for f in FIELDS}
    for ca in a["cases"]:
        cb = ref_cases.get(ca["id"])
        if cb is None:
            continue
        for k in ["kind", "within_limits", "singular", "rank_J", "q", "qd", "qdd", "tau"]:
            if ca[k] != cb[k]:
                bad.append(f"case {ca['id']}: {k} differs")
        cond = cb["results"]["cond_Lambda"]
        for f in FIELDS:
            x, y = get(ca["results"], f), get(cb["results"], f)
            if x is None or y is None:
                if (x is None) != (y is None):
                    bad.append(f"case {ca['id']}: {f} null in one file only")
                continue
            if f == "cond_Lambda":
                e = abs(x - y) / abs(y)  # relative; conditioning itself is ill-conditioned
                tol = max(args.tol, 1e-14 * cond) * 1e3
            else:
                e = rel(x, y)
                tol = max(args.tol, 1e-14 * cond) if f in ("Lambda", "N3") else args.tol
            if e > worst[f][0]:
                worst[f] = (e, ca["id"])
            if e > tol:
                bad.append(f"case {ca['id']}: {f} error {e:.3e} > {tol:.3e}")
    for f in FIELDS:
        e, cid = worst[f]
        print(f"{f:18s} max rel err {e:.3e}" + (f"  (case {cid})" if cid is not None else ""))
    if bad:
        print("\n".join(bad[:50]), file=sys.stderr)
        sys.exit(1)
    print("OK")


if __name__ == "__main__":
    main()
