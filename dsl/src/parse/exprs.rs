//! Units and expressions, with their precedence levels.

use pest::iterators::Pair;

use super::{internal, Builder, Rule, R};
use crate::ast::*;
use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// Deepest expression tree the parser builds: operators, calls and `if`s
/// nested in one written expression (a flat chain `a + b + c` nests to the
/// left, one level per operator). Every later stage recurses over
/// expressions, and this bound keeps that recursion within any thread's
/// stack.
pub const MAX_EXPR_DEPTH: usize = 500;

impl Builder {
    pub(super) fn unit_annot(&self, p: Pair<Rule>) -> R<UnitExpr> {
        let span = self.span(&p);
        let u = p
            .into_inner()
            .next()
            .ok_or_else(|| internal(span, "a unit"))?;
        self.unit_expr(u)
    }

    /// `unit_expr`: left-associative `*` and `/`.
    pub(super) fn unit_expr(&self, p: Pair<Rule>) -> R<UnitExpr> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let first = it.next().ok_or_else(|| internal(span, "a unit"))?;
        let mut acc = self.unit_term(first)?;
        let mut factors = 1;
        while let (Some(op), Some(t)) = (it.next(), it.next()) {
            factors += 1;
            self.unit_factors(factors, &op)?;
            let rhs = self.unit_term(t)?;
            let s = acc.span.to(rhs.span);
            acc = UnitExpr {
                node: if op.as_str() == "*" {
                    UnitNode::Mul(Box::new(acc), Box::new(rhs))
                } else {
                    UnitNode::Div(Box::new(acc), Box::new(rhs))
                },
                span: s,
            };
        }
        Ok(acc)
    }

    /// A unit is a left-nested chain of its factors: at most [`MAX_EXPR_DEPTH`] of them.
    fn unit_factors(&self, n: usize, at: &Pair<Rule>) -> R<()> {
        if n <= MAX_EXPR_DEPTH {
            return Ok(());
        }
        Err(Box::new(Diagnostic::Syntax {
            span: self.span(at),
            expected: vec![],
            found: format!(
                "`{}` (nested too deeply: a unit may have at most {MAX_EXPR_DEPTH} factors)",
                at.as_str().chars().take(20).collect::<String>()
            ),
        }))
    }

    pub(super) fn unit_term(&self, p: Pair<Rule>) -> R<UnitExpr> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let base = it.next().ok_or_else(|| internal(span, "a unit"))?;
        let base_span = self.span(&base);
        let base = match base.as_rule() {
            Rule::unit_one => UnitExpr {
                node: UnitNode::One,
                span: base_span,
            },
            Rule::ident | Rule::unit_name => UnitExpr {
                node: UnitNode::Name(self.ident(base)),
                span: base_span,
            },
            _ => self.unit_expr(base)?,
        };
        match it.next() {
            None => Ok(base),
            Some(pw) => {
                let (n, d) = self.unit_pow(pw)?;
                Ok(UnitExpr {
                    node: UnitNode::Pow(Box::new(base), n, d),
                    span,
                })
            }
        }
    }

    pub(super) fn unit_pow(&self, p: Pair<Rule>) -> R<(i32, i32)> {
        let span = self.span(&p);
        let nums: Vec<&str> = if p.as_rule() == Rule::signed_int {
            vec![p.as_str()]
        } else {
            p.into_inner().map(|q| q.as_str()).collect()
        };
        let bad = || {
            Box::new(Diagnostic::Syntax {
                span,
                expected: vec!["a small integer power".into()],
                found: "a power out of range".into(),
            })
        };
        let n: i32 = nums.first().ok_or_else(bad)?.parse().map_err(|_| bad())?;
        let d: i32 = match nums.get(1) {
            Some(d) => d.parse().map_err(|_| bad())?,
            None => 1,
        };
        if d == 0 || n.abs() > 64 || d > 64 {
            return Err(bad());
        }
        Ok((n, d))
    }

    /// `unit_suffix` after a number: a bracketed unit or a run of unit words.
    pub(super) fn unit_suffix(&self, p: Pair<Rule>) -> R<UnitExpr> {
        let span = self.span(&p);
        let mut acc: Option<UnitExpr> = None;
        let mut pending_op: Option<String> = None;
        let mut factors = 0;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::unit_expr => return self.unit_expr(q),
                Rule::unit_mul => {
                    pending_op = Some(q.as_str().trim().chars().next().unwrap_or('*').to_string())
                }
                Rule::unit_word => {
                    factors += 1;
                    self.unit_factors(factors, &q)?;
                    let ws = self.span(&q);
                    let mut it = q.into_inner();
                    let name = it.next().ok_or_else(|| internal(ws, "a unit"))?;
                    let mut w = UnitExpr {
                        node: UnitNode::Name(self.ident(name)),
                        span: ws,
                    };
                    if let Some(pw) = it.next() {
                        let (n, d) = self.unit_pow(pw)?;
                        w = UnitExpr {
                            node: UnitNode::Pow(Box::new(w), n, d),
                            span: ws,
                        };
                    }
                    acc = Some(match acc {
                        None => w,
                        Some(a) => {
                            let s = a.span.to(w.span);
                            let node = if pending_op.as_deref() == Some("/") {
                                UnitNode::Div(Box::new(a), Box::new(w))
                            } else {
                                UnitNode::Mul(Box::new(a), Box::new(w))
                            };
                            UnitExpr { node, span: s }
                        }
                    });
                }
                _ => {}
            }
        }
        acc.ok_or_else(|| internal(span, "a unit"))
    }

    /// An expression, at most [`MAX_EXPR_DEPTH`] nodes deep.
    pub(super) fn expr(&self, p: Pair<Rule>) -> R<Expr> {
        self.expr_d(p).map(|(e, _)| e)
    }

    /// An additive expression (a side of an equation or a constraint).
    pub(super) fn arith(&self, p: Pair<Rule>) -> R<Expr> {
        self.expr_d(p).map(|(e, _)| e)
    }

    /// A factor (an objective weight).
    pub(super) fn factor(&self, p: Pair<Rule>) -> R<Expr> {
        self.factor_d(p).map(|(e, _)| e)
    }

    /// A node over children of depth `below`: an error past the limit, at `at`.
    fn node(&self, kind: ExprKind, span: Span, below: usize, at: (Span, &str)) -> R<(Expr, usize)> {
        let depth = below + 1;
        if depth > MAX_EXPR_DEPTH {
            let (at, text) = at;
            return Err(Box::new(Diagnostic::Syntax {
                span: at,
                expected: vec![],
                found: format!(
                    "`{text}` (nested too deeply: an expression may be at most {MAX_EXPR_DEPTH} operations deep; split a long sum or chain into `let`s)"
                ),
            }));
        }
        Ok((Expr { kind, span }, depth))
    }

    /// Each builder returns the expression and its depth (a leaf is 1).
    fn expr_d(&self, p: Pair<Rule>) -> R<(Expr, usize)> {
        match p.as_rule() {
            Rule::expr | Rule::paren => {
                let span = self.span(&p);
                let inner = p
                    .into_inner()
                    .next()
                    .ok_or_else(|| internal(span, "an expression"))?;
                self.expr_d(inner)
            }
            Rule::disj | Rule::conj => self.left_assoc(p),
            Rule::negation => {
                let span = self.span(&p);
                let mut nots = Vec::new();
                let mut body = None;
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::not_op => nots.push(self.span(&q)),
                        _ => body = Some(self.expr_d(q)?),
                    }
                }
                let (mut e, mut d) = body.ok_or_else(|| internal(span, "an expression"))?;
                for s in nots.into_iter().rev() {
                    let sp = s.to(e.span);
                    (e, d) =
                        self.node(ExprKind::Unary(UnOp::Not, Box::new(e)), sp, d, (s, "not"))?;
                }
                Ok((e, d))
            }
            Rule::comparison | Rule::arith | Rule::term => self.left_assoc(p),
            Rule::factor => self.factor_d(p),
            _ => self.atom_d(p),
        }
    }

    /// Folds `a op b op c` left to right, for every binary level.
    fn left_assoc(&self, p: Pair<Rule>) -> R<(Expr, usize)> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let first = it.next().ok_or_else(|| internal(span, "an expression"))?;
        let (mut acc, mut depth) = self.expr_d(first)?;
        while let Some(op) = it.next() {
            let rhs = it.next().ok_or_else(|| internal(span, "an operand"))?;
            let (rhs, rd) = self.expr_d(rhs)?;
            let bop = match op.as_str() {
                "+" => BinOp::Add,
                "-" => BinOp::Sub,
                "*" => BinOp::Mul,
                "/" => BinOp::Div,
                "<" => BinOp::Lt,
                "<=" => BinOp::Le,
                ">" => BinOp::Gt,
                ">=" => BinOp::Ge,
                "==" => BinOp::Eq,
                "!=" => BinOp::Ne,
                "and" => BinOp::And,
                "or" => BinOp::Or,
                _ => return Err(internal(self.span(&op), "an operator")),
            };
            let s = acc.span.to(rhs.span);
            (acc, depth) = self.node(
                ExprKind::Binary(bop, Box::new(acc), Box::new(rhs)),
                s,
                depth.max(rd),
                (self.span(&op), op.as_str()),
            )?;
        }
        Ok((acc, depth))
    }

    fn factor_d(&self, p: Pair<Rule>) -> R<(Expr, usize)> {
        let span = self.span(&p);
        let mut negs = Vec::new();
        let mut body = None;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::neg_op => negs.push(self.span(&q)),
                Rule::power => body = Some(self.power(q)?),
                _ => {}
            }
        }
        let (mut e, mut d) = body.ok_or_else(|| internal(span, "an expression"))?;
        for s in negs.into_iter().rev() {
            let sp = s.to(e.span);
            (e, d) = self.node(ExprKind::Unary(UnOp::Neg, Box::new(e)), sp, d, (s, "-"))?;
        }
        Ok((e, d))
    }

    fn power(&self, p: Pair<Rule>) -> R<(Expr, usize)> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let (base, bd) = self.atom_d(it.next().ok_or_else(|| internal(span, "an expression"))?)?;
        match it.next() {
            None => Ok((base, bd)),
            Some(exp) => {
                let at = Span::new(self.file, base.span.end as usize, exp.as_span().start());
                let (exp, ed) = self.factor_d(exp)?;
                self.node(
                    ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(exp)),
                    span,
                    bd.max(ed),
                    (at, "^"),
                )
            }
        }
    }

    /// An operand (also a quantity given as text, see `parse_quantity`).
    pub(super) fn atom(&self, p: Pair<Rule>) -> R<Expr> {
        self.atom_d(p).map(|(e, _)| e)
    }

    fn atom_d(&self, p: Pair<Rule>) -> R<(Expr, usize)> {
        let span = self.span(&p);
        let kind = match p.as_rule() {
            Rule::paren | Rule::expr => return self.expr_d(p),
            Rule::if_expr => {
                let mut depth = 0;
                let mut e = Vec::new();
                for q in p.into_inner().filter(|q| q.as_rule() == Rule::expr) {
                    let (x, d) = self.expr_d(q)?;
                    depth = depth.max(d);
                    e.push(x);
                }
                let mut e = e.into_iter();
                return match (e.next(), e.next(), e.next()) {
                    (Some(c), Some(a), Some(b)) => self.node(
                        ExprKind::If(Box::new(c), Box::new(a), Box::new(b)),
                        span,
                        depth,
                        (
                            Span::new(self.file, span.start as usize, span.start as usize + 2),
                            "if",
                        ),
                    ),
                    _ => Err(internal(span, "`if c then a else b`")),
                };
            }
            Rule::quantity => {
                let mut it = p.into_inner();
                let num = it.next().ok_or_else(|| internal(span, "a number"))?;
                let value: f64 = num.as_str().parse().map_err(|_| Diagnostic::Syntax {
                    span,
                    expected: vec!["a number".into()],
                    found: format!("`{}`", num.as_str()),
                })?;
                let unit = match it.next() {
                    Some(u) => Some(self.unit_suffix(u)?),
                    None => None,
                };
                ExprKind::Number { value, unit }
            }
            Rule::der_call => ExprKind::Der(self.first_ident(&p)?),
            Rule::call => {
                let mut it = p.into_inner();
                let func = self.ident(it.next().ok_or_else(|| internal(span, "a function name"))?);
                let mut depth = 0;
                let mut args = Vec::new();
                for a in it {
                    let (x, d) = self.expr_d(a)?;
                    depth = depth.max(d);
                    args.push(x);
                }
                let (at, name) = (func.span, func.name.clone());
                return self.node(ExprKind::Call { func, args }, span, depth, (at, &name));
            }
            Rule::name => ExprKind::Name(p.as_str().to_string()),
            _ => return Err(internal(span, "an expression")),
        };
        Ok((Expr { kind, span }, 1))
    }
}
