#!/usr/bin/env python3
"""Prints the comparison table from the JSON files compare_eval.sh wrote in DIR:
vdm_*.json, interp_*.json (eval_point --time) and casadi_*.json (four_wheel.py),
one of each per run.
Each cell is the median over runs of the per-run median ns/call; the spread
(min-max over runs) is in brackets."""
import glob
import json
import os
import statistics
import sys

d = sys.argv[1]
load = lambda pat: [json.load(open(f)) for f in sorted(glob.glob(os.path.join(d, pat)))]
vdm = load("vdm_*.json")
interp = load("interp_*.json")
cas = load("casadi_*.json")


def cell(xs):
    return f"{statistics.median(xs):.0f} [{min(xs):.0f}-{max(xs):.0f}]"


def rel(a, b):
    return max(abs(x - y) / max(abs(x), abs(y), 1e-300) for x, y in zip(a, b))


# The interpreted tape must give the compiled values too (same patterns).
for k in ["residual", "jacobian", "hessian"]:
    assert interp[0][f"{k}_pattern"] == vdm[0][f"{k}_pattern"] if k != "residual" else True
    print(f"interpreted vs compiled {k}: max rel diff {rel(interp[0][k], vdm[0][k]):.1e}")
c = cas[0]["check"]
print("CasADi vs vdm compiled:", ", ".join(f"{k} max rel diff {c[k]['max_rel_diff']:.1e}" for k in c),
      "-> agree to 1e-9" if all(r["agree_1e-9"] for r in cas) else "-> DISAGREE")
print(f"nnz jacobian vdm {c['jacobian']['nnz_vdm']} / CasADi {c['jacobian']['nnz_casadi']}, "
      f"hessian (lower) vdm {c['hessian']['nnz_vdm']} / CasADi {c['hessian']['nnz_casadi']}")
print(f"\nfour_wheel_lsd, one point, CasADi cse={cas[0]['cse']}; ns/call, median of {len(vdm)} runs [min-max of the run medians]\n")
print("| function | vdm compiled | vdm interpreted | CasADi C -O3 | vdm compiled / CasADi |")
print("|---|---|---|---|---|")
for k in ["residual", "jacobian", "hessian", "evaluate"]:
    a = [r["time_ns"][k] for r in vdm]
    i = [r["time_ns"][k] for r in interp]
    b = [x for r in cas for x in r["time_ns"][k]]
    ratio = statistics.median(a) / statistics.median(b) if b else float("nan")
    print(f"| {k} | {cell(a)} | {cell(i)} | {cell(b) if b else 'n/a'} | {ratio:.2f} |")
