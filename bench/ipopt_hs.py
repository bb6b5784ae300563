#!/usr/bin/env python3
"""IPOPT (through CasADi, MUMPS) on the Hock-Schittkowski problems of vdm's
solver tests.

Every problem is written exactly as in runtime/tests/nlp_hs_problems.rs:
objective, constraint rows (in the same order and scaling, including the
duplicated HS028 row and the dependent HS048 row), bounds and published
starting point. IPOPT runs with its defaults (exact Hessian from CasADi's
automatic differentiation, MUMPS) except print_level 0 / print_time false.

vdm solves HS013 with bound_relax_factor = 0 (see runtime/tests/nlp_hs.rs);
IPOPT is run on HS013 twice: with the defaults, and with
bound_relax_factor = 0 as vdm does.

Prints a JSON list of {problem, status, iterations, objective, published,
rel_err, ok, ...}; `ok` applies the Rust test's check (success, objective
within 1e-6 relative of the published optimum, absolute where it is 0,
constraint violation <= 1e-6).

    python3 bench/ipopt_hs.py
"""
import json
import math
import sys

import casadi as ca

INF = math.inf
sqrt = math.sqrt


def P(name, x0, xl, xu, gl, gu, obj, con, f_star, opts=None):
    return dict(name=name, x0=x0, xl=xl, xu=xu, gl=gl, gu=gu, obj=obj,
                con=con, f_star=f_star, opts=opts or {})


def none(x):
    return []


def hs028_con(x):
    return [x[0] + 2 * x[1] + 3 * x[2] - 1]


def hs048_con(x):
    return [x[0] + x[1] + x[2] + x[3] + x[4] - 5, x[2] - 2 * (x[3] + x[4]) + 3]


def hs048_dep_con(x):
    g0, g1 = hs048_con(x)
    return [g0, g1, g0 + g1]


hs013 = dict(x0=[-2.0, -2.0], xl=[0.0, 0.0], xu=[INF] * 2, gl=[0.0], gu=[INF],
             obj=lambda x: (x[0] - 2) ** 2 + x[1] ** 2,
             con=lambda x: [(1 - x[0]) ** 3 - x[1]], f_star=1.0)

PROBLEMS = [
    P("HS001", [-2.0, 1.0], [-INF, -1.5], [INF, INF], [], [],
      lambda x: 100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2, none, 0.0),
    P("HS006", [-1.2, 1.0], [-INF] * 2, [INF] * 2, [0.0], [0.0],
      lambda x: (1 - x[0]) ** 2, lambda x: [10 * (x[1] - x[0] ** 2)], 0.0),
    P("HS007", [2.0, 2.0], [-INF] * 2, [INF] * 2, [0.0], [0.0],
      lambda x: ca.log(1 + x[0] ** 2) - x[1],
      lambda x: [(1 + x[0] ** 2) ** 2 + x[1] ** 2 - 4], -sqrt(3.0)),
    P("HS010", [-10.0, 10.0], [-INF] * 2, [INF] * 2, [0.0], [INF],
      lambda x: x[0] - x[1],
      lambda x: [-3 * x[0] ** 2 + 2 * x[0] * x[1] - x[1] ** 2 + 1], -1.0),
    P("HS011", [4.9, 0.1], [-INF] * 2, [INF] * 2, [0.0], [INF],
      lambda x: (x[0] - 5) ** 2 + x[1] ** 2 - 25,
      lambda x: [-(x[0] ** 2) + x[1]], -8.498464223),
    P("HS013", **hs013),
    P("HS013 (bound_relax_factor=0, as vdm)", **hs013,
      opts={"bound_relax_factor": 0.0}),
    P("HS014", [2.0, 2.0], [-INF] * 2, [INF] * 2, [0.0, 0.0], [0.0, INF],
      lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2,
      lambda x: [x[0] - 2 * x[1] + 1, -(x[0] ** 2) / 4 - x[1] ** 2 + 1],
      9.0 - 2.875 * sqrt(7.0)),
    P("HS015", [-2.0, 1.0], [-INF] * 2, [0.5, INF], [0.0, 0.0], [INF, INF],
      lambda x: 100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2,
      lambda x: [x[0] * x[1] - 1, x[0] + x[1] ** 2], 306.5),
    P("HS021", [-1.0, -1.0], [2.0, -50.0], [50.0, 50.0], [0.0], [INF],
      lambda x: 0.01 * x[0] ** 2 + x[1] ** 2 - 100,
      lambda x: [10 * x[0] - x[1] - 10], -99.96),
    P("HS028", [-4.0, 1.0, 1.0], [-INF] * 3, [INF] * 3, [0.0], [0.0],
      lambda x: (x[0] + x[1]) ** 2 + (x[1] + x[2]) ** 2, hs028_con, 0.0),
    P("HS028 (duplicated constraint)", [-4.0, 1.0, 1.0], [-INF] * 3, [INF] * 3,
      [0.0, 0.0], [0.0, 0.0],
      lambda x: (x[0] + x[1]) ** 2 + (x[1] + x[2]) ** 2,
      lambda x: [x[0] + 2 * x[1] + 3 * x[2] - 1,
                 2 * x[0] + 4 * x[1] + 6 * x[2] - 2], 0.0),
    P("HS032", [0.1, 0.7, 0.2], [0.0] * 3, [INF] * 3, [0.0, 0.0], [INF, 0.0],
      lambda x: (x[0] + 3 * x[1] + x[2]) ** 2 + 4 * (x[0] - x[1]) ** 2,
      lambda x: [6 * x[1] + 4 * x[2] - x[0] ** 3 - 3, 1 - x[0] - x[1] - x[2]],
      1.0),
    P("HS035", [0.5] * 3, [0.0] * 3, [INF] * 3, [0.0], [INF],
      lambda x: (9 - 8 * x[0] - 6 * x[1] - 4 * x[2] + 2 * x[0] ** 2
                 + 2 * x[1] ** 2 + x[2] ** 2 + 2 * x[0] * x[1] + 2 * x[0] * x[2]),
      lambda x: [3 - x[0] - x[1] - 2 * x[2]], 1.0 / 9.0),
    P("HS038", [-3.0, -1.0, -3.0, -1.0], [-10.0] * 4, [10.0] * 4, [], [],
      lambda x: (100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2
                 + 90 * (x[3] - x[2] ** 2) ** 2 + (1 - x[2]) ** 2
                 + 10.1 * ((x[1] - 1) ** 2 + (x[3] - 1) ** 2)
                 + 19.8 * (x[1] - 1) * (x[3] - 1)), none, 0.0),
    P("HS039", [2.0] * 4, [-INF] * 4, [INF] * 4, [0.0, 0.0], [0.0, 0.0],
      lambda x: -x[0],
      lambda x: [x[1] - x[0] ** 3 - x[2] ** 2, x[0] ** 2 - x[1] - x[3] ** 2],
      -1.0),
    P("HS040", [0.8] * 4, [-INF] * 4, [INF] * 4, [0.0] * 3, [0.0] * 3,
      lambda x: -(x[0] * x[1] * x[2] * x[3]),
      lambda x: [x[0] ** 3 + x[1] ** 2 - 1, x[0] ** 2 * x[3] - x[2],
                 x[3] ** 2 - x[1]], -0.25),
    P("HS043", [0.0] * 4, [-INF] * 4, [INF] * 4, [0.0] * 3, [INF] * 3,
      lambda x: (x[0] ** 2 + x[1] ** 2 + 2 * x[2] ** 2 + x[3] ** 2
                 - 5 * x[0] - 5 * x[1] - 21 * x[2] + 7 * x[3]),
      lambda x: [8 - x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - x[3] ** 2
                 - x[0] + x[1] - x[2] + x[3],
                 10 - x[0] ** 2 - 2 * x[1] ** 2 - x[2] ** 2 - 2 * x[3] ** 2
                 + x[0] + x[3],
                 5 - 2 * x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - 2 * x[0] + x[1]
                 + x[3]], -44.0),
    P("HS046", [0.5 * sqrt(2.0), 1.75, 0.5, 2.0, 2.0], [-INF] * 5, [INF] * 5,
      [0.0] * 2, [0.0] * 2,
      lambda x: ((x[0] - x[1]) ** 2 + (x[2] - 1) ** 2 + (x[3] - 1) ** 4
                 + (x[4] - 1) ** 6),
      lambda x: [x[0] ** 2 * x[3] + ca.sin(x[3] - x[4]) - 1,
                 x[1] + x[2] ** 4 * x[3] ** 2 - 2], 0.0),
    P("HS048", [3.0, 5.0, -3.0, 2.0, -2.0], [-INF] * 5, [INF] * 5,
      [0.0] * 2, [0.0] * 2,
      lambda x: (x[0] - 1) ** 2 + (x[1] - x[2]) ** 2 + (x[3] - x[4]) ** 2,
      hs048_con, 0.0),
    P("HS048 (dependent third row)", [3.0, 5.0, -3.0, 2.0, -2.0], [-INF] * 5,
      [INF] * 5, [0.0] * 3, [0.0] * 3,
      lambda x: (x[0] - 1) ** 2 + (x[1] - x[2]) ** 2 + (x[3] - x[4]) ** 2,
      hs048_dep_con, 0.0),
    P("HS065", [-5.0, 5.0, 0.0], [-4.5, -4.5, -5.0], [4.5, 4.5, 5.0], [0.0],
      [INF],
      lambda x: ((x[0] - x[1]) ** 2 + (x[0] + x[1] - 10) ** 2 / 9
                 + (x[2] - 5) ** 2),
      lambda x: [48 - x[0] ** 2 - x[1] ** 2 - x[2] ** 2], 0.9535288567),
    P("HS071", [1.0, 5.0, 5.0, 1.0], [1.0] * 4, [5.0] * 4, [25.0, 40.0],
      [INF, 40.0],
      lambda x: x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
      lambda x: [x[0] * x[1] * x[2] * x[3],
                 x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[3] ** 2], 17.0140173),
    P("HS076", [0.5] * 4, [0.0] * 4, [INF] * 4, [0.0] * 3, [INF] * 3,
      lambda x: (x[0] ** 2 + 0.5 * x[1] ** 2 + x[2] ** 2 + 0.5 * x[3] ** 2
                 - x[0] * x[2] + x[2] * x[3] - x[0] - 3 * x[1] + x[2] - x[3]),
      lambda x: [5 - x[0] - 2 * x[1] - x[2] - x[3],
                 4 - 3 * x[0] - x[1] - 2 * x[2] + x[3],
                 x[1] + 4 * x[2] - 1.5], -4.681818181),
    P("HS078", [-2.0, 1.5, 2.0, -1.0, -1.0], [-INF] * 5, [INF] * 5, [0.0] * 3,
      [0.0] * 3,
      lambda x: x[0] * x[1] * x[2] * x[3] * x[4],
      lambda x: [x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[3] ** 2 + x[4] ** 2 - 10,
                 x[1] * x[2] - 5 * x[3] * x[4],
                 x[0] ** 3 + x[1] ** 3 + 1], -2.91970041),
    P("HS079", [2.0] * 5, [-INF] * 5, [INF] * 5, [0.0] * 3, [0.0] * 3,
      lambda x: ((x[0] - 1) ** 2 + (x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 2
                 + (x[2] - x[3]) ** 4 + (x[3] - x[4]) ** 4),
      lambda x: [x[0] + x[1] ** 2 + x[2] ** 3 - 2 - 3 * sqrt(2.0),
                 x[1] - x[2] ** 2 + x[3] + 2 - 2 * sqrt(2.0),
                 x[0] * x[4] - 2], 0.0787768209),
]


def solve(p):
    n = len(p["x0"])
    x = ca.SX.sym("x", n)
    xs = [x[i] for i in range(n)]
    g = p["con"](xs)
    nlp = {"x": x, "f": p["obj"](xs)}
    if g:
        nlp["g"] = ca.vertcat(*g)
    # sb = "yes" only suppresses the Ipopt banner (it would go to stdout).
    ipopt = {"print_level": 0, "sb": "yes"}
    ipopt.update(p["opts"])
    s = ca.nlpsol("s", "ipopt", nlp, {"print_time": False, "ipopt": ipopt})
    args = {"x0": p["x0"], "lbx": p["xl"], "ubx": p["xu"]}
    if g:
        args["lbg"] = p["gl"]
        args["ubg"] = p["gu"]
    r = s(**args)
    st = s.stats()
    f = float(r["f"])
    xv = [float(v) for v in ca.DM(r["x"]).full().ravel()]
    viol = 0.0
    if g:
        gv = ca.DM(r["g"]).full().ravel()
        for gi, lo, hi in zip(gv, p["gl"], p["gu"]):
            viol = max(viol, float(lo - gi), float(gi - hi))
    for xi, lo, hi in zip(xv, p["xl"], p["xu"]):
        viol = max(viol, lo - xi, xi - hi)
    fs = p["f_star"]
    rel = abs(f - fs) / max(abs(fs), 1.0)
    ok = bool(st["success"]) and bool(rel <= 1e-6) and bool(viol <= 1e-6)
    return {
        "problem": p["name"], "n": n, "m": len(g),
        "status": st["return_status"], "iterations": int(st["iter_count"]),
        "objective": f, "published": fs, "rel_err": rel,
        "violation": viol, "ok": ok, "x": xv, "options": p["opts"],
    }


def main():
    out = [solve(p) for p in PROBLEMS]
    json.dump(out, sys.stdout, indent=1)
    print()
    bad = [r["problem"] for r in out if not r["ok"]]
    print(f"casadi {ca.__version__}; total iterations "
          f"{sum(r['iterations'] for r in out)}; not matching the published "
          f"optimum or not solved: {bad or 'none'}", file=sys.stderr)


if __name__ == "__main__":
    main()
