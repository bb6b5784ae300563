#!/usr/bin/env python3
"""corner90_open, corner90_lsd and halfcircle_mf_82 (PROBLEMS.md section 3) as
the same NLP that vdm builds, in CasADi, solved with IPOPT (MUMPS).

Same NLP means: vdm's model rows (models/four_wheel.vdm through
four_wheel.py, models/single_track.vdm written here), vdm's mid-point
transcription (runtime/src/collocation: unknowns, rows, bounds, boundary
conditions, track rows, rate penalties, free T), vdm's nominal scaling of
variables and rows (the solver sees y = x / nominal and g / nominal; IPOPT's
gradient-based scaling comes on top, as in vdm's solver), vdm's variable and
row order (so a vdm point maps onto ours index by index), and vdm's start
point: read from a vdm solution JSON (--guess) or vdm's default centre-line
guess (runtime/src/collocation/guess.rs).

    python3 corner90.py --problem corner90_lsd --guess kin.json [--expand] [--runs K]
    python3 corner90.py --problem corner90_lsd --check lsd.json      # vdm's solution in our NLP
    python3 corner90.py --problem halfcircle_mf_82 --guess lin82.json --expand
    python3 corner90.py --problem corner90_open --expand              # vdm's default guess

--guess FILE: a vdm solution JSON (runtime/src/solution/json.rs). If it is a point
of this problem on this grid (same problem, model and N, e.g. written by
`vdm solve ... --guess kin.json --max-iter 0`), it is mapped exactly onto the
NLP unknowns: states, s, w at the nodes and controls per interval are read
directly, der(x) and the algebraics at the mid-points are recovered from
their node values (vdm interpolates them linearly, extrapolating at the
ends: a least-squares inverse of that map); note that such a file holds
vdm's start after its push into the bounds. Otherwise the file is
interpolated by name in normalised time as vdm's `guess_from` does (point
unknowns from the file's `points` where it has them; missing names take the
default guess). Without --guess: vdm's default guess.

Prints one JSON object (see the README).
"""
import argparse
import json
import math
import os
import statistics
import sys
import time
import tomllib

# OpenBLAS under MUMPS single-threaded unless the caller says otherwise: vdm's
# solver runs on one thread, and on this 2-core shared machine BLAS threads only
# spin (measured: corner90_lsd 21 s with the default, 15 s with 1 thread).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import four_wheel  # noqa: E402  (the four-wheel rows, checked against vdm to 1e-9)

TOML = os.path.join(HERE, "../../models/fsae.toml")
INF = math.inf
PI = math.pi
DEG = PI / 180.0  # dsl/src/units.rs


def load_params():
    with open(TOML, "rb") as f:
        P = {k: float(v) for group in tomllib.load(f).values() for k, v in group.items()}
    # The stated pedal complementarity a b <= 1e-4 (PROBLEMS.md), vdm's
    # `parameter pedal_eps` (models/four_wheel.vdm; fsae.toml lacks it).
    P.setdefault("pedal_eps", 1e-4)
    return P


# ---------------------------------------------------------------------------
# Models: variables (name, lower, upper, nominal, start) in vdm's order
# (der(x) for every state, states, algebraics, controls) and the rows.
# Bounds/nominals/starts are those of `vdm dump` (models/*.vdm).

FW_STATES = [("X", -INF, INF, 1, 0), ("Y", -INF, INF, 1, 0), ("psi", -INF, INF, 1, 0),
             ("u", 1, INF, 20, 20), ("v", -INF, INF, 1, 0), ("r", -INF, INF, 1, 0),
             ("omega11", 1, INF, 100, 87), ("omega12", 1, INF, 100, 87),
             ("omega21", 1, INF, 100, 87), ("omega22", 1, INF, 100, 87)]
FW_ALGS = [("Z11", 0, INF, 700, 630), ("Z12", 0, INF, 700, 630), ("Z21", 0, INF, 700, 740),
           ("Z22", 0, INF, 700, 740), ("T21", -INF, INF, 100, 0), ("T22", -INF, INF, 100, 0),
           ("Td", -INF, INF, 50, 0)]
FW_CONTROLS = [("dv", -0.4, 0.4, 0.1, 0), ("a", 0, 1, 1, 0.5), ("b", 0, 1, 1, 0)]
FW_ROWS = ["load11", "load12", "load21", "load22", "kin_x", "kin_y", "kin_psi", "longitudinal",
           "lateral", "yaw", "engine", "cage", "differential", "spin11", "spin12", "spin21",
           "spin22", "pedals"]

ST_STATES = [("X", -INF, INF, 1, 0), ("Y", -INF, INF, 1, 0), ("psi", -INF, INF, 1, 0),
             ("u", 1, INF, 20, 15), ("v", -INF, INF, 1, 0), ("r", -INF, INF, 1, 0)]
ST_CONTROLS = [("dv", -0.4, 0.4, 0.1, 0), ("omega2", 1, INF, 100, 60)]
ST_ROWS = ["kin_x", "kin_y", "kin_psi", "longitudinal", "lateral", "yaw"]


def single_track_mf(v, P):
    """Rows of single_track_mf (models/single_track.vdm) at v = [der(x); x; u]."""
    (dX, dY, dpsi, du, dvy, dr, X, Y, psi, u, vy, r, dv, omega2) = (v[i] for i in range(14))
    m, g, Jz, a1, a2, H, R = (P[k] for k in "m g Jz a1 a2 H R".split())
    l = a1 + a2
    ax = du - vy * r
    ay = dvy + u * r
    sy1 = ((vy + r * a1) * ca.cos(dv) - u * ca.sin(dv)) / (u * ca.cos(dv) + (vy + r * a1) * ca.sin(dv))
    sx2 = (u - omega2 * R) / (omega2 * R)
    sy2 = (vy - r * a2) / (omega2 * R)
    dZ = -m * ax * H / l
    lift = lambda cz: P["rho"] * P["Sa"] * cz * u**2 / 2
    Z1 = m * g * a2 / l - lift(P["Cz1"]) + dZ
    Z2 = m * g * a1 / l - lift(P["Cz2"]) - dZ
    B, C, E = P["B"], P["C"], P["E"]
    shape = lambda x: ca.sin(C * ca.atan(B * x - E * (B * x - ca.atan(B * x))))
    mf_pure = lambda x, Fz: (P["mu_0"] + P["mu_slope"] * Fz) * Fz * shape(x)
    Yf = -2 * P["ks"] * mf_pure(sy1, Z1 / 2)
    X2 = -2 * mf_pure(sx2, Z2 / 2)
    Y2 = -2 * P["ks"] * mf_pure(sy2, Z2 / 2)
    X1 = -Yf * ca.sin(dv)
    Y1 = Yf * ca.cos(dv)
    drag = P["rho"] * P["Sa"] * P["Cx"] * u**2 / 2
    return ca.vertcat(
        dX - (u * ca.cos(psi) - vy * ca.sin(psi)),
        dY - (u * ca.sin(psi) + vy * ca.cos(psi)),
        dpsi - r,
        m * ax - (X1 + X2 - drag),
        m * ay - (Y1 + Y2),
        Jz * dr - (Y1 * a1 - Y2 * a2),
    )


class Model:
    def __init__(self, name, states, algs, controls, rows, row_bounds, fn):
        self.name, self.states, self.algs, self.controls = name, states, algs, controls
        self.rows, self.row_bounds, self.fn = rows, row_bounds, fn
        self.n_x, self.n_z, self.n_u = len(states), len(algs), len(controls)
        self.vars = ([("der(%s)" % s[0], -INF, INF, s[3], 0) for s in states]
                     + list(states) + list(algs) + list(controls))
        self.names = [v[0] for v in self.vars]
        self.n_v = len(self.vars)


def make_model(name):
    if name in ("four_wheel_open", "four_wheel_lsd"):
        mu = "mu_open" if name == "four_wheel_open" else "mu_lsd"
        rb = [(0.0, 0.0)] * 17 + [(-INF, 0.0)]  # pedals: a b - pedal_eps <= 0
        return Model(name, FW_STATES, FW_ALGS, FW_CONTROLS, FW_ROWS, rb,
                     lambda v, P: four_wheel.model(v, P, mu))
    if name == "single_track_mf":
        return Model(name, ST_STATES, [], ST_CONTROLS, ST_ROWS, [(0.0, 0.0)] * 6, single_track_mf)
    raise ValueError(name)


# ---------------------------------------------------------------------------
# Tracks (runtime/src/track.rs): straights and arcs, continued straight
# beyond both ends. Frames numeric (guess) and symbolic (track rows).

class Track:
    def __init__(self, start, heading, pieces, width, margin):
        self.width, self.margin = width, margin
        self.segments = []  # (s0, p0x, p0y, psi0, kappa)
        s0, p, psi = 0.0, list(start), heading
        for kind, a, b in pieces:
            if kind == "straight":
                length, kappa = a, 0.0
            else:
                length, kappa = a * abs(b), math.copysign(1.0, b) / a
            seg = (s0, p[0], p[1], psi, kappa)
            self.segments.append(seg)
            p, psi = self._along(seg, length, math)
            s0 = s0 + length
        self.length = s0
        self.end = (s0, p[0], p[1], psi, 0.0)
        self.first = self.segments[0][:4] + (0.0,)

    @staticmethod
    def _along(seg, d, M):
        s0_, px, py, psi0, kappa = seg
        psi = psi0 + kappa * d
        sn0, c0 = math.sin(psi0), math.cos(psi0)
        if kappa == 0.0:
            return [px + d * c0, py + d * sn0], psi
        r = 1.0 / kappa
        return [px + r * (M.sin(psi) - sn0), py - r * (M.cos(psi) - c0)], psi

    def w_bounds(self):
        room = self.width / 2 - self.margin
        return -room, room

    def _segment(self, s):
        if s < 0:
            return self.first
        if s >= self.length:
            return self.end
        i = sum(1 for seg in self.segments if seg[0] <= s)
        return self.segments[max(i - 1, 0)]

    def frame(self, s):
        """(p, n, psi) at a number s."""
        seg = self._segment(s)
        p, psi = self._along(seg, s - seg[0], math)
        return p, [-math.sin(psi), math.cos(psi)], psi

    def sym_frame(self, s):
        """(p, n) at a symbol s: the same branches, chosen by if_else."""
        def branch(seg):
            p, psi = self._along(seg, s - seg[0], ca)
            return ca.vertcat(p[0], p[1], -ca.sin(psi), ca.cos(psi))
        val = branch(self.end)
        bounds = [seg[0] for seg in self.segments[1:]] + [self.length]
        for seg, upper in reversed(list(zip(self.segments, bounds))):
            val = ca.if_else(s < upper, branch(seg), val)
        val = ca.if_else(s < 0, branch(self.first), val)
        return val[0:2], val[2:4]


CORNER90 = Track((0.0, 0.0), 90 * DEG, [("straight", 50.0, None), ("arc", 20.0, 90 * DEG),
                                        ("straight", 50.0, None)], 10.0, 0.75)
HALFCIRCLE = Track((0.0, 0.0), 0 * DEG, [("arc", 40.0, 180 * DEG)], 6.0, 0.0)


def problems(P):
    R = P["R"]
    c90 = dict(track=CORNER90, N=200, held={}, guess_speed=20.0,
               initial={"s": 0.0, "w": -4.25, "psi": PI / 2, "u": 32.0, "v": 0.0, "r": 0.0,
                        "omega11": 32.0 / R, "omega12": 32.0 / R, "omega21": 32.0 / R,
                        "omega22": 32.0 / R},
               final={"s": CORNER90.length, "psi": PI},
               objective={"T": 1.0, "rates": [("dv", 1e-3), ("a", 1e-4), ("b", 1e-4)]})
    hc = dict(track=HALFCIRCLE, N=200, held={"omega2": 82.0}, guess_speed=20.0,
              initial={"s": 0.0, "w": 0.0, "psi": 0.0, "u": 82.0 * R, "v": 0.0, "r": 0.0},
              final={"s": HALFCIRCLE.length, "psi": PI},
              objective={"T": 1.0, "rates": [("dv", 1e-3)]})
    return {
        "corner90_open": dict(c90, model="four_wheel_open"),
        "corner90_lsd": dict(c90, model="four_wheel_lsd"),
        "halfcircle_mf_82": dict(hc, model="single_track_mf"),
    }


# ---------------------------------------------------------------------------
# The transcription (runtime/src/collocation/layout.rs, grid.rs,
# transcribe.rs, bounds.rs, evaluate.rs) for the mid-point scheme,
# piecewise-constant controls, free T.

class MidpointIndex:
    """vdm's layout.rs index maps of the midpoint scheme: states at the
    nodes, then der(x) and z at the points, then the free controls (needs
    m.n_x, m.n_z, pt_off, u_off, n_uf)."""

    def x(self, sn, i):
        return sn * self.m.n_x + i

    def xdot(self, p, i):
        return self.pt_off + p * (self.m.n_x + self.m.n_z) + i

    def z(self, p, i):
        return self.pt_off + p * (self.m.n_x + self.m.n_z) + self.m.n_x + i

    def u(self, cp, f):
        return self.u_off + cp * self.n_uf + f


class Transcription(MidpointIndex):
    def __init__(self, prob, model, N, P):
        self.prob, self.m, self.N, self.P = prob, model, N, P
        m = model
        self.track = prob["track"]
        self.held = prob["held"]
        self.free_u = [c[0] for c in m.controls if c[0] not in self.held]
        self.n_uf = len(self.free_u)
        n_sn, n_pt, n_cp = N + 1, N, N
        self.n_sn, self.n_pt, self.n_cp = n_sn, n_pt, n_cp
        self.pt_off = n_sn * m.n_x
        self.u_off = self.pt_off + n_pt * (m.n_x + m.n_z)
        self.tr_off = self.u_off + n_cp * self.n_uf
        self.t_idx = self.tr_off + 2 * n_sn
        self.n = self.t_idx + 1
        self.n_mc = len(m.rows)
        self.rel_off = n_pt * self.n_mc
        self.tr_row_off = self.rel_off + N * m.n_x
        self.bc_off = self.tr_row_off + 2 * n_sn
        self.sn_tau = [k / N for k in range(N)] + [1.0]
        self.pt_tau = [(k + 0.5) / N for k in range(N)]
        self._bounds_and_conditions()

    def s(self, sn):
        return self.tr_off + 2 * sn

    def w(self, sn):
        return self.tr_off + 2 * sn + 1

    def target(self, name):
        """('state'|'deriv'|'alg'|'control'|'s'|'w', index) of a name."""
        m = self.m
        if name in ("s", "w"):
            return name, None
        i = m.names.index(name)
        if i < m.n_x:
            return "deriv", i
        if i < 2 * m.n_x:
            return "state", i - m.n_x
        if i < 2 * m.n_x + m.n_z:
            return "alg", i - 2 * m.n_x
        return "control", i - 2 * m.n_x - m.n_z

    def instances(self, name):
        """[(NLP index, tau)] of every unknown standing for `name`."""
        kind, i = self.target(name)
        if kind == "state":
            return [(self.x(sn, i), self.sn_tau[sn]) for sn in range(self.n_sn)]
        if kind == "deriv":
            return [(self.xdot(p, i), self.pt_tau[p]) for p in range(self.n_pt)]
        if kind == "alg":
            return [(self.z(p, i), self.pt_tau[p]) for p in range(self.n_pt)]
        if kind == "control":
            cname = self.m.controls[i][0]
            if cname in self.held:
                return []
            f = self.free_u.index(cname)
            return [(self.u(cp, f), (cp + 0.5) / self.N) for cp in range(self.n_cp)]
        if kind == "s":
            return [(self.s(sn), self.sn_tau[sn]) for sn in range(self.n_sn)]
        return [(self.w(sn), self.sn_tau[sn]) for sn in range(self.n_sn)]

    def boundary_var(self, name, last):
        kind, i = self.target(name)
        sn = self.n_sn - 1 if last else 0
        p = self.n_pt - 1 if last else 0
        return {"state": lambda: self.x(sn, i), "deriv": lambda: self.xdot(p, i),
                "alg": lambda: self.z(p, i), "s": lambda: self.s(sn), "w": lambda: self.w(sn),
                "control": lambda: self.u(self.n_cp - 1 if last else 0,
                                          self.free_u.index(self.m.controls[i][0]))}[kind]()

    def time_guess(self):
        return abs(self.prob["final"]["s"] - self.prob["initial"]["s"]) / self.prob["guess_speed"]

    def _bounds_and_conditions(self):
        m, n = self.m, self.n
        self.x_lo = np.full(n, -INF)
        self.x_hi = np.full(n, INF)
        self.x_scale = np.ones(n)
        wlo, whi = self.track.w_bounds()
        for name, lo, hi, nom, _ in m.vars:
            for g, _ in self.instances(name):
                self.x_lo[g], self.x_hi[g], self.x_scale[g] = lo, hi, 1.0 / nom
        for g, _ in self.instances("s"):
            self.x_scale[g] = 1.0 / max(self.track.length, 1.0)
        for g, _ in self.instances("w"):
            self.x_lo[g], self.x_hi[g], self.x_scale[g] = wlo, whi, 1.0 / whi
        self.x_lo[self.t_idx], self.x_hi[self.t_idx] = 0.0, INF
        self.x_scale[self.t_idx] = 1.0 / self.time_guess()
        # Fixed conditions: rows, in BTreeMap (sorted name) order, initial then final.
        self.bc = []
        for last, conds in ((False, self.prob["initial"]), (True, self.prob["final"])):
            for name in sorted(conds):
                g = self.boundary_var(name, last)
                self.x_lo[g], self.x_hi[g] = -INF, INF
                self.bc.append((g, conds[name], name, last))
        n_rows = self.bc_off + len(self.bc)
        self.g_lo = np.zeros(n_rows)
        self.g_hi = np.zeros(n_rows)
        self.g_scale = np.ones(n_rows)
        for p in range(self.n_pt):
            for r, (lo, hi) in enumerate(m.row_bounds):
                self.g_lo[p * self.n_mc + r], self.g_hi[p * self.n_mc + r] = lo, hi
        for k in range(self.N):
            for i in range(m.n_x):
                self.g_scale[self.rel_off + k * m.n_x + i] = 1.0 / m.states[i][3]
        xi, yi = m.names.index("X") - m.n_x, m.names.index("Y") - m.n_x
        for sn in range(self.n_sn):
            self.g_scale[self.tr_row_off + 2 * sn] = 1.0 / m.states[xi][3]
            self.g_scale[self.tr_row_off + 2 * sn + 1] = 1.0 / m.states[yi][3]
        for b, (g, val, _, _) in enumerate(self.bc):
            self.g_lo[self.bc_off + b] = self.g_hi[self.bc_off + b] = val
            self.g_scale[self.bc_off + b] = self.x_scale[g]
        self.xi, self.yi = xi, yi

    def row_groups(self):
        """(name, [row indices]) of every constraint group."""
        m, groups = self.m, []
        for r, name in enumerate(m.rows):
            groups.append(("model:" + name, [p * self.n_mc + r for p in range(self.n_pt)]))
        for i in range(m.n_x):
            groups.append(("relation:" + m.states[i][0],
                           [self.rel_off + k * m.n_x + i for k in range(self.N)]))
        groups.append(("track:X", [self.tr_row_off + 2 * sn for sn in range(self.n_sn)]))
        groups.append(("track:Y", [self.tr_row_off + 2 * sn + 1 for sn in range(self.n_sn)]))
        for b, (_, _, name, last) in enumerate(self.bc):
            groups.append(("%s:%s" % ("final" if last else "initial", name), [self.bc_off + b]))
        return groups

    # -- symbolic NLP ------------------------------------------------------
    def model_function(self, sx):
        """F(v) -> model rows at one point, in SX (fast) or MX."""
        Sym = ca.SX if sx else ca.MX
        v = Sym.sym("v", self.m.n_v)
        return ca.Function("F", [v], [self.m.fn(v, self.P)])

    def build(self, sx=True):
        """The NLP in user units: (x, f(x), g(x)) as MX, the model mapped over the points."""
        m, N = self.m, self.N
        x = ca.MX.sym("x", self.n)
        T = x[self.t_idx]
        h = T / N
        Xn = ca.reshape(x[0:self.n_sn * m.n_x], m.n_x, self.n_sn)          # states, column per node
        PT = ca.reshape(x[self.pt_off:self.u_off], m.n_x + m.n_z, self.n_pt)  # [xdot; z] per point
        Xdot, Z = PT[0:m.n_x, :], PT[m.n_x:, :]
        U = ca.reshape(x[self.u_off:self.tr_off], self.n_uf, self.n_cp) if self.n_uf else None
        Xmid = 0.5 * Xn[:, 0:N] + 0.5 * Xn[:, 1:N + 1]
        urows = []
        for c in m.controls:
            if c[0] in self.held:
                urows.append(ca.DM.ones(1, N) * self.held[c[0]])
            else:
                f = self.free_u.index(c[0])
                urows.append(U[f, :])
        V = ca.vertcat(Xdot, Xmid, Z, *urows)                             # n_v x N
        F = self.model_function(sx)
        rows = F.map(N)(V)                                                 # n_mc x N
        g_model = ca.reshape(rows, -1, 1)                                  # point-major
        rel = Xn[:, 1:N + 1] - Xn[:, 0:N] - h * Xdot                       # n_x x N
        g_rel = ca.reshape(rel, -1, 1)
        S = ca.reshape(x[self.tr_off:self.t_idx], 2, self.n_sn)
        s, w = S[0, :], S[1, :]
        ss = (ca.SX if sx else ca.MX).sym("s")
        p, nrm = self.track.sym_frame(ss)
        frame = ca.Function("frame", [ss], [ca.vertcat(p, nrm)])
        fr = frame.map(self.n_sn)(s)                                       # 4 x n_sn
        trk = ca.vertcat(Xn[self.xi, :] - fr[0, :] - w * fr[2, :],
                         Xn[self.yi, :] - fr[1, :] - w * fr[3, :])
        g_trk = ca.reshape(trk, -1, 1)
        g_bc = ca.vertcat(*[x[g] for g, _, _, _ in self.bc])
        g = ca.vertcat(g_model, g_rel, g_trk, g_bc)
        f = self.prob["objective"]["T"] * T
        for name, weight in self.prob["objective"]["rates"]:
            f_ = self.free_u.index(name)
            c = U[f_, :]
            f = f + weight * ca.sumsqr(c[1:] - c[:-1]) / h
        return x, f, g

    # -- guesses (runtime/src/collocation/guess.rs) ---------------------------
    def _profile(self, name, tau, fallback):
        a, b = self.prob["initial"].get(name), self.prob["final"].get(name)
        if a is not None and b is not None:
            return a + (b - a) * tau
        if a is not None:
            return a
        if b is not None:
            return b
        return fallback

    def _default_value(self, name, tau, start):
        s0, s1 = self.prob["initial"].get("s", 0.0), self.prob["final"]["s"]
        s = s0 + (s1 - s0) * tau
        w = self._profile("w", tau, 0.0)
        if name == "s":
            return s
        if name == "w":
            return w
        if name in ("X", "Y"):
            p, n, _ = self.track.frame(s)
            j = 0 if name == "X" else 1
            return p[j] + w * n[j]
        if name == "psi":
            return self.track.frame(s)[2]
        if name == "u":
            return self.prob["guess_speed"]
        return self._profile(name, tau, start)

    def guess(self, prev=None):
        """vdm's default guess (prev None) or guess_from(prev): interpolation by
        name in normalised time, defaults for missing names, derivatives of
        guessed states as slopes, everything clamped into the bounds."""
        m = self.m
        xg = np.zeros(self.n)
        prev_tau, traj, pts, pt_tau = None, {}, {}, None
        if prev is not None:
            traj = prev["trajectories"]
            t = traj["time"]
            if t and t[-1] and t[-1] > 0:
                prev_tau = [v / t[-1] for v in t]
            pts = prev.get("points") or {}
            T_prev = prev.get("final_time")
            if pts.get("time") and T_prev and math.isfinite(T_prev) and T_prev > 0:
                pt_tau = [v / T_prev for v in pts["time"]]

        def from_prev(name, tau, at_point):
            # Point unknowns read the previous point values where it has them.
            if at_point and pt_tau is not None and name in pts:
                times, series = pt_tau, pts[name]
            elif prev_tau is not None and name in traj:
                times, series = prev_tau, traj[name]
            else:
                return None
            vals = [math.nan if v is None else v for v in series]
            v = interpolate(times, vals, tau)
            return v if math.isfinite(v) else None

        derivs = []
        for name, lo, hi, nom, start in m.vars + [("s", 0, 0, 0, 0.0), ("w", 0, 0, 0, 0.0)]:
            kind, i = self.target(name)
            at_point = kind in ("deriv", "alg", "control")
            for g, tau in self.instances(name):
                v = from_prev(name, tau, at_point)
                if v is None:
                    if kind == "deriv":
                        derivs.append((g, i, tau))
                        continue
                    v = self._default_value(name, tau, start)
                xg[g] = v
        tp = prev.get("final_time") if prev is not None else None
        T = tp if (tp is not None and math.isfinite(tp) and tp > 0) else self.time_guess()
        xg[self.t_idx] = T
        for g, i, tau in derivs:
            j = min(max(sum(1 for s in self.sn_tau if s <= tau), 1), len(self.sn_tau) - 1)
            a, b = (j - 2, j) if (self.sn_tau[j - 1] == tau and j >= 2) else (j - 1, j)
            xg[g] = (xg[self.x(b, i)] - xg[self.x(a, i)]) / ((self.sn_tau[b] - self.sn_tau[a]) * T)
        xg[~np.isfinite(xg)] = 0.0
        lo_ok, hi_ok = np.isfinite(self.x_lo), np.isfinite(self.x_hi)
        xg = np.where(lo_ok & (xg < self.x_lo), self.x_lo, xg)
        xg = np.where(hi_ok & (xg > self.x_hi), self.x_hi, xg)
        return xg

    def point_of(self, sol):
        """The exact NLP point of a vdm solution JSON of this problem and grid."""
        m, N, traj = self.m, self.N, sol["trajectories"]
        num = lambda name: np.array([math.nan if v is None else v for v in traj[name]], float)
        xv = np.zeros(self.n)
        T = sol["final_time"]
        for sn in range(self.n_sn):
            for i, st in enumerate(m.states):
                xv[self.x(sn, i)] = traj[st[0]][sn]
            xv[self.s(sn)], xv[self.w(sn)] = traj["s"][sn], traj["w"][sn]
        for f, cname in enumerate(self.free_u):
            for k in range(N):
                xv[self.u(k, f)] = traj[cname][k]
        # Node values of point quantities are vdm's linear interpolation of the
        # point values (extrapolated at both ends): invert that (N+1) x N map.
        tn = [T * k / N for k in range(N + 1)]
        tp = [t * T for t in self.pt_tau]
        A = np.zeros((N + 1, N))
        for k, t in enumerate(tn):
            j = min(max(sum(1 for s in tp if s <= t), 1), N - 1)
            t0, t1 = tp[j - 1], tp[j]
            c = (t - t0) / (t1 - t0)
            A[k, j - 1] += 1 - c
            A[k, j] += c
        names = [v[0] for v in m.vars[:m.n_x]] + [a[0] for a in m.algs]
        Y = np.column_stack([num(nm) for nm in names])
        Zp, res, _, _ = np.linalg.lstsq(A, Y, rcond=None)
        for p in range(N):
            for i in range(m.n_x):
                xv[self.xdot(p, i)] = Zp[p, i]
            for i in range(m.n_z):
                xv[self.z(p, i)] = Zp[p, m.n_x + i]
        xv[self.t_idx] = T
        fit = float(np.max(np.abs(A @ Zp - Y))) if Y.size else 0.0
        return xv, fit

    def to_json(self, xv, extra):
        """A vdm-style solution JSON of an NLP point (no outputs, no multipliers)."""
        m, N = self.m, self.N
        T = xv[self.t_idx]
        tn = [T * k / N for k in range(N + 1)]
        tp = [t * T for t in self.pt_tau]
        traj = {"time": tn}
        for i, st in enumerate(m.states):
            traj[st[0]] = [xv[self.x(sn, i)] for sn in range(self.n_sn)]
        for i in range(m.n_x):
            vals = [xv[self.xdot(p, i)] for p in range(N)]
            traj[m.names[i]] = [to_node(tp, vals, t) for t in tn]
        for i, a in enumerate(m.algs):
            vals = [xv[self.z(p, i)] for p in range(N)]
            traj[a[0]] = [to_node(tp, vals, t) for t in tn]
        for c in m.controls:
            if c[0] in self.held:
                traj[c[0]] = [self.held[c[0]]] * (N + 1)
            else:
                f = self.free_u.index(c[0])
                traj[c[0]] = [xv[self.u(min(k, N - 1), f)] for k in range(N + 1)]
        traj["s"] = [xv[self.s(sn)] for sn in range(self.n_sn)]
        traj["w"] = [xv[self.w(sn)] for sn in range(self.n_sn)]
        out = {"problem": self.prob["name"], "model": m.name, "final_time": T, "nodes": N + 1,
               "scheme": "midpoint", "trajectories": traj, "units": {}, "multipliers": {"time": tp}}
        out.update(extra)
        return out


def interpolate(times, values, t):
    """runtime/src/solution/mod.rs `interpolate`."""
    n = len(times)
    if n == 0 or n != len(values):
        return math.nan
    if t <= times[0] or n == 1:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    j = min(max(sum(1 for s in times if s <= t), 1), n - 1)
    t0, t1 = times[j - 1], times[j]
    if t1 <= t0:
        return values[j]
    return values[j - 1] + (values[j] - values[j - 1]) * (t - t0) / (t1 - t0)


def to_node(tp, vals, t):
    """runtime/src/collocation/extract.rs `to_node`."""
    n = len(tp)
    j = min(max(sum(1 for s in tp if s <= t), 1), n - 1)
    t0, t1 = tp[j - 1], tp[j]
    return vals[j - 1] + (vals[j] - vals[j - 1]) * (t - t0) / (t1 - t0)


# ---------------------------------------------------------------------------

def violations(tr, gfun, ffun, xv):
    """Objective, unscaled constraint values and per-group max violations at xv."""
    g = np.array(gfun(xv)).ravel()
    f = float(ffun(xv))
    viol = np.maximum(tr.g_lo - g, g - tr.g_hi)
    viol = np.maximum(viol, 0.0)
    groups = {name: float(np.max(viol[idx])) for name, idx in tr.row_groups()}
    bviol = np.maximum(np.maximum(tr.x_lo - xv, xv - tr.x_hi), 0.0)
    return f, {"max_constraint": float(np.max(viol)), "max_bound": float(np.max(bviol)),
               "max_scaled_constraint": float(np.max(viol * tr.g_scale)), "groups": groups}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problem", default="corner90_lsd",
                    choices=["corner90_open", "corner90_lsd", "halfcircle_mf_82"])
    ap.add_argument("--N", type=int, default=None, help="intervals (default: the problem's)")
    ap.add_argument("--guess", help="vdm solution JSON to start from (default: vdm's default guess)")
    ap.add_argument("--runs", type=int, default=1, help="solves from the same start; times are medians")
    ap.add_argument("--expand", action="store_true",
                    help="SX model and nlpsol expand=True (else an MX model in an MX NLP)")
    ap.add_argument("--no-scaling", action="store_true", help="drop vdm's nominal scaling")
    ap.add_argument("--max-iter", type=int, default=3000)
    ap.add_argument("--check", metavar="FILE",
                    help="vdm solution JSON of this problem: print its violations in this NLP and exit")
    ap.add_argument("--out", help="write the CasADi solution as a vdm-style JSON")
    ap.add_argument("--verbose", action="store_true", help="IPOPT print_level 5")
    ap.add_argument("--ipopt", action="append", default=[], metavar="KEY=VALUE",
                    help="extra IPOPT option (repeatable), e.g. linear_solver=ma27")
    args = ap.parse_args()

    P = load_params()
    prob = dict(problems(P)[args.problem], name=args.problem)
    N = args.N or prob["N"]
    model = make_model(prob["model"])

    t0 = time.perf_counter()
    tr = Transcription(prob, model, N, P)
    x, f, g = tr.build(sx=args.expand)
    ffun = ca.Function("f", [x], [f])
    gfun = ca.Function("g", [x], [g])
    dx = np.ones(tr.n) if args.no_scaling else tr.x_scale
    dg = np.ones(len(tr.g_lo)) if args.no_scaling else tr.g_scale
    y = ca.MX.sym("y", tr.n)                      # the solver's unknowns: y = dx * x
    xs = y / ca.DM(dx)
    nlp = {"x": y, "f": ca.substitute([f], [x], [xs])[0],
           "g": ca.substitute([g], [x], [xs])[0] * ca.DM(dg)}
    opts = {"expand": args.expand, "print_time": False, "record_time": True,
            "ipopt": {"tol": 1e-8, "acceptable_tol": 1e-6, "acceptable_iter": 15,
                      "mu_strategy": "monotone", "max_iter": args.max_iter,
                      "print_level": 5 if args.verbose else 0, "sb": "yes"}}
    for kv in args.ipopt:
        k, v = kv.split("=", 1)
        try:
            v = int(v)
        except ValueError:
            try:
                v = float(v)
            except ValueError:
                pass
        opts["ipopt"][k] = v
    solver = ca.nlpsol("solver", "ipopt", nlp, opts)
    build_s = time.perf_counter() - t0

    out = {"problem": args.problem, "N": N, "model": model.name, "expand": args.expand,
           "blas_threads": os.environ["OPENBLAS_NUM_THREADS"],
           "scaling": not args.no_scaling, "variables": tr.n, "constraints": len(tr.g_lo),
           "build_seconds": build_s}

    if args.check:
        sol = json.load(open(args.check))
        if sol.get("nodes") != N + 1 or sol.get("model") != model.name:
            sys.exit("--check needs a solution of model %s on %d intervals" % (model.name, N))
        xv, fit = tr.point_of(sol)
        fv, viol = violations(tr, gfun, ffun, xv)
        out.update({"check": args.check, "vdm_status": sol.get("status"),
                    "vdm_final_time": sol["final_time"], "vdm_objective": sol["objective"],
                    "objective_here": fv, "objective_rel_diff":
                        abs(fv - sol["objective"]) / abs(sol["objective"]),
                    "vdm_constraint_violation": sol["statistics"].get("constraint_violation"),
                    "node_fit_residual": fit, "violation": viol})
        json.dump(out, sys.stdout, indent=1)
        print()
        return

    if args.guess:
        prev = json.load(open(args.guess))
        exact = (prev.get("problem") == args.problem and prev.get("nodes") == N + 1
                 and prev.get("model") == model.name)
        if exact:
            x0, fit = tr.point_of(prev)
            fv, viol = violations(tr, gfun, ffun, x0)
            out["start"] = {"file": args.guess, "mapping": "exact", "node_fit_residual": fit,
                            "objective_here": fv, "objective_vdm": prev.get("objective"),
                            "max_violation_here": max(viol["max_constraint"], viol["max_bound"]),
                            "max_violation_vdm": prev["statistics"].get("constraint_violation")}
        else:
            x0 = tr.guess(prev)
            out["start"] = {"file": args.guess, "mapping": "vdm guess_from (interpolated)"}
    else:
        x0 = tr.guess(None)
        out["start"] = {"mapping": "vdm default guess"}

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
        "T": float(xv[tr.t_idx]), "objective": float(res["f"]), "iterations": st["iter_count"],
        "status": st["return_status"], "success": bool(st["success"]),
        "solve_seconds": statistics.median(walls), "solve_seconds_all": walls,
        "ipopt_timing": {k: med("t_wall_" + k) for k in
                         ["nlp_f", "nlp_grad_f", "nlp_g", "nlp_jac_g", "nlp_hess_l", "total"]},
        "final_violation": {"max_constraint": viol["max_constraint"], "max_bound": viol["max_bound"]},
    })
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(tr.to_json(xv, {"status": st["return_status"], "objective": float(res["f"]),
                                      "iterations": st["iter_count"],
                                      "solve_seconds": out["solve_seconds"],
                                      "statistics": {"solver_status": st["return_status"]}}), fh)
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
