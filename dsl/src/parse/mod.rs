//! The parser: `.vdm` text to [`ast::Module`](crate::ast::Module), with syntax
//! errors turned into [`Diagnostic`]s that name what was expected.
//!
//! Only syntax lives here: names, units and structure are the checker's.

use pest::iterators::Pair;
use pest::Parser as _;

use crate::ast::*;
use crate::diagnostic::Diagnostic;
use crate::source::{FileId, Span};

mod decls;
mod errors;
mod exprs;
mod problems;

mod grammar {
    #![allow(missing_docs)]
    /// The pest parser generated from `grammar.pest`.
    #[derive(pest_derive::Parser)]
    #[grammar = "grammar.pest"]
    pub struct VdmParser;
}

pub use grammar::Rule;
use grammar::VdmParser;

pub use errors::{invisible, MAX_NESTING};
pub use exprs::MAX_EXPR_DEPTH;

/// Parses one file's text (on a thread with a large stack, see
/// [`crate::with_front_end_stack`]). The error is boxed: a [`Diagnostic`] is
/// large, and a parse returns at most one.
pub fn parse(file: FileId, text: &str) -> Result<Module, Box<Diagnostic>> {
    crate::with_front_end_stack(|| parse_here(file, text))
}

fn parse_here(file: FileId, text: &str) -> R<Module> {
    errors::nesting_guard(file, text)?;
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
            return Err(Box::new(match e {
                Some(e) => errors::syntax_error(file, text, e),
                None => Diagnostic::Syntax {
                    span: Span::new(file, 0, 0),
                    expected: vec![],
                    found: "input the parser rejects".into(),
                },
            }));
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

struct Builder {
    file: FileId,
}

/// The parser's result. The error is boxed: a [`Diagnostic`] is large (a
/// unit mismatch holds two dimensions), parsing returns at most one, and the
/// `Ok` path of every builder stays small.
type R<T> = Result<T, Box<Diagnostic>>;

fn internal(span: Span, what: &str) -> Box<Diagnostic> {
    Box::new(Diagnostic::Syntax {
        span,
        expected: vec![what.to_string()],
        found: "something else".into(),
    })
}

impl Builder {
    pub(super) fn span(&self, p: &Pair<Rule>) -> Span {
        let s = p.as_span();
        Span::new(self.file, s.start(), s.end())
    }

    pub(super) fn ident(&self, p: Pair<Rule>) -> Ident {
        Ident {
            name: p.as_str().to_string(),
            span: self.span(&p),
        }
    }

    pub(super) fn doc(&self, p: Pair<Rule>) -> String {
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

    pub(super) fn item(&self, p: Pair<Rule>) -> R<Item> {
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

    pub(super) fn exprs(&self, p: Pair<Rule>) -> R<Vec<Expr>> {
        p.into_inner()
            .filter(|q| q.as_rule() == Rule::expr)
            .map(|q| self.expr(q))
            .collect()
    }

    pub(super) fn first_ident(&self, p: &Pair<Rule>) -> R<Ident> {
        p.clone()
            .into_inner()
            .find(|q| q.as_rule() == Rule::ident)
            .map(|q| self.ident(q))
            .ok_or_else(|| internal(self.span(p), "a name"))
    }
}

fn string_text(p: Pair<Rule>) -> String {
    p.into_inner()
        .next()
        .map(|s| s.as_str().to_string())
        .unwrap_or_default()
}
