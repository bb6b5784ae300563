//! The default guess of the spatial formulation: a quasi-steady speed
//! profile along the centre line, and the time it takes.
//!
//! The speed a bend allows is `sqrt(lateral / |kappa|)` (capped by the top
//! speed); a forward pass limits the gain of speed by the acceleration left
//! by the friction ellipse, `accel sqrt(1 - (v^2 kappa / lateral)^2)`, and a
//! backward pass the loss by the braking deceleration likewise. On a closed
//! lap both passes go round twice, so the profile is periodic; on an open
//! piece a fixed initial speed starts the forward pass. The time is the
//! integral of `ds / v`. This is a guess, not a result: it only needs to be
//! physically sensible for the first step of a chain.

use crate::track::Track;

use super::spec::SpeedProfile;

/// Speeds and times on a regular grid in `s`.
#[derive(Clone, Debug)]
pub(crate) struct Profile {
    /// Arc lengths from the start of the horizon (m), equally spaced.
    s: Vec<f64>,
    /// Speeds (m/s).
    v: Vec<f64>,
    /// Times from the start (s).
    t: Vec<f64>,
}

impl Profile {
    /// A constant speed `v` over `length`.
    pub fn constant(length: f64, v: f64) -> Profile {
        Profile {
            s: vec![0.0, length],
            v: vec![v, v],
            t: vec![0.0, length / v],
        }
    }

    /// The quasi-steady profile over `[s0, s0 + length]` of `track` (see the
    /// module docs); `v_start` fixes the initial speed of an open piece.
    pub fn quasi_steady(
        track: &Track,
        s0: f64,
        length: f64,
        p: &SpeedProfile,
        v_start: Option<f64>,
        closed: bool,
    ) -> Profile {
        let n = ((length / 1.0).ceil() as usize).clamp(50, 200_000);
        let ds = length / n as f64;
        let s: Vec<f64> = (0..=n).map(|i| i as f64 * ds).collect();
        // The largest curvature within 2 m, so that a guess does not run
        // through a short kink faster than its neighbours allow.
        let raw: Vec<f64> = s.iter().map(|&x| track.frame(s0 + x).kappa.abs()).collect();
        let reach = (2.0 / ds).ceil() as usize;
        let kappa: Vec<f64> = (0..=n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(reach), (i + reach).min(n));
                raw[a..=b].iter().fold(0.0, |m: f64, &k| m.max(k))
            })
            .collect();
        let top = p.top_speed;
        let vmax: Vec<f64> = kappa
            .iter()
            .map(|&k| {
                if k > 0.0 {
                    (p.lateral / k).sqrt().min(top)
                } else {
                    top
                }
            })
            .collect();
        let left = |v: f64, k: f64| (1.0 - (v * v * k / p.lateral).powi(2)).max(0.0).sqrt();
        let mut v = vmax.clone();
        let rounds = if closed { 2 } else { 1 };
        let mut carry = v_start.unwrap_or(vmax[0]).min(vmax[0]);
        for _ in 0..rounds {
            v[0] = v[0].min(carry);
            for i in 0..n {
                let gain = 2.0 * ds * p.accel * left(v[i], kappa[i]);
                v[i + 1] = v[i + 1].min((v[i] * v[i] + gain).sqrt());
            }
            carry = v[n];
        }
        if let (false, Some(v0)) = (closed, v_start) {
            v[0] = v0;
        }
        let mut carry = v[n];
        for _ in 0..rounds {
            v[n] = v[n].min(carry);
            for i in (0..n).rev() {
                let loss = 2.0 * ds * p.brake * left(v[i + 1], kappa[i + 1]);
                let reachable = (v[i + 1] * v[i + 1] + loss).sqrt();
                if !(i == 0 && !closed && v_start.is_some()) {
                    v[i] = v[i].min(reachable);
                }
            }
            carry = v[0];
        }
        if closed {
            let m = v[0].min(v[n]);
            v[0] = m;
            v[n] = m;
        }
        let floor = 1.0;
        v.iter_mut().for_each(|x| *x = x.max(floor));
        let mut t = vec![0.0; n + 1];
        for i in 0..n {
            t[i + 1] = t[i] + 2.0 * ds / (v[i] + v[i + 1]);
        }
        Profile { s, v, t }
    }

    /// Speed and time at arc length `x` from the start (linear between samples).
    pub fn at(&self, x: f64) -> (f64, f64) {
        let n = self.s.len() - 1;
        let j = self.s.partition_point(|&a| a <= x).clamp(1, n);
        let (a, b) = (self.s[j - 1], self.s[j]);
        let f = if b > a {
            ((x - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (
            self.v[j - 1] + f * (self.v[j] - self.v[j - 1]),
            self.t[j - 1] + f * (self.t[j] - self.t[j - 1]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::{Piece, TrackDef};

    fn corner() -> Track {
        Track::new(TrackDef {
            start: [0.0, 0.0],
            heading: 0.0,
            pieces: vec![
                Piece::Straight { length: 100.0 },
                Piece::Arc {
                    radius: 20.0,
                    angle: std::f64::consts::FRAC_PI_2,
                },
                Piece::Straight { length: 100.0 },
            ],
            width: 10.0,
            margin: 1.0,
        })
        .expect("track")
    }

    #[test]
    fn profile_respects_the_bend_and_the_limits() {
        let tr = corner();
        let p = SpeedProfile {
            lateral: 12.0,
            accel: 5.0,
            brake: 10.0,
            top_speed: 40.0,
        };
        let len = tr.length();
        let pr = Profile::quasi_steady(&tr, 0.0, len, &p, Some(30.0), false);
        let (v0, t0) = pr.at(0.0);
        assert!((v0 - 30.0).abs() < 1e-12 && t0 == 0.0);
        // On the arc: at most sqrt(12 * 20).
        let (va, _) = pr.at(100.0 + 15.0);
        assert!(va <= (12.0f64 * 20.0).sqrt() + 1e-9, "{va}");
        // Braking into the arc from 30 m/s: v^2 = va^2 + 2 brake d.
        let (vb, _) = pr.at(100.0 - 20.0);
        assert!(vb <= (240.0 + 2.0 * 10.0 * 22.0f64).sqrt() + 1e-6, "{vb}");
        // Time is increasing and near length / mean speed.
        let (_, tend) = pr.at(len);
        assert!(tend > len / 40.0 && tend < len / (240.0f64).sqrt());
    }

    #[test]
    fn closed_profile_is_periodic() {
        let tr = corner();
        let p = SpeedProfile {
            lateral: 12.0,
            accel: 5.0,
            brake: 10.0,
            top_speed: 40.0,
        };
        let len = tr.length();
        let pr = Profile::quasi_steady(&tr, 0.0, len, &p, None, true);
        let (a, _) = pr.at(0.0);
        let (b, _) = pr.at(len);
        assert!((a - b).abs() < 1e-9, "{a} {b}");
        assert!(Profile::constant(10.0, 5.0).at(10.0).1 == 2.0);
    }
}
