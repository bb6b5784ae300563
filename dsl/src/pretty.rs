//! Prints a parsed module back as canonical `.vdm` text: one declaration per
//! line, normalised spacing, minimal parentheses. Used for snapshots of the
//! parsed form and for a parse-print-parse round-trip property.

use std::fmt::Write;

use crate::ast::*;
use crate::units;

fn prec(e: &Expr) -> u8 {
    match &e.kind {
        ExprKind::If(..) => 0,
        ExprKind::Binary(op, ..) => match op {
            BinOp::Or => 1,
            BinOp::And => 2,
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne => 4,
            BinOp::Add | BinOp::Sub => 5,
            BinOp::Mul | BinOp::Div => 6,
            BinOp::Pow => 8,
        },
        ExprKind::Unary(UnOp::Not, _) => 3,
        ExprKind::Unary(UnOp::Neg, _) => 7,
        // A number with a unit suffix binds like a product.
        ExprKind::Number { unit: Some(_), .. } => 6,
        ExprKind::Number { value, .. } if *value < 0.0 => 7,
        _ => 9,
    }
}

fn number(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        let s = format!("{v}");
        if s.len() > 12 {
            format!("{v:e}")
        } else {
            s
        }
    }
}

/// Prints an expression.
pub fn expr(e: &Expr) -> String {
    let mut s = String::new();
    write_expr(e, &mut s);
    s
}

fn wrap(e: &Expr, min: u8, out: &mut String) {
    if prec(e) < min {
        out.push('(');
        write_expr(e, out);
        out.push(')');
    } else {
        write_expr(e, out);
    }
}

fn write_expr(e: &Expr, out: &mut String) {
    match &e.kind {
        ExprKind::Number { value, unit } => {
            out.push_str(&number(*value));
            if let Some(u) = unit {
                let _ = write!(out, " [{}]", units::text(u));
            }
        }
        ExprKind::Name(n) => out.push_str(n),
        ExprKind::Der(id) => {
            let _ = write!(out, "der({})", id.name);
        }
        ExprKind::Call { func, args } => {
            out.push_str(&func.name);
            out.push('(');
            for (i, a) in args.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                write_expr(a, out);
            }
            out.push(')');
        }
        ExprKind::Unary(UnOp::Neg, a) => {
            out.push('-');
            wrap(a, 7, out);
        }
        ExprKind::Unary(UnOp::Not, a) => {
            out.push_str("not ");
            wrap(a, 3, out);
        }
        ExprKind::Binary(op, a, b) => {
            let p = prec(e);
            match op {
                BinOp::Pow => {
                    wrap(a, 9, out);
                    out.push('^');
                    wrap(b, 7, out);
                }
                _ => {
                    wrap(a, p, out);
                    let _ = write!(out, " {} ", op.symbol());
                    // Left-associative: the right operand needs strictly higher precedence.
                    wrap(b, p + 1, out);
                }
            }
        }
        ExprKind::If(c, a, b) => {
            out.push_str("if ");
            write_expr(c, out);
            out.push_str(" then ");
            write_expr(a, out);
            out.push_str(" else ");
            write_expr(b, out);
        }
    }
}

fn attrs(a: &[Attr]) -> String {
    if a.is_empty() {
        return String::new();
    }
    let inner: Vec<String> = a
        .iter()
        .map(|x| format!("{} = {}", x.key.name, expr(&x.value)))
        .collect();
    format!(" ({})", inner.join(", "))
}

fn doc(d: &Option<String>, indent: &str, out: &mut String) {
    if let Some(d) = d {
        for l in d.lines() {
            let _ = writeln!(out, "{indent}/// {l}");
        }
    }
}

fn unit_opt(u: &Option<UnitExpr>) -> String {
    u.as_ref()
        .map(|u| format!(": {}", units::text(u)))
        .unwrap_or_default()
}

fn param(p: &ParamDecl, indent: &str, out: &mut String) {
    doc(&p.doc, indent, out);
    let _ = writeln!(
        out,
        "{indent}parameter {}: {} = {}{};",
        p.name.name,
        units::text(&p.unit),
        expr(&p.value),
        attrs(&p.attrs)
    );
}

fn constant(c: &ConstDecl, indent: &str, out: &mut String) {
    doc(&c.doc, indent, out);
    let _ = writeln!(
        out,
        "{indent}constant {}{} = {};",
        c.name.name,
        unit_opt(&c.unit),
        expr(&c.value)
    );
}

/// Prints a whole module.
pub fn module(m: &Module) -> String {
    let mut out = String::new();
    for item in &m.items {
        match item {
            Item::Import(i) => {
                let _ = writeln!(out, "import \"{}\";", i.path);
            }
            Item::Group(g) => {
                doc(&g.doc, "", &mut out);
                let _ = writeln!(out, "group {} {{", g.name.name);
                for c in &g.constants {
                    constant(c, "    ", &mut out);
                }
                for p in &g.parameters {
                    param(p, "    ", &mut out);
                }
                out.push_str("}\n");
            }
            Item::Constant(c) => constant(c, "", &mut out),
            Item::Parameter(p) => param(p, "", &mut out),
            Item::Function(f) => {
                doc(&f.doc, "", &mut out);
                let ps: Vec<String> = f
                    .params
                    .iter()
                    .map(|(n, u)| format!("{}: {}", n.name, units::text(u)))
                    .collect();
                let _ = write!(
                    out,
                    "function {}({}) -> {}",
                    f.name.name,
                    ps.join(", "),
                    units::text(&f.ret)
                );
                if f.lets.is_empty() {
                    let _ = writeln!(out, " = {};", expr(&f.body));
                } else {
                    out.push_str(" {\n");
                    for l in &f.lets {
                        let _ = writeln!(
                            out,
                            "    let {}{} = {};",
                            l.name.name,
                            unit_opt(&l.unit),
                            expr(&l.value)
                        );
                    }
                    let _ = writeln!(out, "    {}\n}}", expr(&f.body));
                }
            }
            Item::Model(m) => model(m, &mut out),
            Item::Track(t) => {
                doc(&t.doc, "", &mut out);
                let _ = writeln!(out, "track {} {{", t.name.name);
                for it in &t.items {
                    let s = match &it.kind {
                        TrackItemKind::Start { x, y, heading } => format!(
                            "start ({}, {}) heading {};",
                            expr(x),
                            expr(y),
                            expr(heading)
                        ),
                        TrackItemKind::Width(e) => format!("width {};", expr(e)),
                        TrackItemKind::Margin(e) => format!("margin {};", expr(e)),
                        TrackItemKind::Straight(e) => format!("straight {};", expr(e)),
                        TrackItemKind::Arc {
                            turn,
                            radius,
                            angle,
                        } => format!(
                            "arc {} {} {};",
                            if *turn == Turn::Left { "left" } else { "right" },
                            paren_if_needed(radius),
                            paren_if_needed(angle)
                        ),
                        TrackItemKind::Csv { path, open } => {
                            format!("csv \"{path}\"{};", if *open { " open" } else { "" })
                        }
                        TrackItemKind::Smoothing(e) => format!("smoothing {};", expr(e)),
                        TrackItemKind::Crossings(e) => format!("crossings {};", expr(e)),
                    };
                    let _ = writeln!(out, "    {s}");
                }
                out.push_str("}\n");
            }
            Item::Problem(p) => problem(p, &mut out),
        }
    }
    out
}

/// Track arcs take two expressions side by side: parenthesise compound ones.
fn paren_if_needed(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Number { .. } | ExprKind::Name(_) | ExprKind::Call { .. } => expr(e),
        _ => format!("({})", expr(e)),
    }
}

fn model(m: &Model, out: &mut String) {
    doc(&m.doc, "", out);
    let ext = m
        .extends
        .as_ref()
        .map(|e| format!(" extends {}", e.name))
        .unwrap_or_default();
    let _ = writeln!(out, "model {}{} {{", m.name.name, ext);
    for it in &m.items {
        let ov = if it.override_span.is_some() {
            "override "
        } else {
            ""
        };
        match &it.kind {
            ModelItemKind::Var(v) => {
                doc(&v.doc, "    ", out);
                let _ = writeln!(
                    out,
                    "    {ov}{} {}: {}{};",
                    v.kind.word(),
                    v.name.name,
                    units::text(&v.unit),
                    attrs(&v.attrs)
                );
            }
            ModelItemKind::Parameter(p) => {
                out.push_str("    ");
                out.push_str(ov);
                let mut s = String::new();
                param(p, "", &mut s);
                out.push_str(s.replace('\n', "\n    ").trim_end_matches(' '));
            }
            ModelItemKind::Constant(c) => {
                let mut s = String::new();
                constant(c, "", &mut s);
                let _ = write!(out, "    {ov}{s}");
            }
            ModelItemKind::Let(l) => {
                doc(&l.doc, "    ", out);
                let _ = writeln!(
                    out,
                    "    {ov}let {}{} = {};",
                    l.name.name,
                    unit_opt(&l.unit),
                    expr(&l.value)
                );
            }
            ModelItemKind::Output(o) => {
                let _ = writeln!(
                    out,
                    "    {ov}output {}{} = {};",
                    o.name.name,
                    unit_opt(&o.unit),
                    expr(&o.value)
                );
            }
            ModelItemKind::Equation(e) => {
                let l = e
                    .label
                    .as_ref()
                    .map(|l| format!("{}: ", l.name))
                    .unwrap_or_default();
                let _ = writeln!(
                    out,
                    "    {ov}equation {l}{} = {};",
                    expr(&e.lhs),
                    expr(&e.rhs)
                );
            }
            ModelItemKind::Constraint(c) => {
                let l = c
                    .label
                    .as_ref()
                    .map(|l| format!("{}: ", l.name))
                    .unwrap_or_default();
                let mut s = expr(&c.sides[0]);
                for (i, (op, _)) in c.ops.iter().enumerate() {
                    if let Some(side) = c.sides.get(i + 1) {
                        let _ = write!(s, " {} {}", op.symbol(), expr(side));
                    }
                }
                let _ = writeln!(out, "    {ov}constraint {l}{s};");
            }
        }
    }
    out.push_str("}\n");
}

fn cond(c: &Condition) -> String {
    match &c.value {
        CondValue::Fixed(e) => format!("{} = {}", c.name.name, expr(e)),
        CondValue::Range(a, b) => format!("{} in [{}, {}]", c.name.name, expr(a), expr(b)),
    }
}

fn problem(p: &Problem, out: &mut String) {
    doc(&p.doc, "", out);
    let ext = p
        .extends
        .as_ref()
        .map(|e| format!(" extends {}", e.name))
        .unwrap_or_default();
    let _ = writeln!(out, "problem {}{ext} {{", p.name.name);
    for it in &p.items {
        let s = match &it.kind {
            ProblemItemKind::Model(m) => format!("model {};", m.name),
            ProblemItemKind::Track { name, on } => match on {
                Some((x, y)) => format!("track {} on ({}, {});", name.name, x.name, y.name),
                None => format!("track {};", name.name),
            },
            ProblemItemKind::Set(n, e) => format!("set {} = {};", n.name, expr(e)),
            ProblemItemKind::Fix(n, e) => format!("fix {} = {};", n.name, expr(e)),
            ProblemItemKind::Initial(c) => format!("initial {};", cond(c)),
            ProblemItemKind::Final(c) => format!("final {};", cond(c)),
            ProblemItemKind::Bound(n, a, b) => {
                format!("bound {} in [{}, {}];", n.name, expr(a), expr(b))
            }
            ProblemItemKind::Minimize(terms) => {
                let mut s = String::from("minimize ");
                for (i, t) in terms.iter().enumerate() {
                    if i > 0 {
                        s.push_str(if t.sign < 0.0 { " - " } else { " + " });
                    } else if t.sign < 0.0 {
                        s.push_str("- ");
                    }
                    if let Some(w) = &t.weight {
                        let _ = write!(s, "{} * ", expr(w));
                    }
                    match &t.atom {
                        ObjAtom::FinalTime => s.push_str("final_time"),
                        ObjAtom::Integral(e) => {
                            let _ = write!(s, "integral({})", expr(e));
                        }
                        ObjAtom::Rate(u) => {
                            let _ = write!(s, "rate({})", u.name);
                        }
                        ObjAtom::Terminal(e) => {
                            let _ = write!(s, "terminal({})", expr(e));
                        }
                    }
                }
                s.push(';');
                s
            }
            ProblemItemKind::Time(t) => match t {
                TimeSpec::Free => "time free;".into(),
                TimeSpec::Fixed(e) => format!("time = {};", expr(e)),
                TimeSpec::Range(a, b) => format!("time in [{}, {}];", expr(a), expr(b)),
            },
            ProblemItemKind::Intervals { n, after } => {
                if after.is_empty() {
                    format!("intervals {n};")
                } else {
                    let a: Vec<String> = after.iter().map(|x| x.to_string()).collect();
                    format!("intervals {n} after {};", a.join(", "))
                }
            }
            ProblemItemKind::IntervalsEvery { every, after } => {
                if after.is_empty() {
                    format!("intervals every {};", expr(every))
                } else {
                    let a: Vec<String> = after.iter().map(expr).collect();
                    format!("intervals every {} after {};", expr(every), a.join(", "))
                }
            }
            ProblemItemKind::Scheme(s) => format!("scheme {};", s.name),
            ProblemItemKind::Controls(s) => format!("controls {};", s.name),
            ProblemItemKind::Mesh(r, None) => format!("mesh {};", r.name),
            ProblemItemKind::Mesh(r, Some(l)) => format!("mesh {} {};", r.name, expr(l)),
            ProblemItemKind::Guess(g) => match g {
                Guess::Centerline(a) => format!("guess centerline{};", attrs(a)),
                Guess::File(f, _) => format!("guess file \"{f}\";"),
                Guess::From(p) => format!("guess from {};", p.name),
            },
            ProblemItemKind::Independent(v) => format!("independent {};", v.name),
            ProblemItemKind::Optimize(n, a, b) => {
                format!("optimize {} in [{}, {}];", n.name, expr(a), expr(b))
            }
            ProblemItemKind::Periodic(names) if names.is_empty() => "periodic;".to_string(),
            ProblemItemKind::Periodic(names) => {
                let n: Vec<&str> = names.iter().map(|x| x.name.as_str()).collect();
                format!("periodic {};", n.join(", "))
            }
        };
        let _ = writeln!(out, "    {s}");
    }
    out.push_str("}\n");
}
