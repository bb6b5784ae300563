#!/usr/bin/env python3
"""Element-wise check that lap.py builds vdm's NLP of catalunya_lsd (or of
another flying lap of the four-wheel model, `--problem`).

Has vdm evaluate its own transcription (`vdm_nlp_eval`, which links the vdm
crates) and compares it with lap.py's CasADi NLP: the model's variables and
rows (names, bounds, nominals) and parameters; the variable and constraint
bounds and the scaling factors of the NLP; and at every point the objective,
its gradient, every constraint row, the Jacobian and the Hessian of the
Lagrangian (sigma = 1, vdm_nlp_eval's multipliers 1 + 1e-3 i), the last two
over the union of the two sparsity patterns. The points are vdm's start
point (guess_from(--guess), which lap.py takes over) and the NLP vectors of
the given files ({"points": [[x...], ...]}: `vdm_nlp_eval --solve --x-out`,
`lap.py --x-out`). Prints JSON; exit 1 if a difference exceeds --tol.

    python3 lap_check.py --eval BIN --guess seed465.json [--nodes N] vdm_x.json cas_x.json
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
import lap  # noqa: E402
from nlp_check import compare  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--eval", required=True, help="the vdm_nlp_eval binary")
    ap.add_argument("--guess", required=True, help="the file vdm's start point is interpolated from")
    ap.add_argument("--problem", default=lap.PROBLEM, choices=lap.LSD_LAPS)
    ap.add_argument("--nodes", type=int)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("points", nargs="*", help="JSON files of NLP points ({\"points\": [x, ...]})")
    a = ap.parse_args()
    lap.PROBLEM = a.problem

    consts = lap.export(a.eval, a.guess, a.nodes)
    P = lap.load_params()
    tr = lap.LapTranscription(consts, P)
    m = tr.m
    x, f, g = tr.build(sx=True)
    lam = ca.MX.sym("lam", g.shape[0])
    hess = ca.tril(ca.hessian(f + ca.dot(lam, g), x)[0])
    fun = ca.Function("all", [x, lam], [f, ca.gradient(f, x), g, ca.jacobian(g, x), hess],
                      {"cse": True}).expand()

    x0 = np.array(consts["x0"], float)
    pts, names = [list(map(float, x0))], ["vdm start: guess_from(%s)" % a.guess]
    for p in a.points:
        for k, xv in enumerate(json.load(open(p))["points"]):
            pts.append([float(v) for v in xv])
            names.append(p if k == 0 else "%s[%d]" % (p, k))
    with tempfile.TemporaryDirectory() as d:
        pf = os.path.join(d, "points.json")
        json.dump({"points": pts}, open(pf, "w"))
        cmd = [a.eval] + (["--nodes", str(a.nodes)] if a.nodes else []) + \
            [lap.VDM_FILE, lap.PROBLEM, pf, a.guess]
        vd = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)

    out = {"problem": lap.PROBLEM, "intervals": tr.N, "vdm_model": vd["model"],
           "n": [vd["n"], tr.n], "m": [vd["m"], len(tr.g_lo)]}
    worst = 0.0 if (vd["n"], vd["m"]) == (tr.n, len(tr.g_lo)) else np.inf

    # The model: variables and rows in vdm's order, with their bounds and nominals.
    fl = lambda v: float(v)
    vv = consts["vars"]
    ours_v = m.vars + [(n, -np.inf, np.inf, 1.0, 0.0) for n in m.INPUTS]
    model_diff = {
        "var_names": [v["name"] for v in vv] == [v[0] for v in ours_v],
        "var_bounds": max(max(abs(fl(v["lower"]) - o[1]) if fl(v["lower"]) != o[1] else 0.0,
                              abs(fl(v["upper"]) - o[2]) if fl(v["upper"]) != o[2] else 0.0)
                          for v, o in zip(vv, ours_v)),
        "var_nominals": max(abs(v["nominal"] - o[3]) for v, o in zip(vv, ours_v)),
        "row_names": [r["name"] for r in consts["rows"]] == m.rows,
        "row_nominals": max(abs(r["nominal"] - n) for r, n in zip(consts["rows"], m.row_nominal)),
        "periodic": consts["periodic"] == [nm for _, _, nm in tr.periodic],
    }
    pd = [abs(v - P[name]) for _, name, v in consts["params"]]
    model_diff["params_max_abs_diff"] = max(pd)
    out["model"] = model_diff
    if not (model_diff["var_names"] and model_diff["row_names"] and model_diff["periodic"]):
        worst = np.inf
    worst = max(worst, model_diff["var_bounds"], model_diff["var_nominals"],
                model_diff["row_nominals"], model_diff["params_max_abs_diff"])

    what = "vdm guess_from(--guess), exported and taken over by lap.py"
    worst = compare(out, tr, vd, fun, x0, what, names, pts, worst)
    out["worst"] = worst
    out["agree"] = bool(worst <= a.tol)
    json.dump(out, sys.stdout, indent=1)
    print()
    sys.exit(0 if out["agree"] else 1)


if __name__ == "__main__":
    main()
