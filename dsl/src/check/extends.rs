//! Model inheritance: a model's items flattened over its `extends` chain,
//! base items first, with `override` replacing an inherited item in place;
//! cycles, duplicates and wrong or missing overrides reported.

use std::collections::HashMap;

use crate::ast::{self, ModelItem};
use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// An item of the flattened model and whether this model (not a base) wrote it.
pub(super) struct Flat<'a> {
    pub(super) item: &'a ModelItem,
    pub(super) own: bool,
}

/// Base items first, then this model's: overrides replace in place.
pub(super) fn flatten<'a>(
    m: &'a ast::Model,
    all: &[&'a ast::Model],
    diags: &mut Vec<Diagnostic>,
    chain: &mut Vec<String>,
) -> Option<Vec<Flat<'a>>> {
    let mut out: Vec<Flat<'a>> = Vec::new();
    if let Some(base) = &m.extends {
        if chain.contains(&base.name) || base.name == m.name.name {
            diags.push(Diagnostic::ExtendsCycle {
                span: base.span,
                model: m.name.name.clone(),
            });
            return None;
        }
        if chain.len() >= super::MAX_EXTENDS {
            diags.push(Diagnostic::TooDeep {
                span: base.span,
                what: format!("the `extends` chain of `{}`", m.name.name),
                depth: chain.len() + 1,
                limit: super::MAX_EXTENDS,
                unit: "models",
            });
            return None;
        }
        let Some(bm) = all.iter().find(|x| x.name.name == base.name) else {
            let names: Vec<String> = all.iter().map(|x| x.name.name.clone()).collect();
            diags.push(super::expr::undeclared(
                base.span,
                &base.name,
                &names,
                Some("`extends` names a model".into()),
            ));
            return None;
        };
        chain.push(m.name.name.clone());
        let inherited = flatten(bm, all, diags, chain)?;
        chain.pop();
        out.extend(inherited.into_iter().map(|f| Flat {
            item: f.item,
            own: false,
        }));
    }
    let mut own_names: HashMap<String, Span> = HashMap::new();
    for item in &m.items {
        let name = item.kind.name();
        if let Some(n) = name {
            if let Some(prev) = own_names.get(&n.name) {
                diags.push(Diagnostic::Duplicate {
                    span: n.span,
                    name: n.name.clone(),
                    previous: *prev,
                });
                continue;
            }
            own_names.insert(n.name.clone(), n.span);
        }
        let existing = name.and_then(|n| {
            out.iter()
                .position(|f| f.item.kind.name().is_some_and(|x| x.name == n.name))
        });
        match (existing, item.override_span) {
            (Some(i), Some(_)) => {
                let old = out[i].item.kind.describe();
                let new = item.kind.describe();
                if old != new {
                    let n = name.map(|n| n.name.clone()).unwrap_or_default();
                    diags.push(Diagnostic::OverrideKind {
                        span: item.span,
                        name: n,
                        inherited: old,
                        given: new,
                    });
                } else {
                    out[i] = Flat { item, own: true };
                }
            }
            (Some(i), None) => {
                let n = name.map(|n| n.name.clone()).unwrap_or_default();
                let inherited = out[i]
                    .item
                    .kind
                    .name()
                    .map(|x| x.span)
                    .unwrap_or(out[i].item.span);
                diags.push(Diagnostic::NeedsOverride {
                    span: name.map(|n| n.span).unwrap_or(item.span),
                    name: n,
                    inherited,
                });
            }
            (None, Some(os)) => {
                let n = name
                    .map(|n| n.name.clone())
                    .unwrap_or_else(|| "(unnamed)".into());
                diags.push(Diagnostic::BadOverride {
                    span: os.to(name.map(|n| n.span).unwrap_or(os)),
                    name: n,
                });
            }
            (None, None) => out.push(Flat { item, own: true }),
        }
    }
    Some(out)
}
