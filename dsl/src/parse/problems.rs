//! Tracks and problems.

use pest::iterators::Pair;

use super::{internal, string_text, Builder, Rule, R};
use crate::ast::*;
use crate::diagnostic::Diagnostic;

impl Builder {
    pub(super) fn track(&self, p: Pair<Rule>) -> R<Track> {
        let span = self.span(&p);
        let (mut doc, mut name, mut items) = (None, None, Vec::new());
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::doc => doc = Some(self.doc(q)),
                Rule::ident => name = Some(self.ident(q)),
                Rule::track_item => {
                    for s in q.into_inner() {
                        if s.as_rule() == Rule::doc {
                            continue;
                        }
                        items.push(self.track_item(s)?);
                    }
                }
                _ => {}
            }
        }
        Ok(Track {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            items,
            doc,
            span,
        })
    }

    pub(super) fn track_item(&self, p: Pair<Rule>) -> R<TrackItem> {
        let span = self.span(&p);
        let rule = p.as_rule();
        let kind = match rule {
            Rule::track_start => {
                let mut e = self.exprs(p)?.into_iter();
                match (e.next(), e.next(), e.next()) {
                    (Some(x), Some(y), Some(heading)) => TrackItemKind::Start { x, y, heading },
                    _ => return Err(internal(span, "`start (x, y) heading a;`")),
                }
            }
            Rule::track_width
            | Rule::track_margin
            | Rule::track_straight
            | Rule::track_smoothing
            | Rule::track_crossings => {
                let e = self
                    .exprs(p)?
                    .into_iter()
                    .next()
                    .ok_or_else(|| internal(span, "an expression"))?;
                match rule {
                    Rule::track_width => TrackItemKind::Width(e),
                    Rule::track_margin => TrackItemKind::Margin(e),
                    Rule::track_smoothing => TrackItemKind::Smoothing(e),
                    Rule::track_crossings => TrackItemKind::Crossings(e),
                    _ => TrackItemKind::Straight(e),
                }
            }
            Rule::track_arc => {
                let text = p.as_str();
                let turn = if text.contains("right") {
                    Turn::Right
                } else {
                    Turn::Left
                };
                let mut e = self.exprs(p)?.into_iter();
                match (e.next(), e.next()) {
                    (Some(radius), Some(angle)) => TrackItemKind::Arc {
                        turn,
                        radius,
                        angle,
                    },
                    _ => return Err(internal(span, "`arc left radius angle;`")),
                }
            }
            Rule::track_csv => {
                let (mut path, mut open) = (String::new(), false);
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::string => path = string_text(q),
                        Rule::kw_open => open = true,
                        _ => {}
                    }
                }
                TrackItemKind::Csv { path, open }
            }
            _ => return Err(internal(span, "a track statement")),
        };
        Ok(TrackItem { kind, span })
    }

    pub(super) fn problem(&self, p: Pair<Rule>) -> R<Problem> {
        let span = self.span(&p);
        let (mut doc, mut name, mut items, mut extends) = (None, None, Vec::new(), None);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::doc => doc = Some(self.doc(q)),
                Rule::ident => name = Some(self.ident(q)),
                Rule::extends => {
                    extends = q
                        .into_inner()
                        .find(|x| x.as_rule() == Rule::ident)
                        .map(|x| self.ident(x))
                }
                Rule::problem_item => {
                    for s in q.into_inner() {
                        if s.as_rule() == Rule::doc {
                            continue;
                        }
                        items.push(self.problem_item(s)?);
                    }
                }
                _ => {}
            }
        }
        Ok(Problem {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            extends,
            items,
            doc,
            span,
        })
    }

    pub(super) fn range(&self, p: Pair<Rule>) -> R<(Expr, Expr)> {
        let span = self.span(&p);
        let mut e = self.exprs(p)?.into_iter();
        match (e.next(), e.next()) {
            (Some(a), Some(b)) => Ok((a, b)),
            _ => Err(internal(span, "a range `[lo, hi]`")),
        }
    }

    pub(super) fn condition(&self, p: Pair<Rule>) -> R<Condition> {
        let span = self.span(&p);
        let mut name = None;
        let mut value = None;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::ident => name = Some(self.ident(q)),
                Rule::expr => value = Some(CondValue::Fixed(self.expr(q)?)),
                Rule::range => {
                    let (a, b) = self.range(q)?;
                    value = Some(CondValue::Range(a, b));
                }
                _ => {}
            }
        }
        Ok(Condition {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            value: value.ok_or_else(|| internal(span, "a value or a range"))?,
        })
    }

    pub(super) fn problem_item(&self, p: Pair<Rule>) -> R<ProblemItem> {
        let span = self.span(&p);
        let kind = match p.as_rule() {
            Rule::p_model => ProblemItemKind::Model(self.first_ident(&p)?),
            Rule::p_track => {
                let ids: Vec<Ident> = p
                    .into_inner()
                    .filter(|q| q.as_rule() == Rule::ident)
                    .map(|q| self.ident(q))
                    .collect();
                let mut it = ids.into_iter();
                let name = it.next().ok_or_else(|| internal(span, "a track name"))?;
                let on = match (it.next(), it.next()) {
                    (Some(x), Some(y)) => Some((x, y)),
                    _ => None,
                };
                ProblemItemKind::Track { name, on }
            }
            Rule::p_set | Rule::p_fix => {
                let is_set = p.as_rule() == Rule::p_set;
                let name = self.first_ident(&p)?;
                let e = self
                    .exprs(p)?
                    .into_iter()
                    .next()
                    .ok_or_else(|| internal(span, "an expression"))?;
                if is_set {
                    ProblemItemKind::Set(name, e)
                } else {
                    ProblemItemKind::Fix(name, e)
                }
            }
            Rule::p_initial | Rule::p_final => {
                let is_initial = p.as_rule() == Rule::p_initial;
                let c = p
                    .into_inner()
                    .find(|q| q.as_rule() == Rule::condition)
                    .ok_or_else(|| internal(span, "a condition"))?;
                let c = self.condition(c)?;
                if is_initial {
                    ProblemItemKind::Initial(c)
                } else {
                    ProblemItemKind::Final(c)
                }
            }
            Rule::p_optimize => {
                let name = self.first_ident(&p)?;
                let r = p
                    .into_inner()
                    .find(|q| q.as_rule() == Rule::range)
                    .ok_or_else(|| internal(span, "a range"))?;
                let (a, b) = self.range(r)?;
                ProblemItemKind::Optimize(name, a, b)
            }
            Rule::p_bound => {
                let name = self.first_ident(&p)?;
                let r = p
                    .into_inner()
                    .find(|q| q.as_rule() == Rule::range)
                    .ok_or_else(|| internal(span, "a range"))?;
                let (a, b) = self.range(r)?;
                ProblemItemKind::Bound(name, a, b)
            }
            Rule::p_minimize => {
                let obj = p
                    .into_inner()
                    .find(|q| q.as_rule() == Rule::objective)
                    .ok_or_else(|| internal(span, "an objective"))?;
                ProblemItemKind::Minimize(self.objective(obj)?)
            }
            Rule::p_time => {
                let text = p.as_str();
                let inner: Vec<Pair<Rule>> = p.into_inner().collect();
                if let Some(r) = inner.iter().find(|q| q.as_rule() == Rule::range) {
                    let (a, b) = self.range(r.clone())?;
                    ProblemItemKind::Time(TimeSpec::Range(a, b))
                } else if let Some(e) = inner.iter().find(|q| q.as_rule() == Rule::expr) {
                    ProblemItemKind::Time(TimeSpec::Fixed(self.expr(e.clone())?))
                } else if text.contains("free") {
                    ProblemItemKind::Time(TimeSpec::Free)
                } else {
                    return Err(internal(span, "`free`, `= T` or `in [lo, hi]`"));
                }
            }
            Rule::p_intervals => {
                let mut nums = Vec::new();
                for q in p.into_inner().filter(|q| q.as_rule() == Rule::integer) {
                    let qs = self.span(&q);
                    let v: u64 = q.as_str().parse().map_err(|_| Diagnostic::Syntax {
                        span: qs,
                        expected: vec!["an integer that fits in 64 bits".into()],
                        found: format!("`{}`", q.as_str()),
                    })?;
                    nums.push(v);
                }
                let mut it = nums.into_iter();
                let n = it.next().ok_or_else(|| internal(span, "an integer"))?;
                ProblemItemKind::Intervals {
                    n,
                    after: it.collect(),
                }
            }
            Rule::p_intervals_every => {
                let mut e = self.exprs(p)?.into_iter();
                let every = e.next().ok_or_else(|| internal(span, "a length"))?;
                ProblemItemKind::IntervalsEvery {
                    every,
                    after: e.collect(),
                }
            }
            Rule::p_scheme => ProblemItemKind::Scheme(self.first_ident(&p)?),
            Rule::p_controls => {
                let id = p
                    .into_inner()
                    .find(|q| matches!(q.as_rule(), Rule::ident | Rule::kw_constant))
                    .map(|q| self.ident(q))
                    .ok_or_else(|| internal(span, "`constant` or `linear`"))?;
                ProblemItemKind::Controls(id)
            }
            Rule::p_mesh => {
                let rule = self.first_ident(&p)?;
                let length = self.exprs(p)?.into_iter().next();
                ProblemItemKind::Mesh(rule, length)
            }
            Rule::p_independent => ProblemItemKind::Independent(self.first_ident(&p)?),
            Rule::p_periodic => ProblemItemKind::Periodic(
                p.into_inner()
                    .filter(|q| q.as_rule() == Rule::ident)
                    .map(|q| self.ident(q))
                    .collect(),
            ),
            Rule::p_guess => {
                let g = p
                    .into_inner()
                    .find(|q| q.as_rule() != Rule::kw_guess)
                    .ok_or_else(|| internal(span, "a guess"))?;
                let gs = self.span(&g);
                ProblemItemKind::Guess(match g.as_rule() {
                    Rule::guess_from => Guess::From(self.first_ident(&g)?),
                    Rule::guess_file => {
                        let s = g
                            .into_inner()
                            .find(|q| q.as_rule() == Rule::string)
                            .map(string_text)
                            .unwrap_or_default();
                        Guess::File(s, gs)
                    }
                    _ => {
                        let attrs = match g.into_inner().find(|q| q.as_rule() == Rule::attributes) {
                            Some(a) => self.attributes(a)?,
                            None => Vec::new(),
                        };
                        Guess::Centerline(attrs)
                    }
                })
            }
            _ => return Err(internal(span, "a problem statement")),
        };
        Ok(ProblemItem { kind, span })
    }

    pub(super) fn objective(&self, p: Pair<Rule>) -> R<Vec<ObjTerm>> {
        let mut terms = Vec::new();
        let mut sign = 1.0;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::add_op => sign = if q.as_str() == "-" { -1.0 } else { 1.0 },
                Rule::obj_term => {
                    let span = self.span(&q);
                    let mut weight = None;
                    let mut atom = None;
                    for t in q.into_inner() {
                        match t.as_rule() {
                            Rule::weight => {
                                let f = t.into_inner().next().and_then(|a| a.into_inner().next());
                                if let Some(f) = f {
                                    weight = Some(self.factor(f)?);
                                }
                            }
                            Rule::obj_atom => {
                                let a = t
                                    .into_inner()
                                    .next()
                                    .ok_or_else(|| internal(span, "an objective term"))?;
                                atom = Some(match a.as_rule() {
                                    Rule::kw_final_time => ObjAtom::FinalTime,
                                    Rule::obj_integral => ObjAtom::Integral(
                                        self.exprs(a)?
                                            .into_iter()
                                            .next()
                                            .ok_or_else(|| internal(span, "an expression"))?,
                                    ),
                                    Rule::obj_terminal => ObjAtom::Terminal(
                                        self.exprs(a)?
                                            .into_iter()
                                            .next()
                                            .ok_or_else(|| internal(span, "an expression"))?,
                                    ),
                                    _ => ObjAtom::Rate(self.first_ident(&a)?),
                                });
                            }
                            _ => {}
                        }
                    }
                    terms.push(ObjTerm {
                        sign,
                        weight,
                        atom: atom.ok_or_else(|| internal(span, "a term"))?,
                        span,
                    });
                    sign = 1.0;
                }
                _ => {}
            }
        }
        Ok(terms)
    }
}
