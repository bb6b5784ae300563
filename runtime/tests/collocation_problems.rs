//! End-to-end problems on a track and the handling of bad input: a kinematic
//! car at minimum time around corner90 (path constraint, grip circle, rate
//! penalties), a simulation on the track, and specs that do not fit the
//! model giving errors, never panics.

mod collocation_util;

use std::sync::Arc;

use collocation_util::{car, corner90, double_integrator};
use vdm_runtime::collocation::{
    solve, Condition, ControlFn, ControlInterpolation, FinalTime, HeldControl, ObjectiveTerm,
    OcpError, OcpSpec, Scheme, TrackSpec, Transcription,
};
use vdm_runtime::nlp::Settings;

fn track_spec() -> TrackSpec {
    TrackSpec {
        track: corner90(),
        x: "X".into(),
        y: "Y".into(),
        heading: Some("psi".into()),
        speed: Some("v".into()),
    }
}

fn corner_spec(scheme: Scheme, n: usize) -> OcpSpec {
    let l = corner90().length();
    let mut s = OcpSpec::new("car_corner90", n, scheme)
        .initial("s", Condition::Fixed(0.0))
        .initial("w", Condition::Fixed(-4.25))
        .initial("psi", Condition::Fixed(std::f64::consts::FRAC_PI_2))
        .initial("v", Condition::Fixed(10.0))
        .terminal("s", Condition::Fixed(l))
        .bound("acc", -10.0, 5.0)
        .bound("kap", -0.2, 0.2)
        .bound("v", 1.0, f64::INFINITY)
        .hold("gain", HeldControl::Constant(1.0))
        .minimize(ObjectiveTerm::FinalTime { weight: 1.0 })
        .minimize(ObjectiveTerm::ControlRate {
            control: "kap".into(),
            weight: 1e-3,
        })
        .minimize(ObjectiveTerm::ControlRate {
            control: "acc".into(),
            weight: 1e-4,
        });
    s.track = Some(track_spec());
    s
}

#[test]
fn car_minimum_time_on_corner90() {
    let model = car();
    let track = corner90();
    // The thesis's reference scheme, both control interpolations. (On this
    // non-smooth minimum-time problem the higher-order schemes converge only
    // from some grids and guesses; their accuracy is tested on smooth problems.)
    for ci in [
        ControlInterpolation::PiecewiseConstant,
        ControlInterpolation::PiecewiseLinear,
    ] {
        let scheme = Scheme::Midpoint;
        let spec = OcpSpec {
            controls: ci,
            ..corner_spec(scheme, 40)
        };
        let sol = solve(
            &model,
            &spec,
            &Settings::default(),
            None,
            &mut std::io::sink(),
        )
        .unwrap();
        assert_eq!(
            sol.status,
            vdm_runtime::solution::SolveStatus::Solved,
            "{ci:?}"
        );
        // Faster than 10 m/s throughout, slower than full acceleration (5 m/s^2
        // from 10 m/s: 131.4 = 10 T + 2.5 T^2 gives T = 5.52 s).
        assert!(
            sol.final_time > 5.52 && sol.final_time < track.length() / 10.0,
            "T = {}",
            sol.final_time
        );
        let (x, y) = (sol.trajectory("X").unwrap(), sol.trajectory("Y").unwrap());
        let (s, w) = (sol.trajectory("s").unwrap(), sol.trajectory("w").unwrap());
        assert!((s[40] - track.length()).abs() < 1e-6);
        assert!((w[0] + 4.25).abs() < 1e-6 && (x[0] - 4.25).abs() < 1e-6 && y[0].abs() < 1e-6);
        for k in 0..=40 {
            let f = track.frame(s[k]);
            assert!((x[k] - f.p[0] - w[k] * f.n[0]).abs() < 1e-6);
            assert!((y[k] - f.p[1] - w[k] * f.n[1]).abs() < 1e-6);
            assert!(w[k].abs() <= 4.25 + 1e-6);
        }
        // The grip circle holds at the points (and so, nearly, at the nodes).
        let (ay, acc) = (
            sol.trajectory("ay").unwrap(),
            sol.trajectory("acc").unwrap(),
        );
        assert!((0..=40).all(|k| ay[k].powi(2) + acc[k].powi(2) <= 100.0 + 1.0));
        // The car uses the track: it cuts towards the inner edge in the corner.
        assert!(w.iter().cloned().fold(f64::NEG_INFINITY, f64::max) > 3.0);
    }
}

#[test]
fn simulation_on_the_track_follows_the_held_controls() {
    // Straight ahead at constant speed: s = 10 t, w stays at -1.
    let model = car();
    let mut spec = OcpSpec::simulation("coast", 20, Scheme::HermiteSimpson, 2.0)
        .initial("X", Condition::Fixed(1.0))
        .initial("Y", Condition::Fixed(0.0))
        .initial("psi", Condition::Fixed(std::f64::consts::FRAC_PI_2))
        .initial("v", Condition::Fixed(10.0))
        .hold(
            "acc",
            HeldControl::Table {
                times: vec![0.0, 2.0],
                values: vec![0.1, 0.1],
            },
        )
        .hold("kap", HeldControl::Constant(0.0))
        .hold("gain", HeldControl::Function(ControlFn(Arc::new(|_| 10.0))));
    spec.parameters.insert("aero.cd".into(), 0.01);
    spec.guess_speed = 10.0;
    spec.track = Some(track_spec());
    let sol = solve(
        &model,
        &spec,
        &Settings::default(),
        None,
        &mut std::io::sink(),
    )
    .unwrap();
    assert_eq!(sol.status, vdm_runtime::solution::SolveStatus::Solved);
    let (s, w, v) = (
        sol.trajectory("s").unwrap(),
        sol.trajectory("w").unwrap(),
        sol.trajectory("v").unwrap(),
    );
    // dv/dt = 0.1 * 10 - 0.01 v^2 = 0 at v = 10 m/s: the speed stays.
    assert!(v.iter().all(|&v| (v - 10.0).abs() < 1e-9));
    assert!((s[20] - 20.0).abs() < 1e-8 && w.iter().all(|&w| (w + 1.0).abs() < 1e-9));
}

#[test]
fn bad_specs_are_errors() {
    let model = double_integrator();
    let base = OcpSpec::new("bad", 10, Scheme::Midpoint);
    let unknown = base.clone().initial("nope", Condition::Fixed(0.0));
    assert!(matches!(
        Transcription::new(&model, &unknown),
        Err(OcpError::UnknownVariable { .. })
    ));
    let zero = OcpSpec {
        intervals: 0,
        ..base.clone()
    };
    assert!(matches!(
        Transcription::new(&model, &zero),
        Err(OcpError::Invalid(_))
    ));
    let held_state = base.clone().hold("pos", HeldControl::Constant(1.0));
    assert!(matches!(
        Transcription::new(&model, &held_state),
        Err(OcpError::WrongKind { .. })
    ));
    let varying = base
        .clone()
        .hold("u", HeldControl::Function(ControlFn(Arc::new(|t| t))));
    assert!(matches!(
        Transcription::new(&model, &varying),
        Err(OcpError::Invalid(_))
    ));
    let rate_on_state = base.clone().minimize(ObjectiveTerm::ControlRate {
        control: "pos".into(),
        weight: 1.0,
    });
    assert!(matches!(
        Transcription::new(&model, &rate_on_state),
        Err(OcpError::WrongKind { .. })
    ));
    let row = base.clone().minimize(ObjectiveTerm::Integral {
        row: "kin".into(),
        weight: 1.0,
    });
    assert!(matches!(
        Transcription::new(&model, &row),
        Err(OcpError::WrongKind { .. })
    ));
    let t = OcpSpec {
        final_time: FinalTime::Fixed(-1.0),
        ..base.clone()
    };
    assert!(Transcription::new(&model, &t).is_err());
    let tb = OcpSpec {
        final_time: FinalTime::Bounded {
            lower: 3.0,
            upper: 2.0,
            guess: None,
        },
        ..base.clone()
    };
    assert!(Transcription::new(&model, &tb).is_err());
    let empty = base.clone().terminal(
        "pos",
        Condition::Bounded {
            lower: 2.0,
            upper: 1.0,
        },
    );
    assert!(Transcription::new(&model, &empty).is_err());
    let table = base.clone().hold(
        "u",
        HeldControl::Table {
            times: vec![1.0, 0.0],
            values: vec![0.0, 1.0],
        },
    );
    let fixed_t = OcpSpec {
        final_time: FinalTime::Fixed(1.0),
        ..table
    };
    assert!(matches!(
        Transcription::new(&model, &fixed_t),
        Err(OcpError::Invalid(_))
    ));
    let mut param = base.clone();
    param.parameters.insert("no.such".into(), 1.0);
    assert!(matches!(
        Transcription::new(&model, &param),
        Err(OcpError::UnknownParameter(_))
    ));
    let mut tr = Transcription::new(&model, &base).unwrap();
    assert!(tr.set_initial_point(vec![0.0; 3]).is_err());
    let msg = Transcription::new(&model, &unknown)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert_eq!(msg, "initial: `nope` is not a variable of the model");
}
