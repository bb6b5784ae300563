#!/usr/bin/env python3
"""four_wheel_lsd (PROBLEMS.md sections 1-2) in CasADi SX, in vdm's variable
order and implicit-DAE residual form (models/four_wheel.vdm: each row is
lhs - rhs of an equation, in file order, then the constraint row a*b - pedal_eps).

Generates C for the residual F(v, p), its Jacobian, the lower triangle of the
Hessian of lambda^T F and all three at once, compiles it with
gcc -O3 -march=native -shared -fPIC together with a small timing loop
(harness.c, a separate translation unit so nothing is inlined or hoisted),
loads it with ctypes, checks the values against vdm's at the point printed by
`eval_point` (--point), and prints JSON: the check and the median time per call.

    python3 four_wheel.py --point point.json [--calls N] [--runs R] [--build DIR] [--no-cse]
"""
import argparse
import ctypes
import json
import os
import subprocess
import sys
import tomllib

import casadi as ca

HERE = os.path.dirname(os.path.abspath(__file__))
TOML = os.path.join(HERE, "../../models/fsae.toml")
BATCH = 100  # calls per timed batch, as in eval_point.rs

STATES = ["X", "Y", "psi", "u", "v", "r", "omega11", "omega12", "omega21", "omega22"]
ALGEBRAICS = ["Z11", "Z12", "Z21", "Z22", "T21", "T22", "Td"]
CONTROLS = ["dv", "a", "b"]
VAR_NAMES = [f"der({s})" for s in STATES] + STATES + ALGEBRAICS + CONTROLS


def model(v, P, mu_d_name="mu_lsd"):
    """The rows of four_wheel_lsd at v (SX vector), parameters P (dict name -> SX)."""
    V = {n: v[i] for i, n in enumerate(VAR_NAMES)}
    d = lambda s: V[f"der({s})"]
    m, g, Jz, a1, a2, t1, t2, H, q1, q2 = (P[k] for k in "m g Jz a1 a2 t1 t2 H q1 q2".split())
    R, Jt, fr, Je, Jh, gear = (P[k] for k in "R Jt fr Je Jh gear".split())
    X, Y, psi, u, vy, r = (V[k] for k in ["X", "Y", "psi", "u", "v", "r"])
    om = {w: V[f"omega{w}"] for w in ["11", "12", "21", "22"]}
    Z = {w: V[f"Z{w}"] for w in ["11", "12", "21", "22"]}
    T21, T22, Td, dv, a, b = (V[k] for k in ["T21", "T22", "Td", "dv", "a", "b"])
    l = a1 + a2
    mu_d = P[mu_d_name]

    ax = d("u") - vy * r
    ay = d("v") + u * r

    # Steering (3.4).
    tdv = P["tau1"] * dv
    ack = P["eps1"] * t1 / (2 * l) * tdv**2
    delta = {"11": -P["delta0"] + tdv + ack, "12": P["delta0"] + tdv - ack, "21": 0, "22": 0}

    # Wheel-centre velocities (3.10), slips (2.8, 3.11, 3.12), combined MF (2.21-2.26).
    vel = {"11": (u - r * t1 / 2, vy + r * a1), "12": (u + r * t1 / 2, vy + r * a1),
           "21": (u - r * t2 / 2, vy - r * a2), "22": (u + r * t2 / 2, vy - r * a2)}
    B, C, E = P["B"], P["C"], P["E"]
    Fx, Fy = {}, {}
    for w, (Vx, Vy) in vel.items():
        cd, sd = ca.cos(delta[w]), ca.sin(delta[w])
        Vax = Vx * cd + Vy * sd
        Vay = Vy * cd - Vx * sd
        sx = (Vax - om[w] * R) / (om[w] * R)
        sy = Vay / (om[w] * R)
        s = ca.sqrt(sx**2 + sy**2 + P["eps_slip"] ** 2)
        D = (P["mu_0"] + P["mu_slope"] * Z[w]) * Z[w]
        Ft = D * ca.sin(C * ca.atan(B * s - E * (B * s - ca.atan(B * s))))
        Fx[w] = -(sx / s) * Ft
        Fy[w] = -P["ks"] * (sy / s) * Ft

    # Body-frame forces (3.8).
    bx = lambda w: Fx[w] * ca.cos(delta[w]) - Fy[w] * ca.sin(delta[w])
    by = lambda w: Fx[w] * ca.sin(delta[w]) + Fy[w] * ca.cos(delta[w])
    X1, Y1, dX1 = bx("11") + bx("12"), by("11") + by("12"), (bx("12") - bx("11")) / 2
    X2, Y2, dX2 = Fx["21"] + Fx["22"], Fy["21"] + Fy["22"], (Fx["22"] - Fx["21"]) / 2

    # Aerodynamics (3.5, 3.6) and vertical loads (3.13-3.22).
    half_rho_Sa_u2 = P["rho"] * P["Sa"] * u**2 / 2
    Xa, Z1a, Z2a = P["Cx"] * half_rho_Sa_u2, P["Cz1"] * half_rho_Sa_u2, P["Cz2"] * half_rho_Sa_u2
    Z10, Z20, dZ = m * g * a2 / l, m * g * a1 / l, -m * ax * H / l
    k1 = P["ks_phi1"] + P["kp_phi1"]
    k2 = P["ks_phi2"] + P["kp_phi2"]
    k = k1 + k2
    q = (a2 * q1 + a1 * q2) / l
    kp1, kp2 = P["kp_phi1"], P["kp_phi2"]
    dZ1 = ((k1 / k) * (Y1 + Y2) * (H - q) + Y1 * q1 + (k1 * k2 / k) * (Y2 * q2 / kp2 - Y1 * q1 / kp1)) / t1
    dZ2 = ((k2 / k) * (Y1 + Y2) * (H - q) + Y2 * q2 + (k1 * k2 / k) * (Y1 * q1 / kp1 - Y2 * q2 / kp2)) / t2

    # Engine, differential (3.23-3.39), brakes (3.40-3.41), rolling resistance.
    omega_e = gear * (om["21"] + om["22"]) / 2
    p_lim, n_lim = P["Pn"] / omega_e, P["Tn"]
    Te = a * (n_lim + p_lim - ca.sqrt((n_lim - p_lim) ** 2 + P["eps_T"] ** 2)) / 2
    brake = lambda share, w: b * share * P["Tft"] * ca.tanh(10 * om[w])
    front, rear = P["kb"] / 2, (1 - P["kb"]) / 2
    rolling = lambda w: fr * Z[w] * R * ca.tanh(10 * om[w])
    dom2 = (d("omega21") + d("omega22")) / 2

    rows = [
        Z["11"] - ((Z10 - Z1a + dZ) / 2 - dZ1),                      # load11
        Z["12"] - ((Z10 - Z1a + dZ) / 2 + dZ1),                      # load12
        Z["21"] - ((Z20 - Z2a - dZ) / 2 - dZ2),                      # load21
        Z["22"] - ((Z20 - Z2a - dZ) / 2 + dZ2),                      # load22
        d("X") - (u * ca.cos(psi) - vy * ca.sin(psi)),               # kin_x
        d("Y") - (u * ca.sin(psi) + vy * ca.cos(psi)),               # kin_y
        d("psi") - r,                                                # kin_psi
        m * ax - (X1 + X2 - Xa),                                     # longitudinal
        m * ay - (Y1 + Y2),                                          # lateral
        Jz * d("r") - (Y1 * a1 - Y2 * a2 + dX1 * t1 + dX2 * t2),     # yaw
        Je * gear * dom2 - (Te - Td),                                # engine
        Jh * dom2 - (gear * Td - T21 - T22),                         # cage
        T21 - T22 * mu_d ** ca.tanh(10 * (om["21"] - om["22"])),     # differential
        Jt * d("omega11") - (-brake(front, "11") - rolling("11") - Fx["11"] * R),        # spin11
        Jt * d("omega12") - (-brake(front, "12") - rolling("12") - Fx["12"] * R),        # spin12
        Jt * d("omega21") - (T21 - brake(rear, "21") - rolling("21") - Fx["21"] * R),  # spin21
        Jt * d("omega22") - (T22 - brake(rear, "22") - rolling("22") - Fx["22"] * R),  # spin22
        a * b - P["pedal_eps"],                                      # pedals: a*b - pedal_eps <= 0
    ]
    return ca.vertcat(*rows)


def load_params(names, defaults):
    """Values of the parameters `names` from fsae.toml (flattened: key -> value);
    a parameter fsae.toml lacks (pedal_eps) takes its default from the model (`defaults`)."""
    with open(TOML, "rb") as f:
        flat = {k: val for group in tomllib.load(f).values() for k, val in group.items()}
    return [float(flat.get(n, d)) for n, d in zip(names, defaults)]


def build(point, build_dir, cse):
    """The CasADi functions, generated C, compiled library and output sparsities."""
    assert point["var_names"] == VAR_NAMES, "variable order differs from vdm's"
    pnames = point["param_names"]
    v = ca.SX.sym("v", len(VAR_NAMES))
    p = ca.SX.sym("p", len(pnames))
    lam = ca.SX.sym("lam", len(point["lambda"]))
    F = model(v, {n: p[i] for i, n in enumerate(pnames)})
    J = ca.jacobian(F, v)
    Hl = ca.tril(ca.hessian(ca.dot(lam, F), v)[0])
    opts = {"cse": cse}
    funs = [ca.Function("fw_res", [v, p], [F], opts), ca.Function("fw_jac", [v, p], [J], opts),
            ca.Function("fw_hes", [v, p, lam], [Hl], opts), ca.Function("fw_all", [v, p, lam], [F, J, Hl], opts)]
    os.makedirs(build_dir, exist_ok=True)
    cg = ca.CodeGenerator("fw_casadi.c", {"with_header": True})
    for f in funs:
        cg.add(f)
    c_file = os.path.join(build_dir, "fw_casadi.c")
    old = open(c_file).read() if os.path.exists(c_file) else None
    cg.generate(build_dir + os.sep)
    so = os.path.join(build_dir, "fw_casadi.so")
    harness = os.path.join(HERE, "harness.c")
    if (old != open(c_file).read() or not os.path.exists(so)
            or os.path.getmtime(so) < os.path.getmtime(harness)):  # else reuse the library
        subprocess.run(["gcc", "-O3", "-march=native", "-shared", "-fPIC", "-o", so,
                        c_file, harness, "-I", build_dir, "-lm"], check=True)
    lib = ctypes.CDLL(so)
    dp = ctypes.POINTER(ctypes.c_double)
    lib.fw_eval.argtypes = [ctypes.c_int] + [dp] * 6
    lib.fw_median_ns.argtypes = [ctypes.c_int] + [dp] * 6 + [ctypes.c_long, ctypes.c_int]
    lib.fw_median_ns.restype = ctypes.c_double
    return lib, J.sparsity(), Hl.sparsity()


def compare(vdm_pattern, vdm_values, sparsity, values):
    """Max relative difference over the union of the two patterns (missing = 0)."""
    ours = dict(zip(zip(*sparsity.get_triplet()), values))
    theirs = {tuple(rc): x for rc, x in zip(vdm_pattern, vdm_values)}
    worst, where = 0.0, None
    for rc in set(ours) | set(theirs):
        x, y = ours.get(rc, 0.0), theirs.get(rc, 0.0)
        err = abs(x - y) / max(abs(x), abs(y), 1e-300) if x != y else 0.0
        if err > worst:
            worst, where = err, rc
    return worst, where, len(ours), len(theirs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--point", required=True, help="JSON printed by eval_point four_wheel_lsd")
    ap.add_argument("--calls", type=int, default=200000)
    ap.add_argument("--runs", type=int, default=1, help="timing runs; each run's median is printed")
    ap.add_argument("--build", default=os.path.join(HERE, "build"))
    ap.add_argument("--no-cse", action="store_true", help="generate without CasADi's cse option")
    args = ap.parse_args()
    with open(args.point) as f:
        point = json.load(f)
    lib, jsp, hsp = build(point, args.build, not args.no_cse)

    arr = lambda xs: (ctypes.c_double * len(xs))(*xs)
    params = load_params(point["param_names"], point["params"])
    v, p, lam = arr(point["v"]), arr(params), arr(point["lambda"])
    r, J, H = arr([0.0] * len(point["residual"])), arr([0.0] * jsp.nnz()), arr([0.0] * hsp.nnz())
    lib.fw_eval(3, v, p, lam, r, J, H)  # all three at once

    n = len(point["residual"])
    res_err = compare([[i, 0] for i in range(n)], point["residual"], ca.Sparsity.dense(n, 1), list(r))
    jac_err = compare(point["jacobian_pattern"], point["jacobian"], jsp, list(J))
    hes_err = compare(point["hessian_pattern"], point["hessian"], hsp, list(H))
    param_diff = max(abs(x - y) for x, y in zip(params, point["params"]))
    check = {name: {"max_rel_diff": e[0], "at": e[1], "nnz_casadi": e[2], "nnz_vdm": e[3]}
             for name, e in [("residual", res_err), ("jacobian", jac_err), ("hessian", hes_err)]}
    agree = param_diff == 0 and all(e[0] <= 1e-9 for e in [res_err, jac_err, hes_err])

    times = {k: [] for k in ["residual", "jacobian", "hessian", "evaluate"]}
    for _ in range(args.runs if agree else 0):
        for which, k in enumerate(times):
            times[k].append(lib.fw_median_ns(which, v, p, lam, r, J, H, args.calls, BATCH))
    json.dump({"agree_1e-9": agree, "param_max_abs_diff": param_diff, "check": check,
               "cse": not args.no_cse, "calls": args.calls, "batch": BATCH, "time_ns": times},
              sys.stdout, indent=1)
    print()
    sys.exit(0 if agree else 1)


if __name__ == "__main__":
    main()
