#!/usr/bin/env python3
"""Element-wise check that corner90.py builds vdm's NLP.

Maps each given vdm-style solution JSON exactly onto the NLP unknowns (see
corner90.py), has vdm evaluate its own transcription at those points
(`vdm_nlp_eval`, a small Rust program beside this file that links the vdm
crates), evaluates the CasADi NLP at the same points, and compares: variable
and constraint bounds, scaling factors, vdm's start point (its `guess_from`
of --guess, or its default guess) against corner90.py's, and at every point
the objective, its gradient, every constraint row, the Jacobian and the
Hessian of the Lagrangian (sigma = 1, vdm_nlp_eval's multipliers), each over
the union of the two sparsity patterns. Prints JSON; exit 1 if any relative
difference exceeds --tol.

    python3 nlp_check.py --problem corner90_lsd --vdm-file models/corner90.vdm \\
        --eval target/release/vdm_nlp_eval --guess kin.json start.json lsd.json cas.json
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import casadi as ca
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import corner90 as c90  # noqa: E402


def arr(v):
    return np.array([float(x) for x in v])


def rel_diff(a, b):
    """Max |a-b| / max(|a|, |b|, 1e-300) elementwise, and where."""
    d = np.abs(a - b)
    s = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-300)
    r = np.where(d == 0, 0.0, d / s)
    i = int(np.argmax(r)) if r.size else 0
    return (float(r[i]) if r.size else 0.0), i, float(d.max() if d.size else 0.0)


def sparse_diff(pat_v, val_v, pat_c, val_c, symmetric=False):
    """Compare two sparse matrices given as (row, col) lists, over the union."""
    key = (lambda r, c: (max(r, c), min(r, c))) if symmetric else (lambda r, c: (r, c))
    A, B = {}, {}
    for (r, c), v in zip(pat_v, val_v):
        A[key(r, c)] = A.get(key(r, c), 0.0) + v
    for (r, c), v in zip(pat_c, val_c):
        B[key(r, c)] = B.get(key(r, c), 0.0) + v
    keys = sorted(set(A) | set(B))
    a = np.array([A.get(k, 0.0) for k in keys])
    b = np.array([B.get(k, 0.0) for k in keys])
    r, i, dmax = rel_diff(a, b)
    # relative to the largest entry of its row, to tell rounding from a real difference
    rowmax = {}
    for k, x, y in zip(keys, a, b):
        rowmax[k[0]] = max(rowmax.get(k[0], 0.0), abs(x), abs(y))
    rr = max((abs(x - y) / max(rowmax[k[0]], 1e-300) for k, x, y in zip(keys, a, b)), default=0.0)
    nz_v = sum(1 for v in A.values() if v != 0)
    nz_c = sum(1 for v in B.values() if v != 0)
    return {"max_rel_diff": r, "at": list(keys[i]) if keys else None, "max_abs_diff": dmax,
            "max_diff_rel_to_row_max": rr, "nonzeros_vdm": nz_v, "nonzeros_casadi": nz_c,
            "pattern_vdm": len(A), "pattern_casadi": len(B)}


def compare(out, tr, vd, fun, x0, what, names, pts, worst):
    """Compares vdm's NLP (`vd`, vdm_nlp_eval's output at `pts`) with the
    CasADi one (`tr`, `fun` = (f, grad f, g, J, tril H) of (x, lambda)) into
    `out`: variable and row bounds (same infinities, same signs), scale
    factors, the start point `x0` (`what` it is), and at every point the
    objective, its gradient, the rows, the Jacobian and the Hessian of the
    Lagrangian over the union of the patterns. Returns the worst of `worst`
    and every difference that decides the check."""

    def check(name, r):
        nonlocal worst
        worst = max(worst, r[0])
        out[name] = {"max_rel_diff": r[0], "at": r[1], "max_abs_diff": r[2]}

    same_inf = lambda u, v: bool(np.all(np.isinf(u) == np.isinf(v)) and
                                 np.all(np.sign(u[np.isinf(u)]) == np.sign(v[np.isinf(v)])))
    for name, ours in [("x_lower", tr.x_lo), ("x_upper", tr.x_hi), ("g_lower", tr.g_lo),
                       ("g_upper", tr.g_hi)]:
        theirs = arr(vd[name])
        fin = np.isfinite(theirs) & np.isfinite(ours)
        check(name, rel_diff(theirs[fin], ours[fin]))
        out[name]["same_infinities"] = same_inf(theirs, ours)
        if not out[name]["same_infinities"]:
            worst = np.inf
    check("x_scale", rel_diff(arr(vd["x_scale"]), tr.x_scale))
    check("g_scale", rel_diff(arr(vd["g_scale"]), tr.g_scale))
    check("start_point", rel_diff(arr(vd["x0"]), x0))
    out["start_point"]["what"] = what

    jp = [tuple(e) for e in vd["jac_pattern"]]
    hp = [tuple(e) for e in vd["hess_pattern"]]
    lv = arr(vd["lambda"])
    out["points"] = []
    for name, xv, ev in zip(names, pts, vd["evals"]):
        fv, gr, gv, J, H = fun(xv, lv)
        Jt, Ht = J.sparsity().get_triplet(), H.sparsity().get_triplet()
        res = {"point": name}
        r = rel_diff(np.array([ev["f"]]), np.array([float(fv)]))
        res["objective"] = {"vdm": ev["f"], "casadi": float(fv), "rel_diff": r[0]}
        worst = max(worst, r[0])
        gt, go = arr(ev["grad"]), np.array(gr).ravel()
        r = rel_diff(gt, go)
        res["gradient"] = {"max_rel_diff": r[0], "at": r[1], "max_abs_diff": r[2],
                           "max_abs_diff_rel_to_max": r[2] / max(np.max(np.abs(gt)), 1e-300)}
        # absolute differences matter for residuals near 0: report both
        gtheirs, gours = arr(ev["g"]), np.array(gv).ravel()
        r = rel_diff(gtheirs, gours)
        res["constraints"] = {"max_rel_diff": r[0], "at": r[1], "max_abs_diff": r[2],
                              "max_abs_diff_scaled": float(np.max(np.abs(gtheirs - gours) * tr.g_scale))}
        res["jacobian"] = sparse_diff(jp, arr(ev["jac"]), list(zip(*Jt)), np.array(J.nonzeros()))
        res["hessian"] = sparse_diff(hp, arr(ev["hess"]), list(zip(*Ht)), np.array(H.nonzeros()),
                                     symmetric=True)
        worst = max(worst, res["gradient"]["max_abs_diff_rel_to_max"],
                    res["jacobian"]["max_diff_rel_to_row_max"],
                    res["hessian"]["max_diff_rel_to_row_max"],
                    res["constraints"]["max_abs_diff_scaled"] / max(1.0, np.max(np.abs(gours))))
        out["points"].append(res)
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--problem", required=True)
    ap.add_argument("--vdm-file", required=True, help="the .vdm file holding the problem")
    ap.add_argument("--eval", required=True, help="the vdm_nlp_eval binary")
    ap.add_argument("--guess", help="the guess file vdm's start point is interpolated from")
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("points", nargs="+", help="vdm-style solution JSONs of this problem and grid")
    a = ap.parse_args()

    P = c90.load_params()
    prob = dict(c90.problems(P)[a.problem], name=a.problem)
    model = c90.make_model(prob["model"])
    tr = c90.Transcription(prob, model, prob["N"], P)
    x, f, g = tr.build(sx=True)
    lam = ca.MX.sym("lam", g.shape[0])
    hess = ca.tril(ca.hessian(f + ca.dot(lam, g), x)[0])
    fun = ca.Function("all", [x, lam], [f, ca.gradient(f, x), g, ca.jacobian(g, x), hess],
                      {"cse": True}).expand()

    pts = []
    for p in a.points:
        xv, _ = tr.point_of(json.load(open(p)))
        pts.append(list(map(float, xv)))
    with tempfile.TemporaryDirectory() as d:
        pf = os.path.join(d, "points.json")
        json.dump({"points": pts}, open(pf, "w"))
        cmd = [a.eval, a.vdm_file, a.problem, pf] + ([a.guess] if a.guess else [])
        vd = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)

    out = {"problem": a.problem, "vdm_model": vd["model"], "n": [vd["n"], tr.n],
           "m": [vd["m"], len(tr.g_lo)]}

    ours0 = tr.guess(json.load(open(a.guess)) if a.guess else None)
    what = "vdm guess_from(--guess)" if a.guess else "vdm default guess"
    worst = compare(out, tr, vd, fun, ours0, what, a.points, pts, 0.0)
    out["worst"] = worst
    out["agree"] = bool(worst <= a.tol)
    json.dump(out, sys.stdout, indent=1)
    print()
    sys.exit(0 if out["agree"] else 1)


if __name__ == "__main__":
    main()
