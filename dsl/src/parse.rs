//! The parser: `.vdm` text to [`ast::Module`](crate::ast::Module), with syntax
//! errors turned into [`Diagnostic`]s that name what was expected.
//!
//! Only syntax lives here: names, units and structure are the checker's.

use pest::iterators::Pair;
use pest::Parser as _;

use crate::ast::*;
use crate::diagnostic::Diagnostic;
use crate::source::{FileId, Span};

mod grammar {
    #![allow(missing_docs)]
    /// The pest parser generated from `grammar.pest`.
    #[derive(pest_derive::Parser)]
    #[grammar = "grammar.pest"]
    pub struct VdmParser;
}

pub use grammar::Rule;
use grammar::VdmParser;

/// Parses one file's text.
pub fn parse(file: FileId, text: &str) -> Result<Module, Diagnostic> {
    nesting_guard(file, text)?;
    // Error detail (the tokens that were expected) costs time: parse fast
    // first, and only on failure again with detail. The flag is global to
    // pest, so only this lock ever writes it.
    let mut pairs = match VdmParser::parse(Rule::file, text) {
        Ok(p) => p,
        Err(_) => {
            static DETAIL: std::sync::Mutex<()> = std::sync::Mutex::new(());
            let guard = DETAIL.lock().unwrap_or_else(|p| p.into_inner());
            pest::set_error_detail(true);
            let e = VdmParser::parse(Rule::file, text).err();
            pest::set_error_detail(false);
            drop(guard);
            return Err(match e {
                Some(e) => syntax_error(file, text, e),
                None => Diagnostic::Syntax {
                    span: Span::new(file, 0, 0),
                    expected: vec![],
                    found: "input the parser rejects".into(),
                },
            });
        }
    };
    let root = pairs.next().ok_or_else(|| Diagnostic::Syntax {
        span: Span::new(file, 0, 0),
        expected: vec!["an item".into()],
        found: "end of file".into(),
    })?;
    let b = Builder { file };
    let mut items = Vec::new();
    for p in root.into_inner() {
        if p.as_rule() == Rule::EOI {
            break;
        }
        items.push(b.item(p)?);
    }
    Ok(Module { items })
}

/// Parses a quantity given as text, such as `"230 mm"` or `"-1.5e-4 [1/N]"`, into its SI value and dimension.
pub fn parse_quantity(text: &str) -> Result<(f64, crate::units::Dim), String> {
    let mut pairs = VdmParser::parse(Rule::quantity_input, text)
        .map_err(|_| "expected a number with an optional unit, such as `0.23 m`".to_string())?;
    let root = pairs.next().ok_or("empty quantity")?;
    let mut sign = 1.0;
    for p in root.into_inner() {
        match p.as_rule() {
            Rule::neg_op => sign = -1.0,
            Rule::quantity => {
                let b = Builder { file: FileId(0) };
                let e = b.atom(p).map_err(|d| d.message())?;
                if let ExprKind::Number { value, unit } = e.kind {
                    return match unit {
                        None => Ok((sign * value, crate::units::Dim::ONE)),
                        Some(u) => {
                            let unit = crate::units::eval(&u)
                                .map_err(|id| format!("unknown unit `{}`", id.name))?;
                            Ok((sign * value * unit.scale, unit.dim))
                        }
                    };
                }
            }
            _ => {}
        }
    }
    Err("expected a number with an optional unit, such as `0.23 m`".into())
}

/// Deepest bracket nesting the parser accepts.
const MAX_DEPTH: usize = 128;
/// Most right-nested operators (`^`, unary `-`, `not`) in one statement.
const MAX_CHAIN: usize = 256;

/// Rejects pathologically nested input before the recursive descent sees it,
/// so that no input can exhaust the stack.
fn nesting_guard(file: FileId, text: &str) -> Result<(), Diagnostic> {
    let mut depth = 0usize;
    let mut chain = 0usize;
    let mut prev = ';';
    for (i, c) in text.char_indices() {
        let too_deep = |what: &str| {
            Diagnostic::Syntax {
            span: Span::new(file, i, i + c.len_utf8()),
            expected: vec![],
            found: format!("{what} (nested too deeply: at most {MAX_DEPTH} brackets and {MAX_CHAIN} chained `^`, `-` or `not` per statement)"),
        }
        };
        match c {
            '(' | '[' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(too_deep("`(`"));
                }
            }
            ')' | ']' => depth = depth.saturating_sub(1),
            ';' | '{' | '}' => chain = 0,
            '^' => chain += 1,
            'n' if text[i..].starts_with("not")
                && !text[i + 3..].starts_with(|x: char| x.is_alphanumeric() || x == '_') =>
            {
                chain += 1
            }
            '-' if matches!(
                prev,
                '(' | '[' | ',' | '=' | '+' | '-' | '*' | '/' | '^' | '<' | '>' | 't' | 'e' | 'n'
            ) =>
            {
                chain += 1
            }
            _ => {}
        }
        if chain > MAX_CHAIN {
            return Err(too_deep(&format!("`{c}`")));
        }
        if !c.is_whitespace() {
            prev = c;
        }
    }
    Ok(())
}

fn syntax_error(file: FileId, text: &str, e: pest::error::Error<Rule>) -> Diagnostic {
    let pos = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<String> = Vec::new();
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            if let Some(name) = rule_name(*r) {
                if !expected.iter().any(|x| x == name) {
                    expected.push(name.to_string());
                }
            }
        }
    }
    if let Some(attempts) = e.parse_attempts() {
        for t in attempts.expected_tokens() {
            let token = t.to_string();
            let s = format!("`{token}`");
            let comment = token.starts_with("//") || token == "/*" || token == "\"";
            let punctuation = !comment
                && !token.is_empty()
                && !token.contains("..")
                && token
                    .chars()
                    .all(|c| !c.is_alphanumeric() && !c.is_whitespace());
            if punctuation && !expected.contains(&s) {
                expected.push(s);
            }
        }
    }
    // Rule names that only repeat single tokens already listed.
    for (combined, parts) in [
        ("`+` or `-`", ["`+`", "`-`"]),
        ("`*` or `/`", ["`*`", "`/`"]),
    ] {
        if parts.iter().any(|p| expected.iter().any(|e| e == p)) {
            expected.retain(|e| e != combined);
        }
    }
    expected.sort_by_key(|s| {
        (
            !matches!(s.as_str(), "`;`" | "`}`" | "`)`"),
            !s.starts_with('`'),
            s.clone(),
        )
    });
    let rest = text.get(pos..).unwrap_or("");
    let found = match rest.chars().next() {
        None => "end of file".to_string(),
        Some(c) if c.is_alphanumeric() || c == '_' => {
            let w: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            format!("`{w}`")
        }
        Some(c) => format!("`{c}`"),
    };
    let len = if rest.is_empty() {
        0
    } else {
        rest.chars().next().map(|c| c.len_utf8()).unwrap_or(0)
    };
    // A missing `;` at the end of a line is best shown where it is missing.
    let before = text.get(..pos).unwrap_or("");
    let trimmed = before.trim_end();
    if expected.first().map(String::as_str) == Some("`;`") && before[trimmed.len()..].contains('\n')
    {
        if let Some(c) = trimmed.chars().last() {
            let at = trimmed.len() - c.len_utf8();
            return Diagnostic::Syntax {
                span: Span::new(file, at, trimmed.len()),
                expected,
                found,
            };
        }
    }
    Diagnostic::Syntax {
        span: Span::new(file, pos, pos + len),
        expected,
        found,
    }
}

/// A reader's name for a rule in "expected ..." lists.
fn rule_name(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::import | Rule::kw_import => "`import`",
        Rule::group | Rule::kw_group => "`group`",
        Rule::constant_decl | Rule::kw_constant => "`constant`",
        Rule::parameter_decl | Rule::kw_parameter => "`parameter`",
        Rule::function | Rule::kw_function => "`function`",
        Rule::model | Rule::kw_model | Rule::p_model => "`model`",
        Rule::track | Rule::kw_track | Rule::p_track => "`track`",
        Rule::problem | Rule::kw_problem => "`problem`",
        Rule::model_item | Rule::var_decl | Rule::var_kind => "a declaration",
        Rule::let_decl | Rule::kw_let => "`let`",
        Rule::problem_item => "a problem statement",
        Rule::track_item => "a track statement",
        Rule::expr
        | Rule::arith
        | Rule::term
        | Rule::factor
        | Rule::power
        | Rule::comparison
        | Rule::disj
        | Rule::conj
        | Rule::negation
        | Rule::weight
        | Rule::arith_noobj => "an expression",
        Rule::quantity | Rule::number => "a number",
        Rule::integer => "an integer",
        Rule::ident | Rule::name | Rule::label => "a name",
        Rule::unit_expr | Rule::unit_term | Rule::unit_annot => "a unit",
        Rule::unit_suffix | Rule::unit_word | Rule::unit_name => "a unit",
        Rule::string | Rule::description => "a string",
        Rule::add_op => "`+` or `-`",
        Rule::mul_op => "`*` or `/`",
        Rule::cmp_op => "a comparison",
        Rule::rel_op => "`<=`, `>=` or `==`",
        Rule::attributes => "attributes `(...)`",
        Rule::kw_then => "`then`",
        Rule::kw_else => "`else`",
        Rule::kw_in => "`in`",
        Rule::kw_heading => "`heading`",
        Rule::obj_atom | Rule::obj_term | Rule::objective => "an objective term",
        Rule::range => "a range `[lo, hi]`",
        Rule::EOI => "end of file",
        _ => return None,
    })
}

struct Builder {
    file: FileId,
}

type R<T> = Result<T, Diagnostic>;

fn internal(span: Span, what: &str) -> Diagnostic {
    Diagnostic::Syntax {
        span,
        expected: vec![what.to_string()],
        found: "something else".into(),
    }
}

impl Builder {
    fn span(&self, p: &Pair<Rule>) -> Span {
        let s = p.as_span();
        Span::new(self.file, s.start(), s.end())
    }

    fn ident(&self, p: Pair<Rule>) -> Ident {
        Ident {
            name: p.as_str().to_string(),
            span: self.span(&p),
        }
    }

    fn doc(&self, p: Pair<Rule>) -> String {
        let lines: Vec<String> = p
            .into_inner()
            .map(|l| {
                let t = l.as_str().trim_end_matches('\n').trim_end_matches('\r');
                let t = t.strip_prefix("///").unwrap_or(t);
                t.strip_prefix(' ').unwrap_or(t).to_string()
            })
            .collect();
        lines.join("\n").trim().to_string()
    }

    fn item(&self, p: Pair<Rule>) -> R<Item> {
        let span = self.span(&p);
        Ok(match p.as_rule() {
            Rule::import => {
                let s = p
                    .into_inner()
                    .find(|q| q.as_rule() == Rule::string)
                    .ok_or_else(|| internal(span, "a path"))?;
                Item::Import(Import {
                    path: string_text(s),
                    span,
                })
            }
            Rule::group => Item::Group(self.group(p)?),
            Rule::constant_decl => Item::Constant(self.constant(p)?),
            Rule::parameter_decl => Item::Parameter(self.parameter(p, None)?),
            Rule::function => Item::Function(self.function(p)?),
            Rule::model => Item::Model(self.model(p)?),
            Rule::track => Item::Track(self.track(p)?),
            Rule::problem => Item::Problem(self.problem(p)?),
            _ => return Err(internal(span, "an item")),
        })
    }

    fn group(&self, p: Pair<Rule>) -> R<Group> {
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

    fn constant(&self, p: Pair<Rule>) -> R<ConstDecl> {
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

    fn parameter(&self, p: Pair<Rule>, group: Option<String>) -> R<ParamDecl> {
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

    fn description(&self, p: Pair<Rule>) -> String {
        p.into_inner().next().map(string_text).unwrap_or_default()
    }

    fn attributes(&self, p: Pair<Rule>) -> R<Vec<Attr>> {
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

    fn function(&self, p: Pair<Rule>) -> R<Function> {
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

    fn model(&self, p: Pair<Rule>) -> R<Model> {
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

    fn model_item(&self, p: Pair<Rule>) -> R<ModelItem> {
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

    fn var_decl(&self, p: Pair<Rule>) -> R<VarDecl> {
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

    fn let_decl(&self, p: Pair<Rule>) -> R<LetDecl> {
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

    fn output(&self, p: Pair<Rule>) -> R<OutputDecl> {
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

    fn label(&self, p: Pair<Rule>) -> Option<Ident> {
        p.into_inner().next().map(|i| self.ident(i))
    }

    fn equation(&self, p: Pair<Rule>) -> R<Equation> {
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

    fn constraint(&self, p: Pair<Rule>) -> R<Constraint> {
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

    fn track(&self, p: Pair<Rule>) -> R<Track> {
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

    fn exprs(&self, p: Pair<Rule>) -> R<Vec<Expr>> {
        p.into_inner()
            .filter(|q| q.as_rule() == Rule::expr)
            .map(|q| self.expr(q))
            .collect()
    }

    fn track_item(&self, p: Pair<Rule>) -> R<TrackItem> {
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
            Rule::track_width | Rule::track_margin | Rule::track_straight => {
                let e = self
                    .exprs(p)?
                    .into_iter()
                    .next()
                    .ok_or_else(|| internal(span, "an expression"))?;
                match rule {
                    Rule::track_width => TrackItemKind::Width(e),
                    Rule::track_margin => TrackItemKind::Margin(e),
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
                let s = p
                    .into_inner()
                    .find(|q| q.as_rule() == Rule::string)
                    .map(string_text)
                    .unwrap_or_default();
                TrackItemKind::Csv(s)
            }
            _ => return Err(internal(span, "a track statement")),
        };
        Ok(TrackItem { kind, span })
    }

    fn problem(&self, p: Pair<Rule>) -> R<Problem> {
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

    fn range(&self, p: Pair<Rule>) -> R<(Expr, Expr)> {
        let span = self.span(&p);
        let mut e = self.exprs(p)?.into_iter();
        match (e.next(), e.next()) {
            (Some(a), Some(b)) => Ok((a, b)),
            _ => Err(internal(span, "a range `[lo, hi]`")),
        }
    }

    fn condition(&self, p: Pair<Rule>) -> R<Condition> {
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

    fn first_ident(&self, p: &Pair<Rule>) -> R<Ident> {
        p.clone()
            .into_inner()
            .find(|q| q.as_rule() == Rule::ident)
            .map(|q| self.ident(q))
            .ok_or_else(|| internal(self.span(p), "a name"))
    }

    fn problem_item(&self, p: Pair<Rule>) -> R<ProblemItem> {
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
            Rule::p_scheme => ProblemItemKind::Scheme(self.first_ident(&p)?),
            Rule::p_controls => ProblemItemKind::Controls(self.first_ident(&p)?),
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

    fn objective(&self, p: Pair<Rule>) -> R<Vec<ObjTerm>> {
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

    fn unit_annot(&self, p: Pair<Rule>) -> R<UnitExpr> {
        let span = self.span(&p);
        let u = p
            .into_inner()
            .next()
            .ok_or_else(|| internal(span, "a unit"))?;
        self.unit_expr(u)
    }

    /// `unit_expr`: left-associative `*` and `/`.
    fn unit_expr(&self, p: Pair<Rule>) -> R<UnitExpr> {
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

    fn unit_term(&self, p: Pair<Rule>) -> R<UnitExpr> {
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

    fn unit_pow(&self, p: Pair<Rule>) -> R<(i32, i32)> {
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
    fn unit_suffix(&self, p: Pair<Rule>) -> R<UnitExpr> {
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

    fn expr(&self, p: Pair<Rule>) -> R<Expr> {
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

    fn arith(&self, p: Pair<Rule>) -> R<Expr> {
        self.left_assoc(p)
    }

    /// Folds `a op b op c` left to right, for every binary level.
    fn left_assoc(&self, p: Pair<Rule>) -> R<Expr> {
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

    fn factor(&self, p: Pair<Rule>) -> R<Expr> {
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

    fn power(&self, p: Pair<Rule>) -> R<Expr> {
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

    fn atom(&self, p: Pair<Rule>) -> R<Expr> {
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

fn string_text(p: Pair<Rule>) -> String {
    p.into_inner()
        .next()
        .map(|s| s.as_str().to_string())
        .unwrap_or_default()
}
