//! Structural analysis of a model's DAE: every state differentiated, as many
//! equations as unknowns (der of states and algebraic unknowns), and a
//! maximum bipartite matching of equations to the unknowns they contain, as
//! Modelica tools do, to name the unknowns no equation determines and the
//! equations that are redundant.

use super::model::refs_of;
use crate::checked::{CExpr, Model, Ref};
use crate::diagnostic::Diagnostic;

/// The unknowns (0..nx: der of states, nx..: algebraics) an expression reaches.
fn unknowns(e: &CExpr, let_unknowns: &[Vec<usize>], nx: usize, out: &mut Vec<usize>) {
    for r in refs_of(e) {
        match r {
            Ref::Der(i) => out.push(i),
            Ref::Algebraic(j) => out.push(nx + j),
            Ref::Let(k) => out.extend(let_unknowns.get(k).map(|v| v.as_slice()).unwrap_or(&[])),
            _ => {}
        }
    }
}

/// Augmenting-path search (Kuhn's algorithm) from one equation, with an
/// explicit stack: a path may run through every equation of a large model.
fn augment(eq: usize, inc: &[Vec<usize>], seen: &mut [bool], owner: &mut [Option<usize>]) -> bool {
    // The equations on the path, each with the next unknown to try, and the
    // unknown through which each equation but the first was reached.
    let mut stack: Vec<(usize, usize)> = vec![(eq, 0)];
    let mut via: Vec<usize> = Vec::new();
    while let Some(&mut (e, ref mut k)) = stack.last_mut() {
        let Some(&u) = inc[e].get(*k) else {
            stack.pop();
            via.pop();
            continue;
        };
        *k += 1;
        if seen[u] {
            continue;
        }
        seen[u] = true;
        match owner[u] {
            Some(other) => {
                via.push(u);
                stack.push((other, 0));
            }
            None => {
                owner[u] = Some(e);
                for (level, &w) in via.iter().enumerate() {
                    owner[w] = Some(stack[level].0);
                }
                return true;
            }
        }
    }
    false
}

/// Checks der() use, counts and the matching; records which unknown each equation solves.
pub(crate) fn analyse(m: &mut Model, diags: &mut Vec<Diagnostic>) {
    let nx = m.states.len();
    let nz = m.algebraics.len();
    // Lets are in dependency order, so one forward sweep gives their unknowns.
    let mut let_unknowns: Vec<Vec<usize>> = Vec::with_capacity(m.lets.len());
    for l in &m.lets {
        let mut v = Vec::new();
        unknowns(&l.value, &let_unknowns, nx, &mut v);
        v.sort_unstable();
        v.dedup();
        let_unknowns.push(v);
    }
    let inc: Vec<Vec<usize>> = m
        .equations
        .iter()
        .map(|e| {
            let mut v = Vec::new();
            unknowns(&e.lhs, &let_unknowns, nx, &mut v);
            unknowns(&e.rhs, &let_unknowns, nx, &mut v);
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();

    let mut differentiated = vec![false; nx];
    for v in &inc {
        for &u in v {
            if u < nx {
                differentiated[u] = true;
            }
        }
    }
    for (i, s) in m.states.iter().enumerate() {
        if !differentiated[i] {
            diags.push(Diagnostic::StateWithoutDer {
                span: s.span,
                name: s.name.clone(),
            });
        }
    }

    let n_unknowns = nx + nz;
    if m.equations.len() != n_unknowns {
        diags.push(Diagnostic::EquationCount {
            span: m.span,
            model: m.name.clone(),
            equations: m.equations.len(),
            states: nx,
            algebraics: nz,
        });
    }

    let mut owner: Vec<Option<usize>> = vec![None; n_unknowns];
    let mut matched = vec![false; m.equations.len()];
    for (eq, is_matched) in matched.iter_mut().enumerate() {
        let mut seen = vec![false; n_unknowns];
        *is_matched = augment(eq, &inc, &mut seen, &mut owner);
    }
    for (u, o) in owner.iter().enumerate() {
        match o {
            Some(eq) => {
                m.equations[*eq].solves = if u < nx {
                    Ref::Der(u)
                } else {
                    Ref::Algebraic(u - nx)
                };
            }
            None => {
                // A state never differentiated is already reported.
                if u < nx && !differentiated[u] {
                    continue;
                }
                let (name, span) = if u < nx {
                    (format!("der({})", m.states[u].name), m.states[u].span)
                } else {
                    (m.algebraics[u - nx].name.clone(), m.algebraics[u - nx].span)
                };
                diags.push(Diagnostic::Undetermined {
                    span,
                    name,
                    model: m.name.clone(),
                });
            }
        }
    }
    for (eq, ok) in matched.iter().enumerate() {
        if !ok {
            diags.push(Diagnostic::Redundant {
                span: m.equations[eq].span,
                model: m.name.clone(),
            });
        }
    }
}
