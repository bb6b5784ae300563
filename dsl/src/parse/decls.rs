//! Declarations: groups, constants, parameters, functions, models and their items.

use pest::iterators::Pair;

use super::{internal, string_text, Builder, Rule, R};
use crate::ast::*;
use crate::source::Span;

impl Builder {
    pub(super) fn group(&self, p: Pair<Rule>) -> R<Group> {
        let mut doc = None;
        let mut name = None;
        let mut parameters = Vec::new();
        let mut constants = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::doc => doc = Some(self.doc(q)),
                Rule::ident => name = Some(self.ident(q)),
                Rule::parameter_decl => {
                    let g = name.as_ref().map(|n: &Ident| n.name.clone());
                    parameters.push(self.parameter(q, g)?)
                }
                Rule::constant_decl => constants.push(self.constant(q)?),
                _ => {}
            }
        }
        let name = name.ok_or_else(|| internal(Span::default(), "a name"))?;
        Ok(Group {
            name,
            parameters,
            constants,
            doc,
        })
    }

    pub(super) fn constant(&self, p: Pair<Rule>) -> R<ConstDecl> {
        let span = self.span(&p);
        let (mut doc, mut name, mut unit, mut value) = (None, None, None, None);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::doc => doc = Some(self.doc(q)),
                Rule::ident => name = Some(self.ident(q)),
                Rule::unit_annot => unit = Some(self.unit_annot(q)?),
                Rule::expr => value = Some(self.expr(q)?),
                Rule::description => doc = doc.or(Some(self.description(q))),
                _ => {}
            }
        }
        Ok(ConstDecl {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            unit,
            value: value.ok_or_else(|| internal(span, "a value"))?,
            doc,
        })
    }

    pub(super) fn parameter(&self, p: Pair<Rule>, group: Option<String>) -> R<ParamDecl> {
        let span = self.span(&p);
        let (mut doc, mut name, mut unit, mut value, mut attrs) =
            (None, None, None, None, Vec::new());
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::doc => doc = Some(self.doc(q)),
                Rule::ident => name = Some(self.ident(q)),
                Rule::unit_annot => unit = Some(self.unit_annot(q)?),
                Rule::expr => value = Some(self.expr(q)?),
                Rule::attributes => attrs = self.attributes(q)?,
                Rule::description => doc = doc.or(Some(self.description(q))),
                _ => {}
            }
        }
        Ok(ParamDecl {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            unit: unit.ok_or_else(|| internal(span, "a unit"))?,
            value: value.ok_or_else(|| internal(span, "a value"))?,
            attrs,
            doc,
            group,
        })
    }

    pub(super) fn description(&self, p: Pair<Rule>) -> String {
        p.into_inner().next().map(string_text).unwrap_or_default()
    }

    pub(super) fn attributes(&self, p: Pair<Rule>) -> R<Vec<Attr>> {
        let mut out = Vec::new();
        for a in p.into_inner() {
            let mut it = a.into_inner();
            let (Some(k), Some(v)) = (it.next(), it.next()) else {
                continue;
            };
            out.push(Attr {
                key: self.ident(k),
                value: self.expr(v)?,
            });
        }
        Ok(out)
    }

    pub(super) fn function(&self, p: Pair<Rule>) -> R<Function> {
        let span = self.span(&p);
        let (mut doc, mut name, mut params, mut ret, mut lets, mut body) =
            (None, None, Vec::new(), None, Vec::new(), None);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::doc => doc = Some(self.doc(q)),
                Rule::ident => name = Some(self.ident(q)),
                Rule::fn_params => {
                    for fp in q.into_inner() {
                        let mut it = fp.into_inner();
                        let (Some(n), Some(u)) = (it.next(), it.next()) else {
                            continue;
                        };
                        params.push((self.ident(n), self.unit_expr(u)?));
                    }
                }
                Rule::unit_expr => ret = Some(self.unit_expr(q)?),
                Rule::fn_body => {
                    for b in q.into_inner() {
                        match b.as_rule() {
                            Rule::let_decl => lets.push(self.let_decl(b)?),
                            Rule::expr => body = Some(self.expr(b)?),
                            _ => {}
                        }
                    }
                }
                _ => {}
            }
        }
        Ok(Function {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            params,
            ret: ret.ok_or_else(|| internal(span, "a unit"))?,
            lets,
            body: body.ok_or_else(|| internal(span, "a body"))?,
            doc,
            span,
        })
    }

    pub(super) fn model(&self, p: Pair<Rule>) -> R<Model> {
        let span = self.span(&p);
        let (mut doc, mut name, mut extends, mut items) = (None, None, None, Vec::new());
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
                Rule::model_item => items.push(self.model_item(q)?),
                _ => {}
            }
        }
        Ok(Model {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            extends,
            items,
            doc,
            span,
        })
    }

    pub(super) fn model_item(&self, p: Pair<Rule>) -> R<ModelItem> {
        let span = self.span(&p);
        let mut doc = None;
        let mut override_span = None;
        let mut kind = None;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::doc => doc = Some(self.doc(q)),
                Rule::override_kw => override_span = Some(self.span(&q)),
                Rule::var_decl => kind = Some(ModelItemKind::Var(self.var_decl(q)?)),
                Rule::parameter_decl => {
                    kind = Some(ModelItemKind::Parameter(self.parameter(q, None)?))
                }
                Rule::constant_decl => kind = Some(ModelItemKind::Constant(self.constant(q)?)),
                Rule::let_decl => kind = Some(ModelItemKind::Let(self.let_decl(q)?)),
                Rule::output_decl => kind = Some(ModelItemKind::Output(self.output(q)?)),
                Rule::equation => kind = Some(ModelItemKind::Equation(self.equation(q)?)),
                Rule::constraint => kind = Some(ModelItemKind::Constraint(self.constraint(q)?)),
                _ => {}
            }
        }
        let mut kind = kind.ok_or_else(|| internal(span, "a declaration"))?;
        if let Some(d) = doc {
            match &mut kind {
                ModelItemKind::Var(v) => v.doc = Some(d),
                ModelItemKind::Parameter(v) => v.doc = Some(d),
                ModelItemKind::Constant(v) => v.doc = Some(d),
                ModelItemKind::Let(v) => v.doc = Some(d),
                ModelItemKind::Output(v) => v.doc = Some(d),
                ModelItemKind::Equation(v) => v.doc = Some(d),
                ModelItemKind::Constraint(v) => v.doc = Some(d),
            }
        }
        Ok(ModelItem {
            override_span,
            kind,
            span,
        })
    }

    pub(super) fn var_decl(&self, p: Pair<Rule>) -> R<VarDecl> {
        let span = self.span(&p);
        let (mut kind, mut name, mut unit, mut attrs, mut doc) =
            (None, None, None, Vec::new(), None);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::var_kind => {
                    kind = Some(match q.as_str() {
                        "state" => VarKind::State,
                        "algebraic" => VarKind::Algebraic,
                        _ => VarKind::Control,
                    })
                }
                Rule::ident => name = Some(self.ident(q)),
                Rule::unit_annot => unit = Some(self.unit_annot(q)?),
                Rule::attributes => attrs = self.attributes(q)?,
                Rule::description => doc = Some(self.description(q)),
                _ => {}
            }
        }
        Ok(VarDecl {
            kind: kind.ok_or_else(|| internal(span, "a kind"))?,
            name: name.ok_or_else(|| internal(span, "a name"))?,
            unit: unit.ok_or_else(|| internal(span, "a unit"))?,
            attrs,
            doc,
        })
    }

    pub(super) fn let_decl(&self, p: Pair<Rule>) -> R<LetDecl> {
        let span = self.span(&p);
        let (mut doc, mut name, mut unit, mut value) = (None, None, None, None);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::doc => doc = Some(self.doc(q)),
                Rule::ident => name = Some(self.ident(q)),
                Rule::unit_annot => unit = Some(self.unit_annot(q)?),
                Rule::expr => value = Some(self.expr(q)?),
                _ => {}
            }
        }
        Ok(LetDecl {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            unit,
            value: value.ok_or_else(|| internal(span, "a value"))?,
            doc,
        })
    }

    pub(super) fn output(&self, p: Pair<Rule>) -> R<OutputDecl> {
        let span = self.span(&p);
        let (mut name, mut unit, mut value, mut doc) = (None, None, None, None);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::ident => name = Some(self.ident(q)),
                Rule::unit_annot => unit = Some(self.unit_annot(q)?),
                Rule::expr => value = Some(self.expr(q)?),
                Rule::description => doc = Some(self.description(q)),
                _ => {}
            }
        }
        Ok(OutputDecl {
            name: name.ok_or_else(|| internal(span, "a name"))?,
            unit,
            value: value.ok_or_else(|| internal(span, "a value"))?,
            doc,
        })
    }

    pub(super) fn label(&self, p: Pair<Rule>) -> Option<Ident> {
        p.into_inner().next().map(|i| self.ident(i))
    }

    pub(super) fn equation(&self, p: Pair<Rule>) -> R<Equation> {
        let span = self.span(&p);
        let mut label = None;
        let mut sides = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::label => label = self.label(q),
                Rule::arith => sides.push(self.arith(q)?),
                _ => {}
            }
        }
        let rhs = sides.pop().ok_or_else(|| internal(span, "a right side"))?;
        let lhs = sides.pop().ok_or_else(|| internal(span, "a left side"))?;
        Ok(Equation {
            label,
            lhs,
            rhs,
            span,
            doc: None,
        })
    }

    pub(super) fn constraint(&self, p: Pair<Rule>) -> R<Constraint> {
        let span = self.span(&p);
        let mut label = None;
        let mut sides = Vec::new();
        let mut ops = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::label => label = self.label(q),
                Rule::arith => sides.push(self.arith(q)?),
                Rule::rel_op => {
                    let op = match q.as_str() {
                        "<=" => RelOp::Le,
                        ">=" => RelOp::Ge,
                        _ => RelOp::Eq,
                    };
                    ops.push((op, self.span(&q)));
                }
                _ => {}
            }
        }
        Ok(Constraint {
            label,
            sides,
            ops,
            span,
            doc: None,
        })
    }
}
