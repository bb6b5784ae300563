//! Tokens of a model's metadata for the emitted code: the `ModelInfo` static
//! (built entirely from `Cow::Borrowed` literals, so it is a constant
//! expression) and the index constants (`V_U`, `P_CHASSIS_M`, `ROW_...`, `OUT_...`).
//! Used by [`crate::emit`] only; reads the runtime metadata and nothing else.

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;
use vdm_model::{ModelInfo, RowKind, VarKind};

use crate::emit::float;
use crate::namer::{Case, Namer};

fn text(s: &str) -> TokenStream {
    let lit = Literal::string(s);
    quote!(Cow::Borrowed(#lit))
}

fn usize_lit(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// The `ModelInfo { ... }` expression of `info`, for a scope that imports `Cow` and the
/// runtime's metadata types (`ModelInfo`, `VarInfo`, `VarKind`, `ParamInfo`, `RowInfo`,
/// `RowKind`, `OutputInfo`).
pub fn model_info(info: &ModelInfo) -> TokenStream {
    let vars = info.vars.iter().map(|v| {
        let kind = match v.kind {
            VarKind::Derivative { state } => {
                let s = Literal::u32_unsuffixed(state);
                quote!(VarKind::Derivative { state: #s })
            }
            VarKind::State => quote!(VarKind::State),
            VarKind::Algebraic => quote!(VarKind::Algebraic),
            VarKind::Control => quote!(VarKind::Control),
        };
        let (name, unit, desc) = (text(&v.name), text(&v.unit), text(&v.description));
        let (lo, up, nom, start) = (
            float(v.lower),
            float(v.upper),
            float(v.nominal),
            float(v.start),
        );
        quote!(VarInfo {
            name: #name, unit: #unit, kind: #kind, lower: #lo, upper: #up,
            nominal: #nom, start: #start, description: #desc,
        })
    });
    let params = info.params.iter().map(|p| {
        let (name, key, unit, desc) = (text(&p.name), text(&p.key), text(&p.unit), text(&p.description));
        let default = float(p.default);
        quote!(ParamInfo { name: #name, key: #key, unit: #unit, default: #default, description: #desc })
    });
    let rows = info.rows.iter().map(|r| {
        let kind = match r.kind {
            RowKind::Equation => quote!(RowKind::Equation),
            RowKind::Objective => quote!(RowKind::Objective),
            RowKind::Constraint { lower, upper } => {
                let (lo, up) = (float(lower), float(upper));
                quote!(RowKind::Constraint { lower: #lo, upper: #up })
            }
        };
        let (name, unit, desc) = (text(&r.name), text(&r.unit), text(&r.description));
        let nom = float(r.nominal);
        quote!(RowInfo { name: #name, unit: #unit, nominal: #nom, kind: #kind, description: #desc })
    });
    let outputs = info.outputs.iter().map(|o| {
        let (name, unit, desc) = (text(&o.name), text(&o.unit), text(&o.description));
        quote!(OutputInfo { name: #name, unit: #unit, description: #desc })
    });
    let name = text(&info.name);
    let [n_x, n_z, n_u, n_con, n_obj] =
        [info.n_x, info.n_z, info.n_u, info.n_con, info.n_obj].map(usize_lit);
    quote!(ModelInfo {
        name: #name,
        n_x: #n_x, n_z: #n_z, n_u: #n_u, n_con: #n_con, n_obj: #n_obj,
        vars: Cow::Borrowed(&[#(#vars),*]),
        params: Cow::Borrowed(&[#(#params),*]),
        rows: Cow::Borrowed(&[#(#rows),*]),
        outputs: Cow::Borrowed(&[#(#outputs),*]),
    })
}

/// `pub const V_NAME: usize = i;` for every variable, and likewise `P_`, `ROW_`, `OUT_`.
pub fn index_consts(info: &ModelInfo) -> TokenStream {
    let mut namer = Namer::new();
    for fixed in ["N_V", "N_P", "N_ROWS", "N_OUT", "N_JAC", "N_HESS"] {
        namer.reserve(fixed);
    }
    let mut out = TokenStream::new();
    let groups: [(&str, &str, Vec<&str>); 4] = [
        (
            "v",
            "variable",
            info.vars.iter().map(|v| v.name.as_ref()).collect(),
        ),
        (
            "p",
            "parameter",
            info.params.iter().map(|p| p.key.as_ref()).collect(),
        ),
        (
            "row",
            "row",
            info.rows.iter().map(|r| r.name.as_ref()).collect(),
        ),
        (
            "out",
            "output",
            info.outputs.iter().map(|o| o.name.as_ref()).collect(),
        ),
    ];
    for (prefix, what, names) in groups {
        for (i, name) in names.into_iter().enumerate() {
            let id = Ident::new(
                &namer.fresh(&format!("{prefix}_{name}"), Case::Screaming),
                Span::call_site(),
            );
            let doc = format!(" Index of the {what} `{name}`.");
            let i = usize_lit(i);
            out.extend(quote!(#[doc = #doc] pub const #id: usize = #i;));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdm_model::{OutputInfo, ParamInfo, RowInfo, VarInfo};

    fn info() -> ModelInfo {
        ModelInfo {
            name: "m".into(),
            n_x: 0,
            n_z: 0,
            n_u: 2,
            n_con: 1,
            n_obj: 0,
            vars: vec![
                VarInfo::new("a.b", VarKind::Control),
                VarInfo::new("a b", VarKind::Control),
            ]
            .into(),
            params: vec![ParamInfo::new("n_v", "n.v", -1.5)].into(),
            rows: vec![RowInfo::new(
                "r",
                RowKind::Constraint {
                    lower: f64::NEG_INFINITY,
                    upper: 0.0,
                },
            )]
            .into(),
            outputs: vec![OutputInfo {
                name: "type".into(),
                unit: "m/s".into(),
                description: "\"q\"".into(),
            }]
            .into(),
        }
    }

    #[test]
    fn metadata_is_a_valid_expression() {
        let tokens = model_info(&info());
        let e: syn::Expr = syn::parse2(tokens).expect("parses");
        let text = quote!(#e).to_string();
        assert!(text.contains("NEG_INFINITY") && text.contains("\"m/s\""));
    }

    #[test]
    fn index_constants_are_unique() {
        let tokens = index_consts(&info());
        let text = tokens.to_string();
        for name in ["V_A_B ", "V_A_B_2 ", "P_N_V ", "ROW_R ", "OUT_TYPE "] {
            assert!(
                text.contains(&format!("const {name}")),
                "{name} missing in {text}"
            );
        }
    }
}
