//! Unit tests of the KKT system: scatter assembly with duplicate entries,
//! solve accuracy, inertia of matrices with known inertia, and the delta_w /
//! delta_c corrections.
use super::*;

fn settings() -> Settings {
    Settings::default()
}

/// Dense symmetric matrix of the (unperturbed) KKT system, for checks.
#[allow(clippy::too_many_arguments)]
fn dense(
    n: usize,
    hr: &[usize],
    hc: &[usize],
    hv: &[f64],
    d: &[f64],
    jr: &[usize],
    jc: &[usize],
    jv: &[f64],
    m: usize,
) -> Vec<Vec<f64>> {
    let dim = n + m;
    let mut a = vec![vec![0.0; dim]; dim];
    for k in 0..hr.len() {
        a[hr[k]][hc[k]] += hv[k];
        if hr[k] != hc[k] {
            a[hc[k]][hr[k]] += hv[k];
        }
    }
    for i in 0..n {
        a[i][i] += d[i];
    }
    for k in 0..jr.len() {
        a[n + jr[k]][jc[k]] += jv[k];
        a[jc[k]][n + jr[k]] += jv[k];
    }
    a
}

#[test]
fn scatter_sums_duplicates_and_solves() {
    // W = [[4, 1], [1, 3]] given with a duplicate (1,0) entry and an upper entry.
    let hr = [0, 1, 1, 0, 1];
    let hc = [0, 0, 1, 1, 1];
    let hv = [4.0, 0.25, 3.0, 0.75, 0.0];
    let jr = [0, 0];
    let jc = [0, 1];
    let jv = [1.0, 2.0];
    let d = [0.5, 0.5];
    let mut kkt = KktSystem::new(2, 1, &hr, &hc, &jr, &jc, &[], None).unwrap();
    assert_eq!(kkt.nnz(), 6);
    kkt.assemble(&hv, &d, &jv);
    kkt.factorize_corrected(&settings(), 0.1).unwrap();
    assert_eq!(kkt.delta_w, 0.0);
    assert_eq!(kkt.delta_c, 0.0);
    let a = dense(2, &hr, &hc, &hv, &d, &jr, &jc, &jv, 1);
    let rhs = [1.0, -2.0, 0.5];
    let mut x = [0.0; 3];
    assert!(kkt.solve(&rhs, &mut x, &settings()));
    for i in 0..3 {
        let ax: f64 = (0..3).map(|j| a[i][j] * x[j]).sum();
        assert!((ax - rhs[i]).abs() < 1e-12, "row {i}: {ax} vs {}", rhs[i]);
    }
}

#[test]
fn inertia_of_known_matrices() {
    // [[2, 0, 1], [0, -1, 1], [1, 1, 0]]: eigenvalue signs.
    let mut kkt = KktSystem::new(2, 1, &[0, 1], &[0, 1], &[0, 0], &[0, 1], &[], None).unwrap();
    kkt.assemble(&[2.0, -1.0], &[0.0, 0.0], &[1.0, 1.0]);
    let inertia = kkt.factorize(0.0, 0.0);
    // det = 2*(0-1) - 0 + 1*(0+1) = -1 <0; the matrix restricted to null(J) =
    // span(1,-1): 2 - 1 = 1 > 0, so inertia is (2, 1, 0).
    assert_eq!(
        inertia,
        Inertia {
            positive: 2,
            negative: 1,
            zero: 0
        }
    );
    // W = diag(-2, -1): reduced Hessian -3 < 0, inertia (1, 2, 0).
    kkt.assemble(&[-2.0, -1.0], &[0.0, 0.0], &[1.0, 1.0]);
    let inertia = kkt.factorize(0.0, 0.0);
    assert_eq!(
        inertia,
        Inertia {
            positive: 1,
            negative: 2,
            zero: 0
        }
    );
}

#[test]
fn correction_increases_delta_w_for_negative_curvature() {
    let mut kkt = KktSystem::new(2, 1, &[0, 1], &[0, 1], &[0], &[0], &[], None).unwrap();
    // W = diag(1, -5), J = [1, 0]: null space direction e2 has curvature -5.
    kkt.assemble(&[1.0, -5.0], &[0.0, 0.0], &[1.0]);
    kkt.factorize_corrected(&settings(), 0.1).unwrap();
    assert!(kkt.delta_w > 5.0, "delta_w = {}", kkt.delta_w);
    assert_eq!(
        kkt.inertia,
        Inertia {
            positive: 2,
            negative: 1,
            zero: 0
        }
    );
    assert_eq!(kkt.delta_w_last, kkt.delta_w);
}

#[test]
fn rank_deficient_jacobian_gets_delta_c() {
    // Two identical constraint rows.
    let mut kkt = KktSystem::new(
        2,
        2,
        &[0, 1],
        &[0, 1],
        &[0, 0, 1, 1],
        &[0, 1, 0, 1],
        &[],
        None,
    )
    .unwrap();
    kkt.assemble(&[1.0, 1.0], &[0.0, 0.0], &[1.0, 1.0, 1.0, 1.0]);
    // Singular: a pivot is zero, or (rounded off zero, in a 2x2 pivot) the
    // inertia has too few negative eigenvalues; either way it is rejected.
    let inertia = kkt.factorize(0.0, 0.0);
    assert!(inertia.zero > 0 || inertia.negative < 2, "{inertia:?}");
    kkt.factorize_corrected(&settings(), 1.0).unwrap();
    assert!(kkt.delta_c > 0.0);
    assert_eq!(
        kkt.inertia,
        Inertia {
            positive: 2,
            negative: 2,
            zero: 0
        }
    );
    // A consistent right-hand side is still solved accurately.
    let rhs = [1.0, 1.0, 0.5, 0.5];
    let mut x = [0.0; 4];
    assert!(kkt.solve(&rhs, &mut x, &settings()));
    assert!((x[0] + x[1] - 0.5).abs() < 1e-6, "{x:?}");
}

#[test]
fn inertia_matches_a_known_dense_case() {
    // W = Q diag(d) Q^T with a Householder Q (dense, known inertia), a
    // dense Jacobian pattern with zero values and delta_c > 0:
    // inertia = (#d > 0, #d < 0 + m, 0).
    let n = 40;
    let m = 12;
    let v: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.7).sin()).collect();
    let vv: f64 = v.iter().map(|x| x * x).sum();
    let q = |i: usize, j: usize| (if i == j { 1.0 } else { 0.0 }) - 2.0 * v[i] * v[j] / vv;
    let d: Vec<f64> = (0..n)
        .map(|i| {
            if i % 4 == 1 {
                -(1.0 + i as f64)
            } else {
                2.0 + i as f64
            }
        })
        .collect();
    let (mut hr, mut hc, mut hv) = (vec![], vec![], vec![]);
    for i in 0..n {
        for j in 0..=i {
            hr.push(i);
            hc.push(j);
            hv.push((0..n).map(|k| q(i, k) * d[k] * q(j, k)).sum());
        }
    }
    let jr: Vec<usize> = (0..m).flat_map(|r| std::iter::repeat_n(r, n)).collect();
    let jc: Vec<usize> = (0..m).flat_map(|_| 0..n).collect();
    let jv = vec![0.0; jr.len()];
    let neg = d.iter().filter(|x| **x < 0.0).count();
    let want = Inertia {
        positive: n - neg,
        negative: neg + m,
        zero: 0,
    };
    let mut kkt = KktSystem::new(n, m, &hr, &hc, &jr, &jc, &[], None).unwrap();
    kkt.assemble(&hv, &vec![0.0; n], &jv);
    assert_eq!(kkt.factorize(0.0, 1e-3), want);
    // And the correction then makes the (1,1) block positive definite.
    kkt.factorize_corrected(&settings(), 1e-2).unwrap();
    assert!(kkt.delta_w > 12.0, "delta_w = {}", kkt.delta_w);
}

#[test]
fn out_of_range_pattern_is_an_error() {
    assert_eq!(
        KktSystem::new(2, 1, &[2], &[0], &[], &[], &[], None).err(),
        Some(KktError::Pattern)
    );
    assert_eq!(
        KktSystem::new(2, 1, &[], &[], &[1], &[0], &[], None).err(),
        Some(KktError::Pattern)
    );
}

#[test]
fn larger_banded_system_inertia() {
    // Tridiagonal W with alternating signs plus a bidiagonal J.
    let n = 60;
    let m = 30;
    let mut hr = vec![];
    let mut hc = vec![];
    let mut hv = vec![];
    for i in 0..n {
        hr.push(i);
        hc.push(i);
        hv.push(if i % 3 == 0 { -6.0 } else { 4.0 });
        if i + 1 < n {
            hr.push(i + 1);
            hc.push(i);
            hv.push(0.5);
        }
    }
    let mut jr = vec![];
    let mut jc = vec![];
    let mut jv = vec![];
    for r in 0..m {
        jr.push(r);
        jc.push(2 * r);
        jv.push(1.0);
        jr.push(r);
        jc.push(2 * r + 1);
        jv.push(-1.0);
    }
    let mut kkt = KktSystem::new(n, m, &hr, &hc, &jr, &jc, &[], None).unwrap();
    kkt.assemble(&hv, &vec![0.0; n], &jv);
    // With delta_w = 10 the (1,1) block is positive definite and with a
    // small delta_c the matrix is quasi-definite: inertia (n, m, 0).
    let inertia = kkt.factorize(10.0, 1e-8);
    assert_eq!(
        inertia,
        Inertia {
            positive: n,
            negative: m,
            zero: 0
        }
    );
    // Without delta_w the alternating diagonal gives the wrong inertia, and
    // the correction finds a delta_w that fixes it.
    let inertia = kkt.factorize(0.0, 1e-8);
    assert_ne!(
        inertia,
        Inertia {
            positive: n,
            negative: m,
            zero: 0
        }
    );
    kkt.factorize_corrected(&settings(), 1e-2).unwrap();
    assert!(kkt.delta_w > 0.0);
    assert_eq!(
        kkt.inertia,
        Inertia {
            positive: n,
            negative: m,
            zero: 0
        }
    );
}

#[test]
fn zero_pivots_of_a_kkt_matrix_are_regularised_and_refined_away() {
    // [[0, 1], [1, 0]] with the variable's zero diagonal first: no pivoting
    // would divide by zero; the replaced pivot and delta_c must leave an
    // exact solve of the unperturbed system after refinement.
    let mut kkt = KktSystem::new(1, 1, &[], &[], &[0], &[0], &[], None).unwrap();
    kkt.assemble(&[], &[0.0], &[1.0]);
    let s = Settings {
        static_delta_c: 1e-6,
        pivot_tol: 1e-12,
        pivot_delta: 1e-7,
        ..settings()
    };
    kkt.factorize_corrected(&s, 0.1).unwrap();
    assert_eq!(kkt.delta_w, 0.0);
    assert_eq!(kkt.inertia.positive, 1);
    assert_eq!(kkt.inertia.negative, 1);
    let rhs = [3.0, -2.0];
    let mut x = [0.0; 2];
    assert!(kkt.solve(&rhs, &mut x, &s));
    assert!(
        (x[0] + 2.0).abs() < 1e-10 && (x[1] - 3.0).abs() < 1e-10,
        "{x:?}"
    );
}

#[test]
fn a_delta_c_floor_applies_from_the_first_factorisation() {
    // [[2, 0, 1], [0, 2, 1], [1, 1, 0]] has the right inertia without any
    // perturbation: IPOPT's rule leaves delta_c at 0, a floor sets it from the
    // first factorisation on (the no-pivot inertia read at delta_c = 0 cannot
    // be trusted on large KKT systems), and delta_w stays 0.
    let build = || {
        let mut kkt = KktSystem::new(2, 1, &[0, 1], &[0, 1], &[0, 0], &[0, 1], &[], None).unwrap();
        kkt.assemble(&[2.0, 2.0], &[0.0, 0.0], &[1.0, 1.0]);
        kkt
    };
    let mut plain = build();
    plain.factorize_corrected(&settings(), 0.1).unwrap();
    assert_eq!((plain.delta_w, plain.delta_c), (0.0, 0.0));
    let floor = Settings {
        static_delta_c: 1e-6,
        ..settings()
    };
    let mut floored = build();
    floored.factorize_corrected(&floor, 0.1).unwrap();
    assert_eq!(floored.delta_w, 0.0);
    assert!(floored.delta_c >= 1e-6, "delta_c = {}", floored.delta_c);
}

#[test]
fn delta_c_shrinks_as_one_over_a_large_delta_w() {
    // W = diag(-50, 1), one constraint on the second variable: the first
    // variable's curvature needs delta_w > 50, and with the floor 1e-6 the
    // constraint row is regularised at every trial. Above
    // `delta_c_shrink_above` = 1 the accepted factorisation's delta_c is
    // 1e-6 / delta_w (delta_w * delta_c stays 1e-6), and the refined solve
    // still solves the system without delta_c.
    let run = |above: f64| {
        let s = Settings {
            static_delta_c: 1e-6,
            delta_c_shrink_above: above,
            ..settings()
        };
        let mut kkt = KktSystem::new(2, 1, &[0, 1], &[0, 1], &[0], &[1], &[], None).unwrap();
        kkt.assemble(&[-50.0, 1.0], &[0.0, 0.0], &[1.0]);
        kkt.factorize_corrected(&s, 0.1).unwrap();
        let rhs = [1.0, 2.0, 3.0];
        let mut x = [0.0; 3];
        assert!(kkt.solve(&rhs, &mut x, &s));
        let dw = kkt.delta_w;
        let want = [1.0 / (dw - 50.0), 3.0, 2.0 - (1.0 + dw) * 3.0];
        for (a, b) in x.iter().zip(want) {
            assert!(
                (a - b).abs() < 1e-9 * b.abs().max(1.0),
                "{x:?} against {want:?}"
            );
        }
        (dw, kkt.delta_c)
    };
    let (dw, dc) = run(f64::INFINITY);
    assert!(dw > 50.0 && dc == 1e-6, "delta_w {dw}, delta_c {dc}");
    let (dw, dc) = run(1.0);
    assert!(dw > 50.0, "delta_w {dw}");
    assert!((dc * dw - 1e-6).abs() < 1e-18, "delta_w {dw}, delta_c {dc}");
}

#[test]
fn skipping_the_zero_trial_after_a_perturbed_factorisation() {
    // W = -1 with no constraint needs delta_w > 1. IPOPT's rule tries
    // delta_w = 0 first in every factorisation; with `perturb_skip_zero_above`
    // the one after a perturbed factorisation starts at delta_w_last / 3 and
    // succeeds at once, while a start below the threshold tries 0 again.
    let run = |skip: f64| {
        let s = Settings {
            perturb_skip_zero_above: skip,
            ..settings()
        };
        let mut kkt = KktSystem::new(1, 0, &[0], &[0], &[], &[], &[], None).unwrap();
        kkt.assemble(&[-1.0], &[0.0], &[]);
        kkt.factorize_corrected(&s, 0.1).unwrap();
        let first = (kkt.delta_w, kkt.n_factorizations);
        assert!(first.0 > 1.0, "delta_w = {}", first.0);
        kkt.factorize_corrected(&s, 0.1).unwrap();
        (first, kkt.delta_w, kkt.n_factorizations - first.1)
    };
    let (first, dw, trials) = run(f64::INFINITY);
    assert_eq!(
        trials, 2,
        "IPOPT's rule: delta_w = 0, then delta_w_last / 3"
    );
    assert!((dw - first.0 / 3.0).abs() <= 1e-12 * first.0, "{dw}");
    let (first, dw, trials) = run(1e-4);
    assert_eq!(trials, 1);
    assert!((dw - first.0 / 3.0).abs() <= 1e-12 * first.0, "{dw}");
    let (_, _, trials) = run(1e9);
    assert_eq!(trials, 2, "below the threshold delta_w = 0 is tried again");
}

#[test]
fn the_zero_trial_is_skipped_after_a_large_surplus_of_negative_eigenvalues() {
    // W = diag(-1, ..., -1, 1) with `neg` negative entries and no constraint:
    // every delta_w = 0 trial has a surplus of `neg` negative eigenvalues.
    // After a surplus d >= 3 the next min(d - 2, max) factorisations start
    // at delta_w_last / 3 (here enough: the first correction ends at 100);
    // then delta_w = 0 is tried again. The trials of four more calls:
    let trials = |neg: usize, max: usize| {
        let s = Settings {
            perturb_zero_skips_max: max,
            ..settings()
        };
        let n = neg + 1;
        let idx: Vec<usize> = (0..n).collect();
        let mut kkt = KktSystem::new(n, 0, &idx, &idx, &[], &[], &[], None).unwrap();
        let mut w = vec![-1.0; n];
        w[neg] = 1.0;
        kkt.assemble(&w, &vec![0.0; n], &[]);
        kkt.factorize_corrected(&s, 0.1).unwrap();
        assert!((kkt.delta_w - 100.0).abs() < 1e-9, "{}", kkt.delta_w);
        (0..4)
            .map(|_| {
                let before = kkt.n_factorizations;
                kkt.factorize_corrected(&s, 0.1).unwrap();
                kkt.n_factorizations - before
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(trials(4, 8), [1, 1, 2, 1], "two skips after a surplus of 4");
    assert_eq!(trials(4, 1), [1, 2, 1, 2], "at most one skip");
    assert_eq!(trials(4, 0), [2, 2, 2, 2], "IPOPT's rule");
    assert_eq!(trials(2, 8), [2, 2, 2, 2], "a surplus of 2 skips nothing");
}

#[test]
fn zero_diagonal_unknowns_become_2x2_pivots() {
    // A collocation-like chain: x_{k+1} - x_k - h d_k = 0 with W = 1 on the
    // x and nothing (no Hessian entry, no bound) on the slopes d. AMD puts
    // each d_k (degree 1) first; alone it would be a zero pivot. Paired
    // with its row, the factor is exact with delta_w = delta_c = 0 and the
    // inertia is (n, m, 0) (W is positive definite on J's null space).
    let k = 30;
    let (n, m, h) = (2 * k + 1, k, 0.05);
    let x = |i: usize| i;
    let d = |i: usize| k + 1 + i;
    let hr: Vec<usize> = (0..=k).map(x).collect();
    let hv = vec![1.0; k + 1];
    let (mut jr, mut jc, mut jv) = (vec![], vec![], vec![]);
    for r in 0..k {
        for (c, v) in [(x(r + 1), 1.0), (x(r), -1.0), (d(r), -h)] {
            jr.push(r);
            jc.push(c);
            jv.push(v);
        }
    }
    let mut kkt = KktSystem::new(n, m, &hr, &hr, &jr, &jc, &[], None).unwrap();
    let pairs = kkt.pattern.pair_first.iter().filter(|p| **p).count();
    assert!(pairs >= k, "{pairs} pairs");
    kkt.assemble(&hv, &vec![0.0; n], &jv);
    let want = Inertia {
        positive: n,
        negative: m,
        zero: 0,
    };
    assert_eq!(kkt.factorize(0.0, 0.0), want);
    let a = dense(n, &hr, &hr, &hv, &vec![0.0; n], &jr, &jc, &jv, m);
    let rhs: Vec<f64> = (0..n + m).map(|i| (i as f64 * 0.37).cos()).collect();
    let mut sol = rhs.clone();
    let mut p: Vec<f64> = kkt.pattern.fwd.iter().map(|&i| rhs[i]).collect();
    kkt.raw_solve(&mut p);
    for (q, &i) in kkt.pattern.fwd.iter().enumerate() {
        sol[i] = p[q];
    }
    let res = a
        .iter()
        .zip(&rhs)
        .map(|(row, b)| (row.iter().zip(&sol).map(|(v, x)| v * x).sum::<f64>() - b).abs())
        .fold(0.0, f64::max);
    assert!(res < 1e-12, "residual {res:e} of the factor's own solve");
}

/// A periodic chain of `stages` stages (two states and a control each;
/// `x[k+1] = x[k] + h (A x[k] + B u[k])`, the last states equal to the first
/// ones): the Hessian diagonal, the Jacobian and every variable's stage, with
/// the values.
#[allow(clippy::type_complexity)]
fn periodic_chain(
    stages: usize,
) -> (
    usize,
    usize,
    [Vec<usize>; 2],
    Vec<f64>,
    [Vec<usize>; 2],
    Vec<f64>,
    Vec<Option<u32>>,
) {
    // Variables: x[k] (2) for k in 0..=stages, u[k] for k in 0..stages.
    let x = |k: usize, i: usize| 3 * k + i;
    let u = |k: usize| 3 * k + 2;
    let n = 3 * stages + 2;
    let m = 2 * stages + 2;
    let mut stage = vec![None; n];
    for k in 0..=stages {
        // A node belongs to the interval it ends, as the grid's do.
        let s = Some(k.saturating_sub(1) as u32);
        stage[x(k, 0)] = s;
        stage[x(k, 1)] = s;
        if k < stages {
            stage[u(k)] = Some(k as u32);
        }
    }
    let (hr, hv): (Vec<usize>, Vec<f64>) = (0..n).map(|i| (i, 1.0 + 0.1 * (i % 7) as f64)).unzip();
    let (mut jr, mut jc, mut jv) = (vec![], vec![], vec![]);
    let h = 0.05;
    for k in 0..stages {
        let a = [[-0.3, 1.0 + 0.01 * (k % 5) as f64], [-2.0, -0.4]];
        for i in 0..2 {
            let r = 2 * k + i;
            for (j, aij) in a[i].iter().enumerate() {
                let diag = if i == j { -1.0 } else { 0.0 };
                jr.push(r);
                jc.push(x(k, j));
                jv.push(diag - h * aij);
            }
            jr.push(r);
            jc.push(x(k + 1, i));
            jv.push(1.0);
            jr.push(r);
            jc.push(u(k));
            jv.push(-h * [0.0, 1.0][i]);
        }
    }
    for i in 0..2 {
        let r = 2 * stages + i;
        jr.extend([r, r]);
        jc.extend([x(stages, i), x(0, i)]);
        jv.extend([1.0, -1.0]);
    }
    (n, m, [hr.clone(), hr], hv, [jr, jc], jv, stage)
}

#[test]
fn a_large_staged_system_splits_in_two_halves_with_the_same_solution_on_one_thread_or_two() {
    let (n, m, [hr, hc], hv, [jr, jc], jv, stage) = periodic_chain(4100);
    assert!(n + m >= super::super::kkt_pattern::SPLIT_MIN_DIM);
    let mut split = KktSystem::new(n, m, &hr, &hc, &jr, &jc, &[], Some(&stage)).unwrap();
    assert!(split.ldlt.is_split() && split.ldlt.has_long_rows());
    let mut amd = KktSystem::new(n, m, &hr, &hc, &jr, &jc, &[], None).unwrap();
    assert!(!amd.ldlt.is_split());
    let rhs: Vec<f64> = (0..n + m).map(|i| (0.37 * i as f64).sin()).collect();
    let solve = |kkt: &mut KktSystem| {
        kkt.assemble(&hv, &vec![0.0; n], &jv);
        let inertia = kkt.factorize(0.0, 0.0);
        assert_eq!(
            (inertia.positive, inertia.negative, inertia.zero),
            (n, m, 0)
        );
        let mut sol = vec![0.0; n + m];
        assert!(kkt.solve(&rhs, &mut sol, &settings()));
        sol
    };
    // Both halves on two threads (where the machine has them), then on one
    // (a pool's thread runs them in turn): the same bits.
    let two = solve(&mut split);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let one = pool.install(|| solve(&mut split));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&two), bits(&one));
    // The same solution as through AMD's order.
    let other = solve(&mut amd);
    let err = two
        .iter()
        .zip(&other)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-9 * inf_norm(&other), "{err}");
}
