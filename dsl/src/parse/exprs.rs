//! Units and expressions, with their precedence levels.

use pest::iterators::Pair;

use super::{internal, Builder, Rule, R};
use crate::ast::*;
use crate::diagnostic::Diagnostic;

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
        while let (Some(op), Some(t)) = (it.next(), it.next()) {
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
        let bad = || Diagnostic::Syntax {
            span,
            expected: vec!["a small integer power".into()],
            found: "a power out of range".into(),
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
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::unit_expr => return self.unit_expr(q),
                Rule::unit_mul => {
                    pending_op = Some(q.as_str().trim().chars().next().unwrap_or('*').to_string())
                }
                Rule::unit_word => {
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

    pub(super) fn expr(&self, p: Pair<Rule>) -> R<Expr> {
        match p.as_rule() {
            Rule::expr | Rule::paren => {
                let span = self.span(&p);
                let inner = p
                    .into_inner()
                    .next()
                    .ok_or_else(|| internal(span, "an expression"))?;
                self.expr(inner)
            }
            Rule::disj | Rule::conj => self.left_assoc(p),
            Rule::negation => {
                let span = self.span(&p);
                let mut nots = Vec::new();
                let mut body = None;
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::not_op => nots.push(self.span(&q)),
                        _ => body = Some(self.expr(q)?),
                    }
                }
                let mut e = body.ok_or_else(|| internal(span, "an expression"))?;
                for s in nots.into_iter().rev() {
                    let sp = s.to(e.span);
                    e = Expr {
                        kind: ExprKind::Unary(UnOp::Not, Box::new(e)),
                        span: sp,
                    };
                }
                Ok(e)
            }
            Rule::comparison => self.left_assoc(p),
            Rule::arith => self.arith(p),
            Rule::term => self.left_assoc(p),
            Rule::factor => self.factor(p),
            _ => self.atom(p),
        }
    }

    pub(super) fn arith(&self, p: Pair<Rule>) -> R<Expr> {
        self.left_assoc(p)
    }

    /// Folds `a op b op c` left to right, for every binary level.
    pub(super) fn left_assoc(&self, p: Pair<Rule>) -> R<Expr> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let first = it.next().ok_or_else(|| internal(span, "an expression"))?;
        let mut acc = self.expr(first)?;
        while let Some(op) = it.next() {
            let rhs = it.next().ok_or_else(|| internal(span, "an operand"))?;
            let rhs = self.expr(rhs)?;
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
            acc = Expr {
                kind: ExprKind::Binary(bop, Box::new(acc), Box::new(rhs)),
                span: s,
            };
        }
        Ok(acc)
    }

    pub(super) fn factor(&self, p: Pair<Rule>) -> R<Expr> {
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
        let mut e = body.ok_or_else(|| internal(span, "an expression"))?;
        for s in negs.into_iter().rev() {
            let sp = s.to(e.span);
            e = Expr {
                kind: ExprKind::Unary(UnOp::Neg, Box::new(e)),
                span: sp,
            };
        }
        Ok(e)
    }

    pub(super) fn power(&self, p: Pair<Rule>) -> R<Expr> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let base = self.atom(it.next().ok_or_else(|| internal(span, "an expression"))?)?;
        match it.next() {
            None => Ok(base),
            Some(exp) => {
                let exp = self.factor(exp)?;
                Ok(Expr {
                    kind: ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(exp)),
                    span,
                })
            }
        }
    }

    pub(super) fn atom(&self, p: Pair<Rule>) -> R<Expr> {
        let span = self.span(&p);
        let kind = match p.as_rule() {
            Rule::paren | Rule::expr => return self.expr(p),
            Rule::if_expr => {
                let mut e = self.exprs(p)?.into_iter();
                match (e.next(), e.next(), e.next()) {
                    (Some(c), Some(a), Some(b)) => {
                        ExprKind::If(Box::new(c), Box::new(a), Box::new(b))
                    }
                    _ => return Err(internal(span, "`if c then a else b`")),
                }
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
                let args = it.map(|a| self.expr(a)).collect::<R<Vec<_>>>()?;
                ExprKind::Call { func, args }
            }
            Rule::name => ExprKind::Name(p.as_str().to_string()),
            _ => return Err(internal(span, "an expression")),
        };
        Ok(Expr { kind, span })
    }
}
