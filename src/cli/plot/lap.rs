//! The figures of a lap (a result of the spatial formulation), what a race
//! engineer looks at first:
//!
//! | figure | what |
//! |---|---|
//! | `map_speed` | the circuit (centre line, both edges at their half widths at each `s`, the start line, distance marks) with the driven line `X`, `Y` coloured by the speed `u` |
//! | `map_pedals` | the same map coloured by the pedals: throttle `a` green, brake `b` red (the colour of `a - b`) |
//! | `speed` | `u` against `s` |
//! | `gg` | the g-g diagram: longitudinal `ax = du/dt - v r` against lateral `ay` (`ay_out`, else `dv/dt + u r`), with `du/dt = u' sdot` on the `s` grid, at the collocation points of a midpoint result (where the model holds; its nodes ring), else at the nodes; dots coloured by speed, circles every g |
//! | `offset` | the lateral offset `w` (left positive) against `s` between the track's edges and the limits the margin leaves (`offset_bounds(s)`) |
//! | `delta_time` | with two laps: `t_B(s) - t_A(s)` against `s` under the two speed traces |
//!
//! With two laps the maps have one panel per lap and the g-g dots take the
//! laps' colours. The edges need the track: the solution's `track` key, or
//! `--file` (the `.vdm` of the problem); without it the maps draw the centre
//! line the solution holds (`track_x`, `track_y`) and `offset` has no edges.

use super::data::Run;
use super::delta;
use super::figures::{
    title_tag, track_curves, ColorBar, Ctx, Curve, Dash, Figure, Note, Painted, Panel, Pen, Scale,
    BLACK, GREY, RUN_COLORS,
};

/// The figure's subtitle where line styles do not tell the runs apart.
fn plain(cx: &Ctx) -> String {
    match cx.runs {
        [a, b] => format!("{} vs {}", title_tag(a), title_tag(b)),
        _ => cx.subtitle.clone(),
    }
}

/// Standard gravity (m/s²), the unit of the g-g circles.
const G: f64 = 9.81;

/// The column `name` of `r`, its values.
fn col<'r>(r: &'r Run, name: &str) -> Option<&'r [f64]> {
    r.get(name).map(|c| c.values.as_slice())
}

/// The accelerations `(ax, ay)` of the centre of gravity in the car's frame
/// (m/s²) and the speed `u` at `n` places, from the states there
/// (`state`: `u`, and `v`, `r` or 0) and the other quantities (`other`:
/// `der(u)`, `sdot` on an `s` grid, `ay_out` or else `der(v)`), with
/// `d/dt = der() sdot` on an `s` grid.
fn accelerations_from<'a>(
    n: usize,
    spatial: bool,
    state: impl Fn(&str) -> Option<Vec<f64>>,
    other: impl Fn(&str) -> Option<&'a [f64]>,
) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let u = state("u")?;
    let v = state("v").unwrap_or_else(|| vec![0.0; n]);
    let yaw = state("r").unwrap_or_else(|| vec![0.0; n]);
    let rate = |name: &str| -> Option<Vec<f64>> {
        let d = other(&format!("der({name})"))?;
        if spatial {
            let sdot = other("sdot")?;
            Some(d.iter().zip(sdot).map(|(a, b)| a * b).collect())
        } else {
            Some(d.to_vec())
        }
    };
    let du = rate("u")?;
    let ax = (0..n).map(|k| du[k] - v[k] * yaw[k]).collect();
    let ay = match other("ay_out").or_else(|| other("ay")) {
        Some(a) => a.to_vec(),
        None => {
            let dv = rate("v")?;
            (0..n).map(|k| dv[k] + u[k] * yaw[k]).collect()
        }
    };
    Some((ax, ay, u))
}

/// The accelerations `(ax, ay)` and the speed `u` at the collocation points
/// of a midpoint result, where its model's equations hold: the states there
/// are the means of each interval's two nodes (exact for the scheme), the
/// derivatives, algebraic unknowns and outputs the file's `points`. The
/// nodes of a midpoint solution carry a stiff mode undamped (yaw rate and
/// lateral speed alternating from node to node at turn-in), which the
/// points do not see: a g-g dot per node there reads 3 g where the car
/// makes 2.
fn accelerations_at_points(r: &Run) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let nodes = r.len();
    if !r.midpoint || nodes < 2 {
        return None;
    }
    let n = nodes - 1;
    let mean = |name: &str| {
        let x = col(r, name)?;
        Some(x.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect())
    };
    let at_points = |name: &str| {
        r.points
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
            .filter(|v| v.len() == n)
    };
    accelerations_from(n, r.spatial, mean, at_points)
}

/// The accelerations `(ax, ay)` of the centre of gravity in the car's frame
/// (m/s²) over the grid, when the run has what they need.
pub fn accelerations(r: &Run) -> Option<(Vec<f64>, Vec<f64>)> {
    let state = |name: &str| col(r, name).map(<[f64]>::to_vec);
    let (ax, ay, _) = accelerations_from(r.len(), r.spatial, state, |name| col(r, name))?;
    Some((ax, ay))
}

/// `(lo, hi)` of the finite values of the runs' column `name`.
fn span(runs: &[Run], name: &str) -> Option<(f64, f64)> {
    let mut out: Option<(f64, f64)> = None;
    for r in runs {
        for &v in col(r, name).unwrap_or(&[]) {
            if v.is_finite() {
                out = Some(out.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))));
            }
        }
    }
    out
}

/// The spacing of the distance marks: the first of 50, 100, 200, 500 m, ...
/// that gives at most 12 marks on `length` metres.
fn mark_step(length: f64) -> f64 {
    let mut p = 1.0;
    loop {
        for m in [50.0, 100.0, 200.0, 500.0] {
            if length / (m * p) <= 12.0 {
                return m * p;
            }
        }
        p *= 10.0;
    }
}

/// The start line, a mark across the track at each multiple of the mark
/// spacing, and its distance written outside the circuit (away from the
/// centroid of the centre line).
fn marks(t: &vdm_runtime::track::Track, s0: f64, s1: f64) -> (Vec<Curve>, Vec<Note>) {
    let len = t.length();
    let n = 400;
    let (mut cx, mut cy, mut ext) = (0.0, 0.0, (f64::INFINITY, f64::NEG_INFINITY));
    for k in 0..n {
        let p = t.position(len * k as f64 / n as f64);
        cx += p[0] / n as f64;
        cy += p[1] / n as f64;
        ext = (ext.0.min(p[0].min(p[1])), ext.1.max(p[0].max(p[1])));
    }
    let gap = 0.03 * (ext.1 - ext.0).max(1.0);
    let across = |s: f64, out: f64| {
        let f = t.frame(s);
        let (hl, hr) = t.half_widths(s);
        vec![
            (f.p[0] - (hr + out) * f.n[0], f.p[1] - (hr + out) * f.n[1]),
            (f.p[0] + (hl + out) * f.n[0], f.p[1] + (hl + out) * f.n[1]),
        ]
    };
    let mut curves = vec![Curve {
        points: across(s0, 0.4 * gap),
        pen: Pen {
            color: BLACK,
            width: 4,
            dash: Dash::Solid,
        },
        label: Some(format!("start, s = {s0:.0} m")),
    }];
    let mut notes = Vec::new();
    let step = mark_step(s1 - s0);
    let mut k = (s0 / step).floor() as i64 + 1;
    let mut first = true;
    while (k as f64) * step < s1 - 0.25 * step {
        let s = k as f64 * step;
        k += 1;
        let f = t.frame(s);
        let (hl, hr) = t.half_widths(s);
        let outward = f.n[0] * (f.p[0] - cx) + f.n[1] * (f.p[1] - cy) >= 0.0;
        let (sign, half) = if outward { (1.0, hl) } else { (-1.0, hr) };
        let d = sign * (half + gap);
        notes.push(Note {
            at: (f.p[0] + d * f.n[0], f.p[1] + d * f.n[1]),
            text: format!("{s:.0}"),
        });
        curves.push(Curve {
            points: across(s, 0.15 * gap),
            pen: Pen {
                color: GREY,
                width: 2,
                dash: Dash::Solid,
            },
            label: first.then(|| format!("every {step:.0} m of s")),
        });
        first = false;
    }
    (curves, notes)
}

/// The driven line of `r` as coloured pieces: each half of the piece
/// between two nodes takes the colour of `value` at its node (so a short
/// braking at one node of a coarse grid keeps its colour).
fn painted_line(r: &Run, value: &[f64], scale: Scale, range: (f64, f64)) -> Option<Painted> {
    let (x, y) = (col(r, &r.position.0)?, col(r, &r.position.1)?);
    let n = x.len().min(y.len()).min(value.len());
    let mut points = Vec::with_capacity(2 * n);
    let mut colors = Vec::with_capacity(2 * n);
    for k in 0..n {
        points.push((x[k], y[k]));
        if k + 1 < n {
            points.push((0.5 * (x[k] + x[k + 1]), 0.5 * (y[k] + y[k + 1])));
            colors.push(scale.color(value[k], range));
            colors.push(scale.color(value[k + 1], range));
        }
    }
    Some(Painted {
        points,
        colors,
        width: 4,
        dots: false,
    })
}

/// One map panel per run, the driven line coloured by `value(run)` on `scale`.
fn map(
    cx: &Ctx,
    name: &'static str,
    title: &str,
    bar: (&str, Scale, (f64, f64)),
    value: &dyn Fn(&Run) -> Option<Vec<f64>>,
    notes: &mut Vec<String>,
) -> Option<Figure> {
    let mut panels = Vec::new();
    let mut edges_missing = false;
    for r in cx.runs {
        let Some(v) = value(r) else { continue };
        let Some(line) = painted_line(r, &v, bar.1, bar.2) else {
            continue;
        };
        let mut curves = Vec::new();
        let mut texts = Vec::new();
        if let Some(t) = &r.track {
            curves.extend(track_curves(t, 1));
            let s = col(r, "s").unwrap_or(&[]);
            let (s0, s1) = (
                s.first().copied().unwrap_or(0.0),
                s.last().copied().unwrap_or(t.length()),
            );
            let (c, n) = marks(t, s0, s1);
            curves.extend(c);
            texts = n;
        } else {
            edges_missing = true;
            if let (Some(x), Some(y)) = (col(r, "track_x"), col(r, "track_y")) {
                curves.push(Curve {
                    points: x.iter().copied().zip(y.iter().copied()).collect(),
                    pen: Pen {
                        color: GREY,
                        width: 1,
                        dash: Dash::Dotted,
                    },
                    label: Some("centre line".into()),
                });
            }
        }
        panels.push(Some(Panel {
            title: (cx.runs.len() > 1).then(|| title_tag(r)),
            equal_aspect: true,
            painted: vec![line],
            colorbar: Some(ColorBar {
                label: bar.0.to_string(),
                range: bar.2,
                scale: bar.1,
            }),
            notes: texts,
            ..Panel::new("X [m]", "Y [m]", curves)
        }));
    }
    if panels.is_empty() {
        notes.push(format!(
            "skipped {name}: needs the position `X`, `Y` and {} in the solution",
            bar.0
        ));
        return None;
    }
    if edges_missing {
        notes.push(format!(
            "{name}: drawn without the track edges: the solution has no `track` key; \
             pass --file FILE.vdm (the file of its problem)"
        ));
    }
    let cols = panels.len();
    Some(Figure {
        name,
        title: format!("{title} — {}", plain(cx)),
        grid: (1, cols),
        size: (1500 * cols as u32, 1300),
        panels,
    })
}

/// A panel of the column `name` of each run against `s`, in the runs' colours.
fn per_run(cx: &Ctx, what: &str, name: &str) -> Option<Panel> {
    let mut curves = Vec::new();
    let mut unit = None;
    for (i, r) in cx.runs.iter().enumerate() {
        if let Some(c) = r.get(name) {
            unit.get_or_insert_with(|| c.unit.clone());
            let label = (cx.runs.len() > 1).then(|| r.tag.clone());
            curves.push(cx.curve(i, &c.values, RUN_COLORS[i % 2], label));
        }
    }
    let unit = super::figures::unit_text(&unit?);
    Some(Panel::new(cx.x_label, format!("{what} [{unit}]"), curves))
}

/// The track's edges and the offset limits against `s` on `[s0, s1]`.
fn edges_against_s(t: &vdm_runtime::track::Track, s0: f64, s1: f64) -> Vec<Curve> {
    let n = (((s1 - s0) / 2.0).ceil() as usize).clamp(200, 5000);
    let at = |k: usize| s0 + (s1 - s0) * k as f64 / n as f64;
    let (mut left, mut right, mut lo, mut hi) = (vec![], vec![], vec![], vec![]);
    for k in 0..=n {
        let s = at(k);
        let (hl, hr) = t.half_widths(s);
        let (a, b) = t.offset_bounds(s);
        left.push((s, hl));
        right.push((s, -hr));
        lo.push((s, a));
        hi.push((s, b));
    }
    let edge = Pen {
        color: BLACK,
        width: 2,
        dash: Dash::Solid,
    };
    let limit = Pen {
        color: GREY,
        width: 1,
        dash: Dash::Dashed,
    };
    let mut out = vec![
        Curve {
            points: left,
            pen: edge,
            label: Some("track edges".into()),
        },
        Curve {
            points: right,
            pen: edge,
            label: None,
        },
    ];
    if t.def().margin > 0.0 {
        out.push(Curve {
            points: hi,
            pen: limit,
            label: Some(format!("edges - margin ({} m)", t.def().margin)),
        });
        out.push(Curve {
            points: lo,
            pen: limit,
            label: None,
        });
    }
    out
}

fn offset(cx: &Ctx, notes: &mut Vec<String>) -> Option<Figure> {
    let mut panel = per_run(cx, "lateral offset w", "w")?;
    panel.y_label = "lateral offset w [m] (left +)".into();
    let (s0, s1) = span(cx.runs, "s")?;
    match cx.runs.iter().find_map(|r| r.track.as_ref()) {
        Some(t) => {
            let mut curves = edges_against_s(t, s0, s1);
            curves.append(&mut panel.curves);
            panel.curves = curves;
        }
        None => notes.push(
            "offset: drawn without the track edges: the solution has no `track` key; \
             pass --file FILE.vdm (the file of its problem)"
                .into(),
        ),
    }
    panel.curves.push(Curve {
        points: vec![(s0, 0.0), (s1, 0.0)],
        pen: Pen {
            color: GREY,
            width: 1,
            dash: Dash::Dotted,
        },
        label: Some("centre line".into()),
    });
    cx.stacked(
        "offset",
        "Lateral offset from the centre line",
        vec![Some(panel)],
    )
}

fn gg(cx: &Ctx, notes: &mut Vec<String>) -> Option<Figure> {
    // At the collocation points of a midpoint result, else at the nodes;
    // each run's dots coloured by its speed there.
    let acc: Vec<_> = cx
        .runs
        .iter()
        .map(|r| {
            accelerations_at_points(r).map(|a| (a, true)).or_else(|| {
                let (ax, ay) = accelerations(r)?;
                Some(((ax, ay, col(r, "u").unwrap_or(&[]).to_vec()), false))
            })
        })
        .collect();
    if acc.iter().all(Option::is_none) {
        notes.push(
            "skipped gg: needs `u`, `der(u)` (and `sdot` on an s grid) and `ay_out` or `der(v)`"
                .into(),
        );
        return None;
    }
    let speed = span(cx.runs, "u").unwrap_or((0.0, 1.0));
    let per = if acc.iter().flatten().all(|(_, at_points)| *at_points) {
        "collocation point"
    } else if acc.iter().flatten().any(|(_, at_points)| *at_points) {
        "collocation point or node"
    } else {
        "node"
    };
    let one = cx.runs.len() == 1;
    let mut painted = Vec::new();
    let mut keys = Vec::new();
    let mut peak = 0.0f64;
    for (i, (r, a)) in cx.runs.iter().zip(&acc).enumerate() {
        let Some(((ax, ay, u), _)) = a else { continue };
        let points: Vec<(f64, f64)> = ay.iter().copied().zip(ax.iter().copied()).collect();
        peak = points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .fold(peak, |m, p| m.max(p.0.abs()).max(p.1.abs()));
        let colors = if one {
            u.iter().map(|&v| Scale::Turbo.color(v, speed)).collect()
        } else {
            vec![RUN_COLORS[i % 2]; points.len()]
        };
        if !one {
            keys.push((
                r.tag.clone(),
                Pen {
                    color: RUN_COLORS[i % 2],
                    width: 4,
                    dash: Dash::Solid,
                },
            ));
        }
        painted.push(Painted {
            points,
            colors,
            width: 3,
            dots: true,
        });
    }
    let mut curves = Vec::new();
    let mut texts = Vec::new();
    let rings = (peak / G).ceil().clamp(1.0, 6.0) as usize;
    for k in 1..=rings {
        let rad = k as f64 * G;
        curves.push(Curve {
            points: (0..=180)
                .map(|j| {
                    let t = (2.0 * j as f64).to_radians();
                    (rad * t.cos(), rad * t.sin())
                })
                .collect(),
            pen: Pen {
                color: GREY,
                width: 1,
                dash: Dash::Dotted,
            },
            label: None,
        });
        let d = rad * std::f64::consts::FRAC_1_SQRT_2;
        texts.push(Note {
            at: (d, d),
            text: format!("{k} g"),
        });
    }
    let panel = Panel {
        equal_aspect: true,
        keys,
        painted,
        colorbar: one.then(|| ColorBar {
            label: "speed u [m/s]".into(),
            range: speed,
            scale: Scale::Turbo,
        }),
        notes: texts,
        ..Panel::new(
            "lateral acceleration ay [m/s²] (left +)",
            "longitudinal acceleration ax [m/s²]",
            curves,
        )
    };
    Some(Figure {
        name: "gg",
        title: format!("g-g diagram (one dot per {per}) — {}", plain(cx)),
        grid: (1, 1),
        size: (1300, 1100),
        panels: vec![Some(panel)],
    })
}

/// The time difference of the two runs along `s` (B's time on A's grid)
/// under their speed traces; an error when it cannot be formed.
pub fn delta_figure(cx: &Ctx) -> Result<Figure, String> {
    let [a, b] = cx.runs else {
        return Err("the time difference needs two solutions".into());
    };
    let need = |r: &Run, n: &str| {
        col(r, n)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| format!("{} has no trajectory `{n}`", r.tag))
    };
    let d = delta::delta(
        &need(a, "s")?,
        &need(a, "time")?,
        &need(b, "s")?,
        &need(b, "time")?,
    )?;
    let mut panels = vec![per_run(cx, "speed u", "u")];
    let (s0, s1) = d.stretch();
    let trace = Curve {
        points: d.s.iter().copied().zip(d.delta.iter().copied()).collect(),
        pen: Pen {
            color: BLACK,
            width: 2,
            dash: Dash::Solid,
        },
        label: Some(format!(
            "t_B(s) - t_A(s): {} (B) - {} (A); rising: A gains",
            b.tag, a.tag
        )),
    };
    let zero = Curve {
        points: vec![(s0, 0.0), (s1, 0.0)],
        pen: Pen {
            color: GREY,
            width: 1,
            dash: Dash::Dotted,
        },
        label: None,
    };
    panels.push(Some(Panel::new(
        cx.x_label,
        "time difference t_B - t_A [s]",
        vec![zero, trace],
    )));
    cx.stacked("delta_time", "Time difference along the track", panels)
        .ok_or_else(|| "nothing to draw".into())
}

/// The figures of laps, in order: maps, speed, g-g, offset, time difference.
pub fn figures(cx: &Ctx, notes: &mut Vec<String>) -> Vec<Figure> {
    let mut out = Vec::new();
    if let Some(range) = span(cx.runs, "u") {
        out.extend(map(
            cx,
            "map_speed",
            "Driven line coloured by speed",
            ("speed u [m/s]", Scale::Turbo, range),
            &|r| col(r, "u").map(<[f64]>::to_vec),
            notes,
        ));
    } else {
        notes.push("skipped map_speed: no speed `u` in the solution".into());
    }
    out.extend(map(
        cx,
        "map_pedals",
        "Driven line coloured by pedal (throttle green, brake red)",
        (
            "brake b (red) | throttle a (green) [-]",
            Scale::Pedal,
            (-1.0, 1.0),
        ),
        &|r| {
            let n = r.len();
            let zero = vec![0.0; n];
            let a = col(r, "a");
            let b = col(r, "b");
            if a.is_none() && b.is_none() {
                return None;
            }
            let (a, b) = (a.unwrap_or(&zero), b.unwrap_or(&zero));
            Some((0..n).map(|k| a[k] - b[k]).collect())
        },
        notes,
    ));
    match cx.stacked("speed", "Speed", vec![per_run(cx, "speed u", "u")]) {
        Some(f) => out.push(f),
        None => notes.push("skipped speed: no speed `u` in the solution".into()),
    }
    out.extend(gg(cx, notes));
    match offset(cx, notes) {
        Some(f) => out.push(f),
        None => notes.push("skipped offset: no lateral offset `w` in the solution".into()),
    }
    if cx.runs.len() == 2 {
        match delta_figure(cx) {
            Ok(f) => out.push(f),
            Err(e) => notes.push(format!("skipped delta_time: {e}")),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdm_runtime::solution::{Column, SolveStatus};

    fn column(name: &str, values: &[f64]) -> Column {
        Column {
            name: name.into(),
            unit: String::new(),
            values: values.to_vec(),
        }
    }

    /// A spatial midpoint run of two intervals whose nodes ring in `v` and `r`.
    fn run(midpoint: bool) -> Run {
        Run {
            tag: "t".into(),
            model: "m".into(),
            columns: vec![
                column("s", &[0.0, 5.0, 10.0]),
                column("u", &[10.0, 12.0, 14.0]),
                column("v", &[1.0, -1.0, 1.0]),
                column("r", &[0.5, -0.5, 0.5]),
                column("der(u)", &[0.4, 0.4, 0.4]),
                column("sdot", &[10.0, 12.0, 14.0]),
                column("ay_out", &[30.0, -30.0, 30.0]),
            ],
            spatial: true,
            recomputed: Vec::new(),
            track: None,
            position: ("X".into(), "Y".into()),
            params: Default::default(),
            sensitivities: Vec::new(),
            status: SolveStatus::Solved,
            points: vec![
                column("s", &[2.5, 7.5]),
                column("der(u)", &[0.2, 0.1]),
                column("sdot", &[11.0, 13.0]),
                column("ay_out", &[5.0, 6.0]),
            ],
            midpoint,
        }
    }

    #[test]
    fn a_midpoint_result_is_read_at_its_points_with_the_means_of_its_nodes() {
        let (ax, ay, u) = accelerations_at_points(&run(true)).expect("at the points");
        assert_eq!(u, [11.0, 13.0]);
        assert_eq!(ay, [5.0, 6.0]);
        // du/dt = u' sdot; v and r are 0 at both points (the ringing averages out).
        assert!(
            (ax[0] - 2.2).abs() < 1e-12 && (ax[1] - 1.3).abs() < 1e-12,
            "{ax:?}"
        );
        let (ax, ay) = accelerations(&run(true)).expect("at the nodes");
        assert_eq!(ay, [30.0, -30.0, 30.0]);
        assert!((ax[0] - (4.0 - 0.5)).abs() < 1e-12, "{ax:?}");
    }

    #[test]
    fn other_schemes_and_files_without_points_stay_at_the_nodes() {
        assert!(accelerations_at_points(&run(false)).is_none());
        let mut r = run(true);
        r.points.clear();
        assert!(accelerations_at_points(&r).is_none());
    }
}
