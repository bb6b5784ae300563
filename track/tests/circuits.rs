//! The four real circuits of `models/tracks` (TUM racetrack-database): they
//! load as closed, non-self-crossing curves of the expected lengths with
//! plausible curvature and widths.

use std::path::PathBuf;

use vdm_track::{Track, DEFAULT_SMOOTHING};

fn load(name: &str) -> Track {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models/tracks")
        .join(format!("{name}.csv"));
    let text = std::fs::read_to_string(&path).expect("the circuit file exists");
    Track::from_csv(&text, true, DEFAULT_SMOOTHING, 0.0).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn real_circuits_load() {
    for (name, km) in [
        ("Catalunya", 4.6),
        ("BrandsHatch", 3.9),
        ("Spielberg", 4.3),
        ("Monza", 5.8),
    ] {
        let t = load(name);
        let (k0, k1) = t.curvature_range();
        let (w0, w1) = t.width_range();
        println!(
            "{name}: length {:.1} m, curvature [{k0:.5}, {k1:.5}] 1/m, width [{w0:.2}, {w1:.2}] m, turning {:.4} rad, rms {:.4} m",
            t.length(),
            t.total_turning(),
            t.rms_deviation()
        );
        assert!(t.closed());
        // Evenly spaced every ~5 m: the curve keeps to the points' polyline.
        assert_eq!(t.warnings(), [], "{name}");
        assert!(
            (t.length() / 1000.0 - km).abs() < 0.1,
            "{name}: {}",
            t.length()
        );
        assert!(k0.abs() < 0.2 && k1.abs() < 0.2, "{name}: [{k0}, {k1}]");
        assert!((t.total_turning().abs() - std::f64::consts::TAU).abs() < 1e-9);
        assert!((t.rms_deviation() - DEFAULT_SMOOTHING).abs() < 1e-3 * DEFAULT_SMOOTHING);
        assert!(w0 > 5.0 && w1 < 30.0, "{name}: [{w0}, {w1}]");
        // Unit tangent, periodic frame, heading gaining one turn per lap.
        let l = t.length();
        for k in 0..400 {
            let s = l * k as f64 / 400.0;
            let f = t.frame(s);
            assert!((f.dp[0].hypot(f.dp[1]) - 1.0).abs() < 1e-12);
            let g = t.frame(s + l);
            assert!((g.p[0] - f.p[0]).abs() < 1e-9 && (g.p[1] - f.p[1]).abs() < 1e-9);
            assert!((g.psi - f.psi - t.total_turning()).abs() < 1e-9);
        }
    }
}
