//! A reader's view of a checked program (`vdm dump`): every model's
//! unknowns with units and bounds, parameters with keys and defaults, lets,
//! equations (with the unknown each one determines) and constraints, and
//! every problem. Also used for snapshots of the checked form.

use std::fmt::Write;

use crate::checked::*;

fn num(v: f64) -> String {
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let s = format!("{v}");
    if s.len() > 14 {
        format!("{v:.6e}")
    } else {
        s
    }
}

fn prec(e: &CExpr) -> u8 {
    match e {
        CExpr::If(..) => 0,
        CExpr::Binary(op, ..) => match op {
            Op::Or => 1,
            Op::And => 2,
            Op::Lt | Op::Le | Op::Gt | Op::Ge | Op::Eq | Op::Ne => 4,
            Op::Add | Op::Sub => 5,
            Op::Mul | Op::Div => 6,
            Op::Pow => 8,
        },
        CExpr::Not(_) => 3,
        CExpr::Neg(_) => 7,
        CExpr::Const(v) if *v < 0.0 => 7,
        _ => 9,
    }
}

/// Prints a checked expression with the names of a model and a program.
pub fn expr(e: &CExpr, m: &Model, p: &Program) -> String {
    let mut s = String::new();
    go(e, m, p, &mut s, None);
    s
}

fn go(e: &CExpr, m: &Model, p: &Program, out: &mut String, args: Option<&Function>) {
    let wrap = |x: &CExpr, min: u8, out: &mut String| {
        if prec(x) < min {
            out.push('(');
            go(x, m, p, out, args);
            out.push(')');
        } else {
            go(x, m, p, out, args);
        }
    };
    match e {
        CExpr::Const(v) => out.push_str(&num(*v)),
        CExpr::Ref(r) => match (r, args) {
            (Ref::Arg(i), Some(f)) => {
                out.push_str(f.params.get(*i).map(|x| x.0.as_str()).unwrap_or("?"))
            }
            (Ref::Local(i), Some(f)) => {
                out.push_str(f.local_names.get(*i).map(|x| x.as_str()).unwrap_or("?"))
            }
            (Ref::Param(i), Some(_)) => {
                out.push_str(p.params.get(*i).map(|x| x.name.as_str()).unwrap_or("?"))
            }
            _ => out.push_str(&m.ref_name(*r)),
        },
        CExpr::Neg(a) => {
            out.push('-');
            wrap(a, 7, out);
        }
        CExpr::Not(a) => {
            out.push_str("not ");
            wrap(a, 3, out);
        }
        CExpr::Binary(op, a, b) => {
            let pr = prec(e);
            let sym = match op {
                Op::Add => "+",
                Op::Sub => "-",
                Op::Mul => "*",
                Op::Div => "/",
                Op::Pow => "^",
                Op::Lt => "<",
                Op::Le => "<=",
                Op::Gt => ">",
                Op::Ge => ">=",
                Op::Eq => "==",
                Op::Ne => "!=",
                Op::And => "and",
                Op::Or => "or",
            };
            if *op == Op::Pow {
                wrap(a, 9, out);
                out.push('^');
                wrap(b, 7, out);
            } else {
                wrap(a, pr, out);
                let _ = write!(out, " {sym} ");
                wrap(b, pr + 1, out);
            }
        }
        CExpr::Builtin(_, xs) | CExpr::Call(_, xs) => {
            let name = match e {
                CExpr::Builtin(b2, _) => b2.name().to_string(),
                CExpr::Call(i, _) => p
                    .functions
                    .get(*i)
                    .map(|f| f.name.clone())
                    .unwrap_or_default(),
                _ => String::new(),
            };
            out.push_str(&name);
            out.push('(');
            for (i, a) in xs.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                go(a, m, p, out, args);
            }
            out.push(')');
        }
        CExpr::If(c, a, b) => {
            out.push_str("if ");
            go(c, m, p, out, args);
            out.push_str(" then ");
            go(a, m, p, out, args);
            out.push_str(" else ");
            go(b, m, p, out, args);
        }
    }
}

fn bounds(v: &Var) -> String {
    let mut parts = Vec::new();
    if let Some(x) = v.min {
        parts.push(format!("min {}", num(x)));
    }
    if let Some(x) = v.max {
        parts.push(format!("max {}", num(x)));
    }
    if let Some(x) = v.start {
        parts.push(format!("start {}", num(x)));
    }
    if let Some(x) = v.nominal {
        parts.push(format!("nominal {}", num(x)));
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!("  [{}]", parts.join(", "))
    }
}

/// Prints one model.
pub fn model(m: &Model, p: &Program) -> String {
    let mut out = String::new();
    let ext = m
        .extends
        .as_ref()
        .map(|e| format!(" (extends {e})"))
        .unwrap_or_default();
    let _ = writeln!(
        out,
        "model {}{ext}: {} states, {} algebraic, {} controls, {} parameters, {} equations, {} constraints",
        m.name,
        m.states.len(),
        m.algebraics.len(),
        m.controls.len(),
        m.params.len(),
        m.equations.len(),
        m.constraints.len()
    );
    for (title, vars) in [
        ("state", &m.states),
        ("algebraic", &m.algebraics),
        ("control", &m.controls),
    ] {
        for v in vars.iter() {
            let _ = writeln!(
                out,
                "  {title} {}: {} ({}){}",
                v.name,
                v.unit_text,
                v.unit,
                bounds(v)
            );
        }
    }
    for q in &m.params {
        let _ = writeln!(
            out,
            "  parameter {} [{}]: {} = {}",
            q.name,
            q.key,
            q.unit_text,
            num(q.default)
        );
    }
    for l in &m.lets {
        let _ = writeln!(
            out,
            "  let {}: {} = {}",
            l.name,
            l.unit,
            expr(&l.value, m, p)
        );
    }
    for o in &m.outputs {
        let _ = writeln!(
            out,
            "  output {}: {} = {}",
            o.name,
            o.unit,
            expr(&o.value, m, p)
        );
    }
    for e in &m.equations {
        let _ = writeln!(
            out,
            "  equation {} [{}] -> {}: {} = {}",
            e.name,
            e.unit,
            m.ref_name(e.solves),
            expr(&e.lhs, m, p),
            expr(&e.rhs, m, p)
        );
    }
    for c in &m.constraints {
        let _ = writeln!(
            out,
            "  constraint {} [{}]: {} <= {} <= {}",
            c.name,
            c.unit,
            num(c.lower),
            expr(&c.expr, m, p),
            num(c.upper)
        );
    }
    out
}

/// Prints one function.
pub fn function(f: &Function, p: &Program) -> String {
    let args: Vec<String> = f.params.iter().map(|(n, d)| format!("{n}: {d}")).collect();
    let dummy = Model {
        name: String::new(),
        extends: None,
        doc: None,
        states: vec![],
        algebraics: vec![],
        controls: vec![],
        params: vec![],
        lets: vec![],
        outputs: vec![],
        equations: vec![],
        constraints: vec![],
        span: f.span,
    };
    let mut out = format!("function {}({}) -> {}", f.name, args.join(", "), f.ret);
    for (name, l) in f.local_names.iter().zip(&f.lets) {
        let mut s = String::new();
        go(l, &dummy, p, &mut s, Some(f));
        out.push_str(&format!("\n    let {name} = {s}"));
    }
    let mut body = String::new();
    go(&f.body, &dummy, p, &mut body, Some(f));
    if f.lets.is_empty() {
        format!("{out} = {body}\n")
    } else {
        format!("{out}\n    = {body}\n")
    }
}

/// Prints one track: its kind, length, curvature range and width range.
pub fn track(t: &Track) -> String {
    let (kind, (k0, k1), (w0, w1)) = match &t.csv {
        Some(c) => {
            let d = c
                .track
                .points()
                .map(|d| (d.points.len(), d.smoothing, d.crossings));
            let (n, sm, crossings) = d.unwrap_or((0, 0.0, 0));
            let crossings = match crossings {
                0 => String::new(),
                1 => ", crossing itself once".into(),
                2 => ", crossing itself twice".into(),
                k => format!(", crossing itself {k} times"),
            };
            (
                format!(
                    "{} curve from `{}` ({n} points, smoothing {sm} m{crossings})",
                    if c.track.closed() { "closed" } else { "open" },
                    c.file
                ),
                c.track.curvature_range(),
                c.track.width_range(),
            )
        }
        None => {
            let k = t
                .segments
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                    let k = match s {
                        Segment::Straight(_) => 0.0,
                        Segment::Arc { radius, angle } => angle.signum() / radius,
                    };
                    (lo.min(k), hi.max(k))
                });
            (
                format!("open, {} pieces", t.segments.len()),
                k,
                (t.width, t.width),
            )
        }
    };
    let fixed = |v: f64, d: usize| {
        let s = format!("{v:.d$}");
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => s,
        }
    };
    format!(
        "track {}: {kind}, length {} m, curvature [{}, {}] 1/m, width [{}, {}] m, margin {} m\n",
        t.name,
        fixed(t.length(), 3),
        fixed(k0, 5),
        fixed(k1, 5),
        fixed(w0, 3),
        fixed(w1, 3),
        num(t.margin)
    )
}

/// Prints one problem.
pub fn problem(pr: &Problem, p: &Program) -> String {
    let m = &p.models[pr.model];
    let mut out = String::new();
    let _ = writeln!(
        out,
        "problem {}: model {}, scheme {}, {} intervals, controls {}",
        pr.name, m.name, pr.scheme, pr.intervals, pr.controls
    );
    if let Some((t, x, y)) = &pr.track {
        let tr = &p.tracks[*t];
        let (lo, hi) = tr.w_bounds();
        let _ = writeln!(
            out,
            "  track {} on ({x}, {y}): length {} m, w in [{}, {}]",
            tr.name,
            num(tr.length()),
            num(lo),
            num(hi)
        );
    }
    for (i, v) in &pr.set {
        let _ = writeln!(out, "  set {} = {}", m.params[*i].name, expr(v, m, p));
    }
    for (i, v) in &pr.fixed {
        let _ = writeln!(out, "  fix {} = {}", m.controls[*i].name, expr(v, m, p));
    }
    for (title, bs) in [
        ("initial", &pr.initial),
        ("final", &pr.final_),
        ("bound", &pr.bounds),
    ] {
        for b in bs.iter() {
            if b.fixed {
                let _ = writeln!(out, "  {title} {} = {}", b.name, expr(&b.lower, m, p));
            } else {
                let _ = writeln!(
                    out,
                    "  {title} {} in [{}, {}]",
                    b.name,
                    expr(&b.lower, m, p),
                    expr(&b.upper, m, p)
                );
            }
        }
    }
    for o in &pr.objective {
        let s = match o {
            Objective::FinalTime(w) => format!("{} * final_time", num(*w)),
            Objective::Integral(w, e) => format!("{} * integral({})", num(*w), expr(e, m, p)),
            Objective::Rate(w, i) => format!("{} * rate({})", num(*w), m.controls[*i].name),
            Objective::Terminal(w, e) => format!("{} * terminal({})", num(*w), expr(e, m, p)),
        };
        let _ = writeln!(out, "  objective {s}");
    }
    let t = match &pr.time {
        FinalTime::Free => "free".to_string(),
        FinalTime::Fixed(v) => format!("= {} s", num(*v)),
        FinalTime::Range(a, b) => format!("in [{}, {}] s", num(*a), num(*b)),
    };
    let _ = writeln!(out, "  time {t}");
    let g = match &pr.guess {
        Guess::Centerline(None) => "centerline".to_string(),
        Guess::Centerline(Some(v)) => format!("centerline at {} m/s", num(*v)),
        Guess::File(f) => format!("file {f}"),
        Guess::From(q) => format!("from {q}"),
    };
    let _ = writeln!(out, "  guess {g}");
    if let Some([lat, acc, brk]) = pr.guess_profile {
        let _ = writeln!(
            out,
            "  guess speed profile: lateral {} m/s^2, accel {} m/s^2, brake {} m/s^2",
            num(lat),
            num(acc),
            num(brk)
        );
    }
    if pr.independent == crate::checked::Independent::Space {
        let _ = writeln!(out, "  independent s (spatial formulation)");
        let csv = pr
            .track
            .as_ref()
            .and_then(|(i, _, _)| p.tracks.get(*i))
            .is_some_and(|t| t.csv.is_some());
        let (rule, default) = match pr.mesh {
            Some(r) => (r, ""),
            None => (crate::checked::MeshRule::default_for(csv), " (the default)"),
        };
        let _ = match rule {
            crate::checked::MeshRule::Uniform => writeln!(out, "  mesh uniform{default}"),
            crate::checked::MeshRule::Turning(l) => {
                writeln!(out, "  mesh turning {} m{default}", num(l))
            }
        };
    }
    match &pr.periodic {
        Some(names) if names.is_empty() => {
            let _ = writeln!(out, "  periodic: every state but the time");
        }
        Some(names) => {
            let _ = writeln!(out, "  periodic: {}", names.join(", "));
        }
        None => {}
    }
    if !pr.intervals_after.is_empty() {
        let _ = writeln!(
            out,
            "  grids {:?} then {}",
            pr.intervals_after, pr.intervals
        );
    }
    out
}

/// Prints a whole program.
pub fn program(p: &Program) -> String {
    let mut out = String::new();
    for f in &p.functions {
        out.push_str(&function(f, p));
    }
    for m in &p.models {
        out.push_str(&model(m, p));
    }
    for t in &p.tracks {
        out.push_str(&track(t));
    }
    for pr in &p.problems {
        out.push_str(&problem(pr, p));
    }
    out
}
