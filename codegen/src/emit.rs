//! Emission of Rust source for compiled models.
//!
//! For each model, a module holding a unit type that implements
//! `<contract>::Model` (the path of the model contract, crate `vdm-model`, is
//! configurable, default `::vdm_model`; it must be absolute, e.g.
//! `::vdm_runtime::model` or `crate::rt`),
//! with the metadata and the sparsity patterns as `static`s, index constants of
//! every variable, parameter, row and output, and one function per schedule of
//! [`crate::ir::Schedules`]. Slices are turned into fixed-size arrays once at
//! entry (a wrong length returns the runtime's `EvalError` and writes nothing), so
//! the bodies index with constants and cannot panic; they allocate nothing. Each
//! node is a local `let tK = ...;`, or, for a function with more than
//! [`EmitOptions::locals_limit`] nodes, a slot of one small stack array reused as
//! in [`crate::schedule`]; a parameter-derivative function with more than
//! [`EmitOptions::part_limit`] nodes is split into several. Formulas follow
//! [`crate::ops`] exactly. The tokens are
//! built with `quote` and formatted once with `prettyplease`. This module reads
//! compiled models only.

use std::fmt;

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::dag::{Dag, ExprId, Node};
use crate::ir::CompiledIr;
use crate::meta;
use crate::namer::{identifier, Case, Namer};
use crate::ops::{BinaryOp, TernaryOp, UnaryOp};
use crate::schedule::Schedule;

/// How to emit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EmitOptions {
    /// Absolute path of the model contract (crate `vdm-model`) in the generated code.
    pub model_path: String,
    /// Functions with more nodes than this use a temporaries array instead
    /// of locals. Each `let` opens a lexical scope nested in the previous
    /// one, and rustc's debug-info pass recurses over that nesting: a
    /// function of 3,900 locals overflowed rustc's stack in a debug build
    /// (`debuginfo=2`, opt-level 0) of the thesis models, which build with
    /// this limit of 1,000. The array path costs nothing measurable in
    /// release: `vdm solve` of catalunya_st and corner90_lsd took 0.95x and
    /// 1.05x the time of the 4,000 limit (farm-bench, 7 and 9 paired runs,
    /// within the noise).
    pub locals_limit: usize,
    /// The parameter-derivative functions (evaluated once per solution, for
    /// sensitivities, rather than once per iteration) with more nodes than this
    /// are emitted as several functions of at most this many nodes each (unless
    /// one entry alone needs more), each computing a consecutive range of the
    /// entries and recomputing the nodes it shares with the others: small
    /// functions with locals compile several times faster than one function over
    /// a temporaries array. `usize::MAX` never splits.
    pub part_limit: usize,
}

impl Default for EmitOptions {
    fn default() -> Self {
        EmitOptions {
            model_path: "::vdm_model".into(),
            locals_limit: 1000,
            part_limit: 1000,
        }
    }
}

/// Why emission failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EmitError {
    /// The model path is not a Rust path.
    BadModelPath(String),
    /// The generated tokens did not parse as a Rust file (a bug of this module).
    Unparsable(String),
}

impl fmt::Display for EmitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EmitError::BadModelPath(p) => write!(f, "`{p}` is not a Rust path"),
            EmitError::Unparsable(e) => write!(f, "generated code does not parse: {e}"),
        }
    }
}

impl std::error::Error for EmitError {}

/// A float literal (parenthesised when negative; `f64::` constants when not finite).
pub(crate) fn float(x: f64) -> TokenStream {
    if x.is_nan() {
        quote!(f64::NAN)
    } else if x == f64::INFINITY {
        quote!(f64::INFINITY)
    } else if x == f64::NEG_INFINITY {
        quote!(f64::NEG_INFINITY)
    } else if x.is_sign_negative() {
        let lit = Literal::f64_suffixed(-x);
        quote!((-#lit))
    } else {
        let lit = Literal::f64_suffixed(x);
        quote!(#lit)
    }
}

fn index(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

/// How a function refers to its nodes.
struct Body<'a> {
    dag: &'a Dag,
    sched: &'a Schedule,
    flat: bool,
    /// Added to the index of every output written (a part of a split function
    /// writes its range of the entries).
    offset: usize,
}

impl Body<'_> {
    fn operand(&self, id: ExprId) -> TokenStream {
        match self.dag.get(id).copied() {
            Some(Node::Const(bits)) => float(f64::from_bits(bits)),
            Some(Node::Var(i)) => {
                let i = index(i as usize);
                quote!(v[#i])
            }
            Some(Node::Param(i)) => {
                let i = index(i as usize);
                quote!(p[#i])
            }
            Some(Node::Lambda(i)) => {
                let i = index(i as usize);
                quote!(lambda[#i])
            }
            Some(_) if self.flat => match self.sched.slot(id) {
                Some(s) => {
                    let s = index(s as usize);
                    quote!(t[#s])
                }
                None => quote!(f64::NAN),
            },
            Some(_) => {
                let t = format_ident!("t{}", id.0);
                quote!(#t)
            }
            None => quote!(f64::NAN),
        }
    }

    fn value(&self, node: Node) -> TokenStream {
        let o = |id| self.operand(id);
        let truth = |cond: TokenStream| quote!(if #cond { 1.0f64 } else { 0.0f64 });
        match node {
            Node::Const(_) | Node::Var(_) | Node::Param(_) | Node::Lambda(_) => quote!(f64::NAN),
            Node::Unary(op, a) => {
                let a = o(a);
                match op {
                    UnaryOp::Neg => quote!(-#a),
                    UnaryOp::Sin => quote!(#a.sin()),
                    UnaryOp::Cos => quote!(#a.cos()),
                    UnaryOp::Tan => quote!(#a.tan()),
                    UnaryOp::Atan => quote!(#a.atan()),
                    UnaryOp::Exp => quote!(#a.exp()),
                    UnaryOp::Log => quote!(#a.ln()),
                    UnaryOp::Sqrt => quote!(#a.sqrt()),
                    UnaryOp::Tanh => quote!(#a.tanh()),
                    UnaryOp::Abs => quote!(#a.abs()),
                    UnaryOp::Not => truth(quote!(#a == 0.0f64)),
                }
            }
            Node::PowI(a, n) => {
                let a = o(a);
                match n {
                    0 => quote!(1.0f64),
                    1 => a,
                    2 => quote!(#a * #a),
                    3 => quote!(#a * #a * #a),
                    4 => quote!({ let s = #a * #a; s * s }),
                    -1 => quote!(1.0f64 / #a),
                    _ => {
                        let n = Literal::i32_unsuffixed(n);
                        quote!(#a.powi(#n))
                    }
                }
            }
            Node::Binary(BinaryOp::Ne, a, b) if a == b => {
                let a = o(a);
                truth(quote!(#a.is_nan()))
            }
            Node::Binary(op, a, b) => {
                let (a, b) = (o(a), o(b));
                match op {
                    BinaryOp::Add => quote!(#a + #b),
                    BinaryOp::Sub => quote!(#a - #b),
                    BinaryOp::Mul => quote!(#a * #b),
                    BinaryOp::Div => quote!(#a / #b),
                    BinaryOp::Pow => quote!(#a.powf(#b)),
                    BinaryOp::Atan2 => quote!(#a.atan2(#b)),
                    BinaryOp::Min => quote!(#a.min(#b)),
                    BinaryOp::Max => quote!(#a.max(#b)),
                    BinaryOp::Lt => truth(quote!(#a < #b)),
                    BinaryOp::Le => truth(quote!(#a <= #b)),
                    BinaryOp::Gt => truth(quote!(#a > #b)),
                    BinaryOp::Ge => truth(quote!(#a >= #b)),
                    BinaryOp::Eq => truth(quote!(#a == #b)),
                    BinaryOp::Ne => truth(quote!(#a != #b)),
                    BinaryOp::And => truth(quote!(#a != 0.0f64 && #b != 0.0f64)),
                    BinaryOp::Or => truth(quote!(#a != 0.0f64 || #b != 0.0f64)),
                }
            }
            Node::Ternary(op, a, b, c) => {
                let (a, b, c) = (o(a), o(b), o(c));
                match op {
                    TernaryOp::Smin => {
                        quote!({ let d = #a - #b; (#a + #b - (d * d + #c * #c).sqrt()) * 0.5f64 })
                    }
                    TernaryOp::Smax => {
                        quote!({ let d = #a - #b; (#a + #b + (d * d + #c * #c).sqrt()) * 0.5f64 })
                    }
                    TernaryOp::If => quote!(if #a != 0.0f64 { #b } else { #c }),
                }
            }
        }
    }

    /// The statements computing the schedule, then `out_k[i] = root;` for each output group.
    fn statements(&self, outs: &[(&Ident, std::ops::Range<usize>)]) -> TokenStream {
        let mut body = TokenStream::new();
        if self.flat && self.sched.n_slots > 0 {
            let n = index(self.sched.n_slots as usize);
            body.extend(quote!(let mut t = [0.0f64; #n];));
        }
        for &id in &self.sched.order {
            let Some(node) = self.dag.get(id).copied() else {
                continue;
            };
            let value = self.value(node);
            let target = self.operand(id);
            if self.flat {
                body.extend(quote!(#target = #value;));
            } else {
                body.extend(quote!(let #target = #value;));
            }
        }
        for (name, range) in outs {
            for (i, k) in range.clone().enumerate() {
                let Some(&root) = self.sched.roots.get(k) else {
                    continue;
                };
                let r = self.operand(root);
                let i = index(self.offset + i);
                body.extend(quote!(#name[#i] = #r;));
            }
        }
        body
    }
}

/// The body of the function `name` of `sched` writing its results to `out`, and
/// the functions it calls: more than [`EmitOptions::part_limit`] nodes are split
/// ([`Schedule::split`]) into functions `name_part_k` taking `params` (the
/// body passes them `args`), kept out of line so that each is compiled alone.
fn parted(
    dag: &Dag,
    sched: &Schedule,
    name: &str,
    (params, args): (TokenStream, TokenStream),
    opts: &EmitOptions,
) -> (TokenStream, TokenStream) {
    let out = format_ident!("out");
    let body = |sched: &Schedule, offset: usize| {
        let n = sched.roots.len();
        Body {
            dag,
            sched,
            flat: sched.len() > opts.locals_limit,
            offset,
        }
        .statements(&[(&out, 0..n)])
    };
    if sched.len() <= opts.part_limit {
        return (body(sched, 0), TokenStream::new());
    }
    let (mut calls, mut parts) = (TokenStream::new(), TokenStream::new());
    for (k, range) in Schedule::split(dag, &sched.roots, opts.part_limit)
        .into_iter()
        .enumerate()
    {
        let part = Schedule::new(dag, &sched.roots[range.clone()]);
        let f = format_ident!("{name}_part_{k}");
        let doc = format!(" Entries {}..{} of `{name}`.", range.start, range.end);
        let b = body(&part, range.start);
        parts.extend(quote! {
            #[doc = #doc]
            #[inline(never)]
            fn #f(#params) { #b }
        });
        calls.extend(quote!(Self::#f(#args);));
    }
    (calls, parts)
}

/// Emits the module of one model; `module` and `type_name` must be fresh identifiers.
fn model_tokens(
    c: &CompiledIr,
    rt: &syn::Path,
    module: &Ident,
    ty: &Ident,
    opts: &EmitOptions,
) -> TokenStream {
    let info = &c.info;
    let (n_v, n_p, n_rows, n_out) = (info.n_v(), info.n_p(), info.n_rows(), info.n_out());
    let (n_jac, n_hess) = (c.jacobian.len(), c.hessian.len());
    let (n_pjac, n_mixed) = (c.param_jacobian.len(), c.mixed_hessian.len());
    let [nv, np, nr, no, nj, nh, npj, nmh] =
        [n_v, n_p, n_rows, n_out, n_jac, n_hess, n_pjac, n_mixed].map(index);
    let s = &c.schedules;
    let body = |sched: &Schedule, outs: &[(&Ident, std::ops::Range<usize>)]| {
        Body {
            dag: &c.dag,
            sched,
            flat: sched.len() > opts.locals_limit,
            offset: 0,
        }
        .statements(outs)
    };
    let (out, values, residual, jacobian) = (
        format_ident!("out"),
        format_ident!("values"),
        format_ident!("residual"),
        format_ident!("jacobian"),
    );
    let residual_body = body(&s.residual, &[(&out, 0..n_rows)]);
    let jacobian_body = body(&s.jacobian, &[(&values, 0..n_jac)]);
    let hessian_body = body(&s.hessian, &[(&values, 0..n_hess)]);
    let outputs_body = body(&s.outputs, &[(&out, 0..n_out)]);
    let (pjac_body, pjac_parts) = parted(
        &c.dag,
        &s.param_jacobian,
        "param_jacobian",
        (
            quote!(v: &[f64; #nv], p: &[f64; #np], out: &mut [f64; #npj]),
            quote!(v, p, out),
        ),
        opts,
    );
    let (mixed_body, mixed_parts) = parted(
        &c.dag,
        &s.mixed_hessian,
        "mixed_hessian",
        (
            quote!(v: &[f64; #nv], p: &[f64; #np], lambda: &[f64; #nr], out: &mut [f64; #nmh]),
            quote!(v, p, lambda, out),
        ),
        opts,
    );
    let eval_body = body(
        &s.eval,
        &[(&residual, 0..n_rows), (&jacobian, n_rows..n_rows + n_jac)],
    );
    let all_end = n_rows + n_jac + n_hess;
    let eval_all_body = body(
        &s.eval_all,
        &[
            (&residual, 0..n_rows),
            (&jacobian, n_rows..n_rows + n_jac),
            (&values, n_rows + n_jac..all_end),
        ],
    );
    let pat = |p: &[(u32, u32)]| {
        let items = p.iter().map(|&(r, c)| {
            let (r, c) = (Literal::u32_unsuffixed(r), Literal::u32_unsuffixed(c));
            quote!((#r, #c))
        });
        quote!([#(#items),*])
    };
    let jac_pat = pat(&c.jacobian_pattern());
    let hess_pat = pat(&c.hessian_pattern());
    let pjac_pat = pat(&c.param_jacobian_pattern());
    let mixed_pat = pat(&c.mixed_hessian_pattern());
    let info_tokens = meta::model_info(info);
    let index_consts = meta::index_consts(info);
    let doc = format!(" The model `{}` (generated by vdm-codegen).", info.name);
    // The lints that code of this shape meets by construction (from clippy's
    // default set, and from `pedantic` and `nursery` for a crate that enables
    // them), allowed at the module, each with its reason.
    quote! {
        #[doc = #doc]
        #[allow(unused, reason = "a model need not use every argument or import (`p` without parameters)")]
        #[allow(
            unused_parens,
            clippy::double_parens,
            reason = "negative literals are parenthesised, as in `x.powf((-0.3f64))`"
        )]
        #[allow(
            clippy::assign_op_pattern,
            reason = "registers are reused: a result often overwrites an operand, as in `t[3] = t[3] * 0.5`"
        )]
        #[allow(
            clippy::too_many_lines,
            clippy::similar_names,
            clippy::unreadable_literal,
            clippy::if_not_else,
            reason = "straight-line code over numbered registers and locals, exact literals, and conditions in one form"
        )]
        #[allow(
            clippy::trivially_copy_pass_by_ref,
            reason = "every function takes its arrays by reference, whatever their size"
        )]
        #[allow(
            clippy::imprecise_flops,
            clippy::suboptimal_flops,
            reason = "the operations are the interpreter's, in its order: `hypot` or `mul_add` would change the results"
        )]
        pub mod #module {
            use ::std::borrow::Cow;
            use #rt::{
                as_array, as_array_mut, Arg, EvalError, Model, ModelInfo, OutputInfo, ParamInfo, RowInfo,
                RowKind, VarInfo, VarKind,
            };

            #[doc = #doc]
            #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
            pub struct #ty;

            /// Metadata.
            pub static INFO: ModelInfo = #info_tokens;
            /// Jacobian sparsity, `(row, col)` sorted.
            pub static JACOBIAN_PATTERN: [(u32, u32); #nj] = #jac_pat;
            /// Hessian sparsity (lower triangle), `(row, col)` sorted.
            pub static HESSIAN_PATTERN: [(u32, u32); #nh] = #hess_pat;
            /// Parameter Jacobian sparsity, `(row, parameter)` sorted.
            pub static PARAM_JACOBIAN_PATTERN: [(u32, u32); #npj] = #pjac_pat;
            /// Mixed Hessian sparsity, `(variable, parameter)` sorted.
            pub static MIXED_HESSIAN_PATTERN: [(u32, u32); #nmh] = #mixed_pat;

            impl #ty {
                /// Length of `v`.
                pub const N_V: usize = #nv;
                /// Length of `p`.
                pub const N_P: usize = #np;
                /// Number of rows.
                pub const N_ROWS: usize = #nr;
                /// Number of outputs.
                pub const N_OUT: usize = #no;
                /// Number of Jacobian entries.
                pub const N_JAC: usize = #nj;
                /// Number of Hessian entries.
                pub const N_HESS: usize = #nh;
                /// Number of parameter Jacobian entries.
                pub const N_PJAC: usize = #npj;
                /// Number of mixed Hessian entries.
                pub const N_MIXED: usize = #nmh;
                #index_consts

                /// Rows at `(v, p)`.
                pub fn residual_fixed(v: &[f64; #nv], p: &[f64; #np], out: &mut [f64; #nr]) { #residual_body }
                /// Jacobian values at `(v, p)`.
                pub fn jacobian_fixed(v: &[f64; #nv], p: &[f64; #np], values: &mut [f64; #nj]) { #jacobian_body }
                /// Hessian values at `(v, p, lambda)`.
                pub fn hessian_fixed(v: &[f64; #nv], p: &[f64; #np], lambda: &[f64; #nr], values: &mut [f64; #nh]) { #hessian_body }
                /// Parameter Jacobian values at `(v, p)`.
                pub fn param_jacobian_fixed(v: &[f64; #nv], p: &[f64; #np], out: &mut [f64; #npj]) { #pjac_body }
                /// Mixed Hessian values at `(v, p, lambda)`.
                pub fn mixed_hessian_fixed(v: &[f64; #nv], p: &[f64; #np], lambda: &[f64; #nr], out: &mut [f64; #nmh]) { #mixed_body }
                #pjac_parts
                #mixed_parts
                /// Outputs at `(v, p)`.
                pub fn outputs_fixed(v: &[f64; #nv], p: &[f64; #np], out: &mut [f64; #no]) { #outputs_body }
                /// Rows and Jacobian values at `(v, p)`.
                pub fn eval_fixed(v: &[f64; #nv], p: &[f64; #np], residual: &mut [f64; #nr], jacobian: &mut [f64; #nj]) { #eval_body }
                /// Rows, Jacobian and Hessian values at `(v, p, lambda)`.
                pub fn eval_all_fixed(
                    v: &[f64; #nv], p: &[f64; #np], lambda: &[f64; #nr],
                    residual: &mut [f64; #nr], jacobian: &mut [f64; #nj], values: &mut [f64; #nh],
                ) { #eval_all_body }
            }

            impl Model for #ty {
                fn info(&self) -> &ModelInfo { &INFO }
                fn residual(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
                    let v = as_array::<#nv>(Arg::V, v)?;
                    let p = as_array::<#np>(Arg::P, p)?;
                    let out = as_array_mut::<#nr>(Arg::Residual, out)?;
                    Self::residual_fixed(v, p, out);
                    Ok(())
                }
                fn jacobian_pattern(&self) -> &[(u32, u32)] { &JACOBIAN_PATTERN }
                fn jacobian(&self, v: &[f64], p: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
                    let v = as_array::<#nv>(Arg::V, v)?;
                    let p = as_array::<#np>(Arg::P, p)?;
                    let values = as_array_mut::<#nj>(Arg::Jacobian, values)?;
                    Self::jacobian_fixed(v, p, values);
                    Ok(())
                }
                fn hessian_pattern(&self) -> &[(u32, u32)] { &HESSIAN_PATTERN }
                fn hessian(&self, v: &[f64], p: &[f64], lambda: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
                    let v = as_array::<#nv>(Arg::V, v)?;
                    let p = as_array::<#np>(Arg::P, p)?;
                    let lambda = as_array::<#nr>(Arg::Lambda, lambda)?;
                    let values = as_array_mut::<#nh>(Arg::Hessian, values)?;
                    Self::hessian_fixed(v, p, lambda, values);
                    Ok(())
                }
                fn param_jacobian_pattern(&self) -> &[(u32, u32)] { &PARAM_JACOBIAN_PATTERN }
                fn param_jacobian(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
                    let v = as_array::<#nv>(Arg::V, v)?;
                    let p = as_array::<#np>(Arg::P, p)?;
                    let out = as_array_mut::<#npj>(Arg::ParamJacobian, out)?;
                    Self::param_jacobian_fixed(v, p, out);
                    Ok(())
                }
                fn mixed_hessian_pattern(&self) -> &[(u32, u32)] { &MIXED_HESSIAN_PATTERN }
                fn mixed_hessian(&self, v: &[f64], p: &[f64], lambda: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
                    let v = as_array::<#nv>(Arg::V, v)?;
                    let p = as_array::<#np>(Arg::P, p)?;
                    let lambda = as_array::<#nr>(Arg::Lambda, lambda)?;
                    let out = as_array_mut::<#nmh>(Arg::MixedHessian, out)?;
                    Self::mixed_hessian_fixed(v, p, lambda, out);
                    Ok(())
                }
                fn outputs(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
                    let v = as_array::<#nv>(Arg::V, v)?;
                    let p = as_array::<#np>(Arg::P, p)?;
                    let out = as_array_mut::<#no>(Arg::Outputs, out)?;
                    Self::outputs_fixed(v, p, out);
                    Ok(())
                }
                fn evaluate(
                    &self, v: &[f64], p: &[f64], residual: &mut [f64], jacobian: &mut [f64],
                    hessian: Option<(&[f64], &mut [f64])>,
                ) -> Result<(), EvalError> {
                    let v = as_array::<#nv>(Arg::V, v)?;
                    let p = as_array::<#np>(Arg::P, p)?;
                    let residual = as_array_mut::<#nr>(Arg::Residual, residual)?;
                    let jacobian = as_array_mut::<#nj>(Arg::Jacobian, jacobian)?;
                    match hessian {
                        None => Self::eval_fixed(v, p, residual, jacobian),
                        Some((lambda, values)) => {
                            let lambda = as_array::<#nr>(Arg::Lambda, lambda)?;
                            let values = as_array_mut::<#nh>(Arg::Hessian, values)?;
                            Self::eval_all_fixed(v, p, lambda, residual, jacobian, values);
                        }
                    }
                    Ok(())
                }
            }
        }
        #[allow(unused_imports)]
        pub use #module::#ty;
    }
}

/// The module and type names that [`emit_tokens`] gives to each of `models`
/// (from the models' names, made unique in order), to refer to a model as
/// `module::Type` beside the emitted source.
pub fn item_names(models: &[&CompiledIr]) -> Vec<(String, String)> {
    let mut modules = Namer::new();
    for reserved in RESERVED_MODULES {
        modules.reserve(reserved);
    }
    let mut types = Namer::new();
    models
        .iter()
        .map(|c| {
            (
                modules.fresh(&c.info.name, Case::Snake),
                types.fresh(&type_name(&c.info.name), Case::Camel),
            )
        })
        .collect()
}

/// The tokens of several models in one file (names from [`item_names`]).
pub fn emit_tokens(models: &[&CompiledIr], opts: &EmitOptions) -> Result<TokenStream, EmitError> {
    let rt: syn::Path = syn::parse_str(&opts.model_path)
        .map_err(|_| EmitError::BadModelPath(opts.model_path.clone()))?;
    let mut out = TokenStream::new();
    for (c, (module, ty)) in models.iter().zip(item_names(models)) {
        let module = Ident::new(&module, Span::call_site());
        let ty = Ident::new(&ty, Span::call_site());
        out.extend(model_tokens(c, &rt, &module, &ty, opts));
    }
    Ok(out)
}

/// Formatted Rust source of several models, to `include!` in a crate that depends on the runtime.
pub fn emit_models(models: &[&CompiledIr], opts: &EmitOptions) -> Result<String, EmitError> {
    let tokens = emit_tokens(models, opts)?;
    let file: syn::File = syn::parse2(tokens).map_err(|e| EmitError::Unparsable(e.to_string()))?;
    Ok(format!(
        "// @generated by vdm-codegen: do not edit.\n\n{}",
        prettyplease::unparse(&file)
    ))
}

/// Formatted Rust source of one model.
pub fn emit(model: &CompiledIr, opts: &EmitOptions) -> Result<String, EmitError> {
    emit_models(&[model], opts)
}

/// Names a generated model module may not take: they would shadow crates at the include site.
const RESERVED_MODULES: &[&str] = &["std", "core", "alloc", "vdm_model"];

/// Names a generated model type may not take: the names its module imports or uses unqualified.
const RESERVED_TYPES: &[&str] = &[
    "Model",
    "ModelInfo",
    "VarInfo",
    "VarKind",
    "ParamInfo",
    "RowInfo",
    "RowKind",
    "OutputInfo",
    "Arg",
    "EvalError",
    "Cow",
    "Option",
    "Some",
    "None",
    "Result",
    "Ok",
    "Err",
    "Clone",
    "Copy",
    "Debug",
    "Default",
    "PartialEq",
    "Eq",
    "INFO",
    "JACOBIAN_PATTERN",
    "HESSIAN_PATTERN",
    "PARAM_JACOBIAN_PATTERN",
    "MIXED_HESSIAN_PATTERN",
];

/// The name of the type that [`emit`] gives to a model called `name` (when the
/// models of one file have distinct names): its CamelCase form, with `Model`
/// appended if that would clash with a name the generated module uses (`Model`, `Option`, ...).
pub fn type_name(name: &str) -> String {
    let id = identifier(name, Case::Camel);
    if RESERVED_TYPES.contains(&id.as_str()) {
        id + "Model"
    } else {
        id
    }
}
