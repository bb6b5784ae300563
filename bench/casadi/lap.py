#!/usr/bin/env python3
"""A flying lap of Catalunya, `catalunya_lsd` of models/laps.vdm (its last
step: `four_wheel_lsd`, `independent s;`, `periodic;`, pedal_eps = 1e-4,
objective final_time + 1e-3 rate(dv) + 1e-4 rate(a) + 1e-4 rate(b), midpoint
scheme, piecewise-constant controls, 930 intervals), as the same NLP that vdm
builds, in CasADi, solved with IPOPT (MUMPS).

Same NLP means: vdm's spatial form of the model (codegen/src/spatial.rs: the
pose X, Y, psi replaced by the offset w, the relative heading xi and the
time, every other der(x) = x' sdot, the four rows spatial_sdot, spatial_w,
spatial_xi, spatial_time), vdm's mid-point transcription in s
(runtime/src/collocation: unknowns, rows, bounds, the initial time, the
periodic rows, the time-weighted control rates), vdm's nominal scaling of
variables and rows, vdm's order of unknowns and rows (a vdm point maps onto
ours index by index), and vdm's start point.

What the track holds fixed comes from vdm (`vdm_nlp_eval --export`), not
from a second smoothing spline here: the centre line's curvature, heading
and point at every collocation point (the held inputs track_kappa,
track_psi, track_x, track_y), the offset bounds and curvature at every node,
the track length. So does the start point: vdm's own guess_from of --guess
on this grid, the point vdm's solver starts from. Everything else (the
model's equations, the rows, bounds, scaling, objective) is built here,
symbolically, and `lap_check.py` compares all of it with vdm's element by
element.

    python3 lap.py --eval BIN --guess seed465.json [--nodes N] [--runs K] [--x-out X.json]
    python3 lap.py --consts consts.json ...        # an export made before

Prints one JSON object (see the README).
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import corner90 as c90  # noqa: E402  (parameters, the time-domain variables)
import four_wheel  # noqa: E402  (the four-wheel rows, checked against vdm)

INF = math.inf
VDM_FILE = os.path.join(HERE, "../../models/laps.vdm")
PROBLEM = "catalunya_lsd"
# The flying laps of models/laps.vdm with the four-wheel model: each extends
# catalunya_lsd with its own track and mesh, so they are the same NLP but for
# the track's constants, which come from the export.
LSD_LAPS = ("catalunya_lsd", "brands_hatch_lsd", "spielberg_lsd", "monza_lsd")
RATES = [("dv", 1e-3), ("a", 1e-4), ("b", 1e-4)]  # the objective's rate(u) terms
PERIODIC_POSE = ("X", "Y")                        # the track closes the position


def load_params():
    P = c90.load_params()
    P["pedal_eps"] = 1e-4  # catalunya_lsd: `set pedal_eps = 1e-4`
    return P


# ---------------------------------------------------------------------------
# The spatial model (codegen/src/spatial.rs), its variables in vdm's order:
# der(kept states, w, xi, time); kept states, w, xi, time; the algebraics,
# Xdot, Ydot, psidot, sdot; the controls, then the four held track inputs.

class SpatialModel:
    POSE = ("X", "Y", "psi")
    INPUTS = ["track_kappa", "track_psi", "track_x", "track_y"]

    def __init__(self):
        units = {"X": "m", "Y": "m", "psi": "rad", "u": "m/s", "v": "m/s", "r": "rad/s"}
        old = c90.FW_STATES
        unit = lambda name: units.get(name, "rad/s")  # the wheel speeds are rad/s
        speed_nominal = max(s[3] for s in old if unit(s[0]) == "m/s")
        self.speed_nominal = speed_nominal
        self.kept = [s for s in old if s[0] not in self.POSE]
        states = list(self.kept) + [("w", -INF, INF, 1.0, 0.0), ("xi", -INF, INF, 1.0, 0.0),
                                    ("time", -INF, INF, 10.0, 0.0)]
        algs = list(c90.FW_ALGS) + [
            ("Xdot", -INF, INF, speed_nominal, 0.0), ("Ydot", -INF, INF, speed_nominal, 0.0),
            ("psidot", -INF, INF, 1.0, 0.0), ("sdot", 0.05 * speed_nominal, INF, speed_nominal,
                                             speed_nominal)]
        self.states, self.algs = states, algs
        self.controls = list(c90.FW_CONTROLS)
        self.n_x, self.n_z, self.n_u = len(states), len(algs), len(self.controls)
        self.vars = ([("der(%s)" % s[0], -INF, INF, s[3] / speed_nominal, 0.0) for s in states]
                     + states + algs + self.controls)
        self.names = [v[0] for v in self.vars] + self.INPUTS
        self.n_v = len(self.names)
        fw = c90.FW_ROWS
        # Rows: the model's equations, the four spatial rows, then its constraint.
        self.rows = fw[:-1] + ["spatial_sdot", "spatial_w", "spatial_xi", "spatial_time"] + fw[-1:]
        self.row_nominal = [1.0] * (len(fw) - 1) + [speed_nominal, 1.0, 1.0, 1.0] + [1.0]
        self.row_bounds = [(0.0, 0.0)] * (len(self.rows) - 1) + [(-INF, 0.0)]

    def rows_at(self, v, P):
        """The rows at v = [der(x); x; z; u; track inputs] (a symbolic vector)."""
        V = {n: v[i] for i, n in enumerate(self.names)}
        kappa, psi_s, px, py = (V[n] for n in self.INPUTS)
        w, xi, sdot = V["w"], V["xi"], V["sdot"]
        Xdot, Ydot, psidot = V["Xdot"], V["Ydot"], V["psidot"]
        sin_s, cos_s = ca.sin(psi_s), ca.cos(psi_s)
        pose = {"X": px - w * sin_s, "Y": py + w * cos_s, "psi": psi_s + xi}
        pose_dot = {"X": Xdot, "Y": Ydot, "psi": psidot}
        old = []  # the time-domain model's v = [der(x); x; z; u]
        for s in c90.FW_STATES:
            n = s[0]
            old.append(pose_dot[n] if n in pose_dot else V["der(%s)" % n] * sdot)
        for s in c90.FW_STATES:
            old.append(pose[s[0]] if s[0] in pose else V[s[0]])
        old += [V[a[0]] for a in c90.FW_ALGS] + [V[c[0]] for c in self.controls]
        F = four_wheel.model(ca.vertcat(*old), P, "mu_lsd")
        spatial = [
            sdot * (1 - w * kappa) - (Xdot * cos_s + Ydot * sin_s),
            V["der(w)"] * sdot - (Ydot * cos_s - Xdot * sin_s),
            V["der(xi)"] * sdot - (psidot - kappa * sdot),
            V["der(time)"] * sdot - 1,
        ]
        return ca.vertcat(F[0:F.shape[0] - 1], *spatial, F[F.shape[0] - 1])


# ---------------------------------------------------------------------------
# The transcription (runtime/src/collocation) in s: midpoint scheme on the
# exported mesh (its nodes `s_nodes`: the intervals of equal length plus 50 m
# times their turning of a track from a CSV file, docs/models.md),
# piecewise-constant controls, the horizon (one lap) fixed.

class LapTranscription(c90.MidpointIndex):
    def __init__(self, consts, P):
        m = self.m = SpatialModel()
        self.P = P
        self.c = consts
        N = self.N = consts["intervals"]
        self.length = consts["length"]
        # Each interval's length (the relation x_{k+1} - x_k = h_k xdot_k).
        self.h = np.diff(np.asarray(consts["s_nodes"], float)).reshape(1, N)
        self.n_sn, self.n_pt, self.n_cp = N + 1, N, N
        self.n_uf = m.n_u
        self.pt_off = self.n_sn * m.n_x
        self.u_off = self.pt_off + self.n_pt * (m.n_x + m.n_z)
        self.n = self.u_off + self.n_cp * self.n_uf
        self.n_mc = len(m.rows)
        self.rel_off = self.n_pt * self.n_mc
        self.bc_off = self.rel_off + N * m.n_x
        self.state = {s[0]: i for i, s in enumerate(m.states)}
        self.held = np.array([consts[k] for k in m.INPUTS], float)  # 4 x N
        self._bounds()

    def _bounds(self):
        m, n, N = self.m, self.n, self.N
        lo, hi, sc = np.full(n, -INF), np.full(n, INF), np.ones(n)
        nx, nz = m.n_x, m.n_z
        for i, (_, a, b, nom, _) in enumerate(m.vars):
            if i < nx:
                idx = [self.xdot(p, i) for p in range(self.n_pt)]
            elif i < 2 * nx:
                idx = [self.x(sn, i - nx) for sn in range(self.n_sn)]
            elif i < 2 * nx + nz:
                idx = [self.z(p, i - 2 * nx) for p in range(self.n_pt)]
            else:
                idx = [self.u(cp, i - 2 * nx - nz) for cp in range(self.n_cp)]
            lo[idx], hi[idx], sc[idx] = a, b, 1.0 / nom
        # The offset within the track's edges, and within 0.9 of the radius
        # on the inside of a bend (bounds.rs, offset_bounds).
        wi = self.state["w"]
        for sn in range(self.n_sn):
            a, b = self.c["node_offset_lower"][sn], self.c["node_offset_upper"][sn]
            k = self.c["node_kappa"][sn]
            if k > 0:
                b = min(b, 0.9 / k)
            elif k < 0:
                a = max(a, 0.9 / k)
            g = self.x(sn, wi)
            lo[g], hi[g] = max(lo[g], a), min(hi[g], b)
        # The one fixed condition, time = 0 at the start: its variable keeps
        # no bounds, its row is scaled as the variable.
        self.bc = [(self.x(0, self.state["time"]), 0.0)]
        for g, _ in self.bc:
            lo[g], hi[g] = -INF, INF
        # Periodic rows x_N - x_0 = 0, in sorted name order: every state but
        # the position and the time, with the relative heading and the offset.
        names = sorted([s[0] for s in c90.FW_STATES if s[0] not in PERIODIC_POSE and s[0] != "psi"]
                       + ["xi", "w"])
        self.periodic = [(self.x(0, self.state[nm]), self.x(N, self.state[nm]), nm) for nm in names]
        rows = self.bc_off + len(self.bc) + len(self.periodic)
        g_lo, g_hi, g_sc = np.zeros(rows), np.zeros(rows), np.ones(rows)
        for p in range(self.n_pt):
            for r, (a, b) in enumerate(m.row_bounds):
                g_lo[p * self.n_mc + r], g_hi[p * self.n_mc + r] = a, b
                g_sc[p * self.n_mc + r] = 1.0 / m.row_nominal[r]
        for k in range(N):
            for i in range(m.n_x):
                g_sc[self.rel_off + k * m.n_x + i] = 1.0 / m.states[i][3]
        for b, (g, val) in enumerate(self.bc):
            g_lo[self.bc_off + b] = g_hi[self.bc_off + b] = val
            g_sc[self.bc_off + b] = sc[g]
        per_off = self.bc_off + len(self.bc)
        for q, (first, _, _) in enumerate(self.periodic):
            g_sc[per_off + q] = sc[first]
        self.x_lo, self.x_hi, self.x_scale = lo, hi, sc
        self.g_lo, self.g_hi, self.g_scale = g_lo, g_hi, g_sc

    def row_groups(self):
        m, groups = self.m, []
        for r, name in enumerate(m.rows):
            groups.append(("model:" + name, [p * self.n_mc + r for p in range(self.n_pt)]))
        for i in range(m.n_x):
            groups.append(("relation:" + m.states[i][0],
                           [self.rel_off + k * m.n_x + i for k in range(self.N)]))
        groups.append(("initial:time", [self.bc_off]))
        for q, (_, _, nm) in enumerate(self.periodic):
            groups.append(("periodic:" + nm, [self.bc_off + len(self.bc) + q]))
        return groups

    def build(self, sx=True):
        """(x, f(x), g(x)) as MX, the model mapped over the points."""
        m, N = self.m, self.N
        Sym = ca.SX if sx else ca.MX
        v = Sym.sym("v", m.n_v)
        F = ca.Function("F", [v], [m.rows_at(v, self.P)])
        x = ca.MX.sym("x", self.n)
        Xn = ca.reshape(x[0:self.n_sn * m.n_x], m.n_x, self.n_sn)
        PT = ca.reshape(x[self.pt_off:self.u_off], m.n_x + m.n_z, self.n_pt)
        Xdot, Z = PT[0:m.n_x, :], PT[m.n_x:, :]
        U = ca.reshape(x[self.u_off:self.n], self.n_uf, self.n_cp)
        Xmid = 0.5 * Xn[:, 0:N] + 0.5 * Xn[:, 1:N + 1]
        V = ca.vertcat(Xdot, Xmid, Z, U, ca.DM(self.held))
        g_model = ca.reshape(F.map(N)(V), -1, 1)
        H = ca.DM(np.repeat(self.h, m.n_x, axis=0))
        g_rel = ca.reshape(Xn[:, 1:N + 1] - Xn[:, 0:N] - H * Xdot, -1, 1)
        g_bc = ca.vertcat(*[x[g] for g, _ in self.bc])
        g_per = ca.vertcat(*[x[last] - x[first] for first, last, _ in self.periodic])
        g = ca.vertcat(g_model, g_rel, g_bc, g_per)
        # final_time is the time state's last value; rate(u) weighs each
        # control difference by the time between the two values:
        # (t_{q+2} - t_q) / 2 for values at the interval mid-points.
        t = Xn[self.state["time"], :]
        f = t[N]
        dt = 0.5 * t[2:N + 1] - 0.5 * t[0:N - 1]
        for name, weight in RATES:
            c = U[[c_[0] for c_ in m.controls].index(name), :]
            d = c[1:] - c[:-1]
            f = f + weight * ca.sum2(d * d / dt)
        return x, f, g


def export(eval_bin, guess, nodes):
    cmd = [eval_bin, "--export"] + (["--nodes", str(nodes)] if nodes else []) + [VDM_FILE, PROBLEM]
    cmd += [guess] if guess else []
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def load_consts(args):
    if args.consts:
        c = json.load(open(args.consts))
    else:
        c = export(args.eval, args.guess, args.nodes)
        if args.save_consts:
            json.dump(c, open(args.save_consts, "w"))
    if args.nodes and c["intervals"] != args.nodes:
        sys.exit("the constants are for %d intervals" % c["intervals"])
    return c


def violations(tr, gfun, ffun, xv):
    g = np.array(gfun(xv)).ravel()
    f = float(ffun(xv))
    viol = np.maximum(np.maximum(tr.g_lo - g, g - tr.g_hi), 0.0)
    groups = {name: float(np.max(viol[idx])) for name, idx in tr.row_groups()}
    bviol = np.maximum(np.maximum(tr.x_lo - xv, xv - tr.x_hi), 0.0)
    return f, {"max_constraint": float(np.max(viol)), "max_bound": float(np.max(bviol)),
               "groups": groups}


def main():
    global PROBLEM
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--eval", help="the vdm_nlp_eval binary (to export the track constants and start)")
    ap.add_argument("--problem", default=PROBLEM, choices=LSD_LAPS,
                    help="the lap of models/laps.vdm (default catalunya_lsd)")
    ap.add_argument("--consts", help="a saved `vdm_nlp_eval --export` (instead of --eval)")
    ap.add_argument("--save-consts", help="write the export here")
    ap.add_argument("--guess", help="vdm solution JSON vdm's start point is interpolated from")
    ap.add_argument("--nodes", type=int, help="intervals (default: the problem's 930)")
    ap.add_argument("--runs", type=int, default=1, help="solves from the same start; times are medians")
    ap.add_argument("--mx", action="store_true", help="MX model, no expand (default: SX, expand=True)")
    ap.add_argument("--mu-init", type=float, default=1e-5,
                    help="IPOPT mu_init (default 1e-5: vdm's from a primal point)")
    ap.add_argument("--max-iter", type=int, default=3000)
    ap.add_argument("--no-scaling", action="store_true", help="drop vdm's nominal scaling")
    ap.add_argument("--x-out", help="write the solution as {\"points\": [x]} (for lap_check.py)")
    ap.add_argument("--verbose", action="store_true", help="IPOPT print_level 5")
    ap.add_argument("--ipopt", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    PROBLEM = args.problem
    if not (args.eval or args.consts):
        sys.exit("give --eval BIN or --consts FILE")

    consts = load_consts(args)
    P = load_params()
    t0 = time.perf_counter()
    tr = LapTranscription(consts, P)
    x, f, g = tr.build(sx=not args.mx)
    ffun = ca.Function("f", [x], [f])
    gfun = ca.Function("g", [x], [g])
    dx = np.ones(tr.n) if args.no_scaling else tr.x_scale
    dg = np.ones(len(tr.g_lo)) if args.no_scaling else tr.g_scale
    y = ca.MX.sym("y", tr.n)
    xs = y / ca.DM(dx)
    nlp = {"x": y, "f": ca.substitute([f], [x], [xs])[0],
           "g": ca.substitute([g], [x], [xs])[0] * ca.DM(dg)}
    opts = {"expand": not args.mx, "print_time": False, "record_time": True,
            "ipopt": {"tol": 1e-8, "acceptable_tol": 1e-6, "acceptable_iter": 15,
                      "mu_strategy": "monotone", "mu_init": args.mu_init,
                      "max_iter": args.max_iter,
                      "print_level": 5 if args.verbose else 0, "sb": "yes"}}
    for kv in args.ipopt:
        k, v = kv.split("=", 1)
        for conv in (int, float):
            try:
                v = conv(v)
                break
            except ValueError:
                pass
        opts["ipopt"][k] = v
    solver = ca.nlpsol("solver", "ipopt", nlp, opts)
    build_s = time.perf_counter() - t0

    x0 = np.array(consts["x0"], float)
    out = {"problem": PROBLEM, "N": tr.N, "vdm_model": consts["model"], "expand": not args.mx,
           "blas_threads": os.environ["OPENBLAS_NUM_THREADS"], "scaling": not args.no_scaling,
           "variables": tr.n, "constraints": len(tr.g_lo), "mu_init": args.mu_init,
           "build_seconds": build_s, "start": {"guess": args.guess, "point": "vdm guess_from"}}
    f0, v0 = violations(tr, gfun, ffun, x0)
    out["start"].update({"objective": f0, "max_constraint": v0["max_constraint"],
                         "max_bound": v0["max_bound"]})
    args_solver = dict(x0=x0 * dx, lbx=tr.x_lo * dx, ubx=tr.x_hi * dx,
                       lbg=tr.g_lo * dg, ubg=tr.g_hi * dg)
    walls, stats_list, res = [], [], None
    for _ in range(args.runs):
        t1 = time.perf_counter()
        res = solver(**args_solver)
        walls.append(time.perf_counter() - t1)
        stats_list.append(solver.stats())
    st = stats_list[-1]
    xv = np.array(res["x"]).ravel() / dx
    med = lambda key: statistics.median(s.get(key, math.nan) for s in stats_list)
    fv, viol = violations(tr, gfun, ffun, xv)
    out.update({
        "T": float(xv[tr.x(tr.N, tr.state["time"])]), "objective": float(res["f"]),
        "iterations": st["iter_count"], "status": st["return_status"],
        "success": bool(st["success"]),
        "solve_seconds": statistics.median(walls), "solve_seconds_all": walls,
        "build_and_solve_seconds": build_s + statistics.median(walls),
        "ipopt_timing": {k: med("t_wall_" + k) for k in
                         ["nlp_f", "nlp_grad_f", "nlp_g", "nlp_jac_g", "nlp_hess_l", "total"]},
        "final_violation": {"max_constraint": viol["max_constraint"], "max_bound": viol["max_bound"]},
    })
    if args.x_out:
        json.dump({"points": [list(map(float, xv))]}, open(args.x_out, "w"))
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
