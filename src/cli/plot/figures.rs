//! The figures of `vdm plot`, built from the runs as data (curves, panels,
//! legends) without drawing anything; [`super::render`] draws them.
//!
//! Variables are found by name, by pattern rather than by model, so that any
//! model that follows the conventions of `models/*.vdm` gets the figures:
//!
//! | figure | variables |
//! |---|---|
//! | `trajectory` | the problem's position states (`X`, `Y`), the track's edges and centre line |
//! | `pedals` | `a` (throttle), `b` (brake) |
//! | `steering` | `dv` |
//! | `slips` | `sx<W>` or `kappa<W>` (longitudinal), `sy<W>` or `alpha<W>` (lateral) |
//! | `tyre_forces` | `Fx<W>`, `Fy<W>` (tyre frame) |
//! | `vertical_loads` | `Z<W>` or `Fz<W>` |
//! | `wheel_speeds` | `omega<W>`, and `omega_h` (differential cage) |
//! | `drive_torques` | `T<W>` |
//! | `speeds` | `u`, `v`, `r` |
//! | `friction_circles` | `Fx<W>`, `Fy<W>`, `Z<W>` and the parameters `mu_0`, `mu_slope`, `ks` |
//!
//! `<W>` is a wheel, `11` front left, `12` front right, `21` rear left, `22`
//! rear right, or an axle of the single-track models, `1` front, `2` rear;
//! an `_out` suffix is allowed (outputs cannot share a `let`'s name). The
//! friction circles are the thesis's `mu_x/mu_x,max` against
//! `mu_y/mu_y,max`: `Fx / D` and `Fy / (ks D)` with the Magic Formula peak
//! `D = (mu_0 + mu_slope Fz) Fz` of `models/components/tyre.vdm`, which the
//! friction ellipse keeps inside the unit circle. Curves are drawn against
//! the arc length `s` when every run has one, else against time. A figure
//! none of whose variables a run holds is skipped with a note.
//!
//! A result of the spatial formulation (a lap: its grid is `s`) gets the
//! figures of [`super::lap`] instead of `trajectory`: the circuit coloured
//! by speed and by pedal, speed against `s`, the g-g diagram, the lateral
//! offset between the edges, and with a second lap the time difference
//! along `s`; the figures against `s` are wider.
//!
//! A run whose solve did not end `solved` or `acceptable` (`stalled`,
//! `max_iterations`, `infeasible`, ...) is drawn all the same, from its last
//! iterate, and every title that names it says `[NOT AN OPTIMUM: status
//! STATUS]` after its name (see [`title_tag`]).

use super::data::Run;

/// A colour, `(red, green, blue)`.
pub type Rgb = (u8, u8, u8);

/// How a line is stroked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dash {
    /// A continuous line.
    Solid,
    /// Long dashes (the compared solution).
    Dashed,
    /// Short dashes (reference lines).
    Dotted,
}

/// The stroke of a curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pen {
    /// Colour.
    pub color: Rgb,
    /// Width in pixels.
    pub width: u32,
    /// Dash pattern.
    pub dash: Dash,
}

/// A line whose pieces have their own colours, or a cloud of coloured dots.
pub struct Painted {
    /// Points `(x, y)`; non-finite points are left out.
    pub points: Vec<(f64, f64)>,
    /// The colour of each dot, or of the piece from point `k` to `k + 1`.
    pub colors: Vec<Rgb>,
    /// Line width, or dot radius, in pixels.
    pub width: u32,
    /// Dots rather than a line.
    pub dots: bool,
}

/// A colour scale: which colour a value has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Dark blue (low) through green and yellow to dark red (high), "turbo".
    Turbo,
    /// Negative red (brake), positive green (throttle), grey near zero.
    Pedal,
}

/// Stops of the turbo colour map at 0, 0.1, ..., 1.
const TURBO: [Rgb; 11] = [
    (48, 18, 59),
    (70, 98, 216),
    (54, 170, 249),
    (26, 228, 182),
    (114, 254, 94),
    (190, 244, 52),
    (245, 196, 58),
    (254, 138, 39),
    (228, 70, 10),
    (170, 23, 2),
    (122, 4, 3),
];

fn mix(a: Rgb, b: Rgb, t: f64) -> Rgb {
    let f = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * t).round() as u8;
    (f(a.0, b.0), f(a.1, b.1), f(a.2, b.2))
}

impl Scale {
    /// The colour of `v` on the scale over `(lo, hi)`, in 64 steps (so that
    /// neighbouring pieces of one colour draw as one line).
    pub fn color(self, v: f64, (lo, hi): (f64, f64)) -> Rgb {
        let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
        let t = (t.clamp(0.0, 1.0) * 63.0).round() / 63.0;
        match self {
            Scale::Turbo => {
                let x = t * 10.0;
                let k = (x.floor() as usize).min(9);
                mix(TURBO[k], TURBO[k + 1], x - k as f64)
            }
            Scale::Pedal => {
                let u = 2.0 * t - 1.0;
                if u >= 0.0 {
                    mix((185, 185, 185), (0, 130, 40), u)
                } else {
                    mix((185, 185, 185), (205, 0, 0), -u)
                }
            }
        }
    }
}

/// A colour bar beside a panel.
pub struct ColorBar {
    /// What the colours are, with unit.
    pub label: String,
    /// The values at the ends of the bar.
    pub range: (f64, f64),
    /// The scale.
    pub scale: Scale,
}

/// A text at a point of the data, centred on it.
pub struct Note {
    /// Where, in data coordinates.
    pub at: (f64, f64),
    /// The text.
    pub text: String,
}

/// One polyline; non-finite points break it.
pub struct Curve {
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Stroke.
    pub pen: Pen,
    /// Legend entry, if any.
    pub label: Option<String>,
}

/// One set of axes.
pub struct Panel {
    /// Title above the axes, if any.
    pub title: Option<String>,
    /// Label of the horizontal axis, with unit.
    pub x_label: String,
    /// Label of the vertical axis, with unit.
    pub y_label: String,
    /// The curves, drawn in order.
    pub curves: Vec<Curve>,
    /// Legend entries without data (which line style is which solution).
    pub keys: Vec<(String, Pen)>,
    /// One unit on both axes is the same length on the page.
    pub equal_aspect: bool,
    /// Fixed ranges `[x0, x1, y0, y1]`, else from the data.
    pub range: Option<[f64; 4]>,
    /// Fixed vertical range, else from the data.
    pub y_range: Option<(f64, f64)>,
    /// Coloured lines and dots, drawn after the curves.
    pub painted: Vec<Painted>,
    /// The colour bar of the painted lines, if any.
    pub colorbar: Option<ColorBar>,
    /// Texts in the data, drawn last.
    pub notes: Vec<Note>,
}

impl Panel {
    /// A panel of `curves` with the ranges from the data and nothing else.
    pub fn new(
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        curves: Vec<Curve>,
    ) -> Panel {
        Panel {
            title: None,
            x_label: x_label.into(),
            y_label: y_label.into(),
            curves,
            keys: Vec::new(),
            equal_aspect: false,
            range: None,
            y_range: None,
            painted: Vec::new(),
            colorbar: None,
            notes: Vec::new(),
        }
    }
}

/// One output file: panels on a grid under a title.
pub struct Figure {
    /// File name without extension.
    pub name: &'static str,
    /// Title of the figure.
    pub title: String,
    /// Rows and columns of panels.
    pub grid: (usize, usize),
    /// Size in pixels (PNG) or points (SVG).
    pub size: (u32, u32),
    /// Panels, row by row; `None` leaves a cell empty.
    pub panels: Vec<Option<Panel>>,
}

/// Wheels and axles: the suffix of a variable name and what it is.
pub const CORNERS: [(&str, &str); 6] = [
    ("11", "front left"),
    ("12", "front right"),
    ("21", "rear left"),
    ("22", "rear right"),
    ("1", "front axle"),
    ("2", "rear axle"),
];

const CORNER_COLORS: [Rgb; 6] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
];
pub(super) const BLUE: Rgb = (31, 119, 180);
pub(super) const RED: Rgb = (214, 39, 40);
const GREEN: Rgb = (44, 160, 44);
pub(super) const BLACK: Rgb = (0, 0, 0);
pub(super) const GREY: Rgb = (120, 120, 120);
/// Colours of the trajectories of the runs.
pub(super) const RUN_COLORS: [Rgb; 2] = [BLUE, RED];

/// Longitudinal slip names.
const SLIP_X: &[&str] = &["sx", "kappa"];
/// Lateral slip names.
const SLIP_Y: &[&str] = &["sy", "alpha"];
/// Longitudinal tyre force names.
const FORCE_X: &[&str] = &["Fx"];
/// Lateral tyre force names.
const FORCE_Y: &[&str] = &["Fy"];
/// Vertical load names.
const LOAD: &[&str] = &["Z", "Fz"];
/// Wheel speed names.
const SPIN: &[&str] = &["omega"];
/// Drive torque names.
const TORQUE: &[&str] = &["T"];
const GROUPS: [&[&str]; 7] = [SLIP_X, SLIP_Y, FORCE_X, FORCE_Y, LOAD, SPIN, TORQUE];

/// The wheel or axle (index into [`CORNERS`]) of `name` in the group `bases`.
pub fn corner_of(name: &str, bases: &[&str]) -> Option<usize> {
    bases.iter().find_map(|b| {
        let rest = name.strip_prefix(b)?;
        let rest = rest.strip_suffix("_out").unwrap_or(rest);
        CORNERS.iter().position(|c| c.0 == rest)
    })
}

/// Whether a model `let` named `name` is worth recomputing: it is a per-wheel
/// quantity of a figure and `have` (the solution's names) lacks it.
pub fn wanted(name: &str, have: &[&str]) -> bool {
    GROUPS.iter().any(|g| {
        corner_of(name, g).is_some_and(|c| !have.iter().any(|h| corner_of(h, g) == Some(c)))
    })
}

/// `m/s^2` as `m/s²`, `N*m` as `N·m`, dimensionless as `-`.
pub fn unit_text(u: &str) -> String {
    if u.is_empty() || u == "1" {
        return "-".into();
    }
    u.replace('*', "·")
        .replace("/s/s", "/s²")
        .replace("^2", "²")
        .replace("^3", "³")
}

/// What the title of a figure says of a run whose solve did not end
/// `solved` or `acceptable` (its status is in the result's `status` key):
/// the figure shows the last iterate, not an optimum; `None` for a run that
/// converged.
pub(super) fn unconverged(r: &Run) -> Option<String> {
    (!r.status.is_success()).then(|| format!("NOT AN OPTIMUM: status {}", r.status))
}

/// `r`'s name in a figure's title: its tag, followed by [`unconverged`]'s
/// words in brackets when its solve did not converge.
pub(super) fn title_tag(r: &Run) -> String {
    match unconverged(r) {
        Some(m) => format!("{} [{m}]", r.tag),
        None => r.tag.clone(),
    }
}

/// What the figures share: the runs and the abscissa.
pub(super) struct Ctx<'a> {
    pub runs: &'a [Run],
    pub use_s: bool,
    pub x_label: &'static str,
    pub subtitle: String,
    /// Whether the model of a run was read (`--file`).
    pub from_model: bool,
    /// Every run is a lap (spatial formulation).
    pub spatial: bool,
}

impl<'a> Ctx<'a> {
    /// The context of `runs`.
    pub fn new(runs: &'a [Run]) -> Ctx<'a> {
        let use_s = runs.iter().all(|r| r.get("s").is_some());
        let subtitle = match runs {
            [a] => format!("{} ({})", title_tag(a), a.model),
            [a, b] => format!("{} (solid) vs {} (dashed)", title_tag(a), title_tag(b)),
            _ => String::new(),
        };
        Ctx {
            runs,
            use_s,
            x_label: if use_s { "s [m]" } else { "time [s]" },
            subtitle,
            from_model: runs.iter().any(|r| !r.params.is_empty()),
            spatial: !runs.is_empty() && runs.iter().all(|r| r.spatial),
        }
    }

    pub fn x<'r>(&self, r: &'r Run) -> &'r [f64] {
        let name = if self.use_s { "s" } else { "time" };
        r.get(name).map_or(&[], |c| c.values.as_slice())
    }

    pub fn pen(&self, run: usize, color: Rgb) -> Pen {
        Pen {
            color,
            width: 2,
            dash: if run == 0 { Dash::Solid } else { Dash::Dashed },
        }
    }

    /// Legend entries telling the solutions apart, when there are two.
    pub fn keys(&self) -> Vec<(String, Pen)> {
        if self.runs.len() < 2 {
            return Vec::new();
        }
        self.runs
            .iter()
            .enumerate()
            .map(|(i, r)| (r.tag.clone(), self.pen(i, BLACK)))
            .collect()
    }

    pub fn curve(&self, run: usize, y: &[f64], color: Rgb, label: Option<String>) -> Curve {
        let x = self.x(&self.runs[run]);
        Curve {
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            pen: self.pen(run, color),
            label,
        }
    }

    pub fn panel(&self, y_label: String, curves: Vec<Curve>) -> Panel {
        Panel {
            keys: self.keys(),
            ..Panel::new(self.x_label, y_label, curves)
        }
    }

    /// Curves of named variables `(name, label, colour)`; the first unit found.
    fn named(&self, what: &str, vars: &[(&str, &str, Rgb)]) -> Option<Panel> {
        let mut curves = Vec::new();
        let mut unit = None;
        for (i, r) in self.runs.iter().enumerate() {
            for (name, label, color) in vars {
                if let Some(c) = r.get(name) {
                    unit.get_or_insert_with(|| c.unit.clone());
                    let l = (i == 0 || self.runs[0].get(name).is_none()).then(|| label.to_string());
                    curves.push(self.curve(i, &c.values, *color, l.filter(|_| vars.len() > 1)));
                }
            }
        }
        let unit = unit?;
        Some(self.panel(format!("{what} [{}]", unit_text(&unit)), curves))
    }

    /// Curves of a per-wheel group, one colour per wheel or axle, plus `extra`.
    fn corners(&self, what: &str, bases: &[&str], extra: &[(&str, &str)]) -> Option<Panel> {
        let mut curves = Vec::new();
        let mut unit = None;
        let mut labelled = [false; CORNERS.len() + 4];
        for (i, r) in self.runs.iter().enumerate() {
            for c in 0..CORNERS.len() {
                let Some(col) = r.names().find(|n| corner_of(n, bases) == Some(c)) else {
                    continue;
                };
                let col = r.get(col).expect("a listed name");
                unit.get_or_insert_with(|| col.unit.clone());
                let l = (!labelled[c]).then(|| CORNERS[c].1.to_string());
                labelled[c] = true;
                curves.push(self.curve(i, &col.values, CORNER_COLORS[c], l));
            }
            for (k, (name, label)) in extra.iter().enumerate() {
                if let Some(col) = r.get(name) {
                    let l = (!labelled[CORNERS.len() + k]).then(|| label.to_string());
                    labelled[CORNERS.len() + k] = true;
                    curves.push(self.curve(i, &col.values, GREY, l));
                }
            }
        }
        let unit = unit?;
        Some(self.panel(format!("{what} [{}]", unit_text(&unit)), curves))
    }

    /// The panels that exist, stacked; `None` when there are none.
    pub fn stacked(
        &self,
        name: &'static str,
        title: &str,
        panels: Vec<Option<Panel>>,
    ) -> Option<Figure> {
        let panels: Vec<Option<Panel>> = panels.into_iter().filter(Option::is_some).collect();
        let n = panels.len() as u32;
        (n > 0).then(|| Figure {
            name,
            title: format!("{title} — {}", self.subtitle),
            grid: (panels.len(), 1),
            size: (if self.spatial { 1800 } else { 1400 }, 120 + 420 * n),
            panels,
        })
    }
}

/// The track's edges and centre line as curves, the edges `edge_width`
/// pixels wide: sampled every 0.25 m on a track of pieces, every metre on a
/// track through points (at most 20 000 samples), each edge at the track's
/// half width on its side at that `s`.
pub(super) fn track_curves(t: &vdm_runtime::track::Track, edge_width: u32) -> Vec<Curve> {
    let step = if t.points().is_some() { 1.0 } else { 0.25 };
    let n = ((t.length() / step).ceil() as usize).clamp(200, 20_000);
    let mut left = Vec::with_capacity(n + 1);
    let mut right = Vec::with_capacity(n + 1);
    let mut centre = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let s = t.length() * k as f64 / n as f64;
        let f = t.frame(s);
        let (hl, hr) = t.half_widths(s);
        centre.push((f.p[0], f.p[1]));
        left.push((f.p[0] + hl * f.n[0], f.p[1] + hl * f.n[1]));
        right.push((f.p[0] - hr * f.n[0], f.p[1] - hr * f.n[1]));
    }
    let edge = Pen {
        color: BLACK,
        width: edge_width,
        dash: Dash::Solid,
    };
    vec![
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
        Curve {
            points: centre,
            pen: Pen {
                color: GREY,
                width: 1,
                dash: Dash::Dotted,
            },
            label: Some("centre line".into()),
        },
    ]
}

fn trajectory(cx: &Ctx, notes: &mut Vec<String>) -> Option<Figure> {
    let mut curves = Vec::new();
    if let Some(t) = cx.runs.iter().find_map(|r| r.track.as_ref()) {
        curves.extend(track_curves(t, 2));
    } else if cx.runs.iter().any(|r| r.get("s").is_some()) {
        notes.push(
            "trajectory: drawn without the track edges: the solution has no `track` key; \
             pass --file FILE.vdm (the file of its problem)"
                .into(),
        );
    }
    let mut any = false;
    for (i, r) in cx.runs.iter().enumerate() {
        let (Some(x), Some(y)) = (r.get(&r.position.0), r.get(&r.position.1)) else {
            continue;
        };
        any = true;
        let label = if cx.runs.len() > 1 {
            r.tag.clone()
        } else {
            "centre of gravity".into()
        };
        curves.push(Curve {
            points: x
                .values
                .iter()
                .copied()
                .zip(y.values.iter().copied())
                .collect(),
            pen: cx.pen(i, RUN_COLORS[i % 2]),
            label: Some(label),
        });
    }
    if !any {
        notes.push("skipped trajectory: no position states `X`, `Y` in the solution".into());
        return None;
    }
    let panel = Panel {
        equal_aspect: true,
        ..Panel::new("X [m]", "Y [m]", curves)
    };
    Some(Figure {
        name: "trajectory",
        title: format!("Trajectory on the track — {}", cx.subtitle),
        grid: (1, 1),
        size: (1200, 1100),
        panels: vec![Some(panel)],
    })
}

/// The normalised friction use `(mu_y/mu_y,max, mu_x/mu_x,max)` of a wheel over the grid.
fn friction(r: &Run, c: usize) -> Option<Vec<(f64, f64)>> {
    let find = |bases: &[&str]| {
        r.names()
            .find(|n| corner_of(n, bases) == Some(c))
            .and_then(|n| r.get(n))
    };
    let (fx, fy, z) = (find(FORCE_X)?, find(FORCE_Y)?, find(LOAD)?);
    let p = |n: &str| r.params.get(n).copied();
    let (mu0, slope, ks) = (p("mu_0")?, p("mu_slope")?, p("ks")?);
    Some(
        (0..r.len())
            .map(|k| {
                let fz = z.values[k];
                let d = (mu0 + slope * fz) * fz;
                (fy.values[k] / (ks * d), fx.values[k] / d)
            })
            .collect(),
    )
}

fn friction_circles(cx: &Ctx, notes: &mut Vec<String>) -> Option<Figure> {
    let corners: Vec<usize> = (0..CORNERS.len())
        .filter(|&c| cx.runs.iter().any(|r| friction(r, c).is_some()))
        .collect();
    if corners.is_empty() {
        let why = if cx.from_model {
            "no wheel has Fx<W>, Fy<W> and Z<W> in the solution or its model, \
             or the model lacks the tyre parameters mu_0, mu_slope, ks"
        } else {
            "needs Fx<W>, Fy<W>, Z<W> of a wheel and the tyre parameters mu_0, mu_slope, ks \
             (pass --file FILE.vdm to take them from the model)"
        };
        notes.push(format!("skipped friction_circles: {why}"));
        return None;
    }
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|k| {
            let t = (k as f64).to_radians();
            (t.cos(), t.sin())
        })
        .collect();
    let wheels = corners.iter().all(|&c| c < 4);
    let cells: Vec<usize> = if wheels && corners.len() > 2 {
        (0..4).collect()
    } else {
        corners.clone()
    };
    let mut panels = Vec::new();
    for &c in &cells {
        if !corners.contains(&c) {
            panels.push(None);
            continue;
        }
        let mut curves = vec![Curve {
            points: circle.clone(),
            pen: Pen {
                color: BLACK,
                width: 2,
                dash: Dash::Solid,
            },
            label: None,
        }];
        let (mut keys, mut painted) = (Vec::new(), Vec::new());
        for (i, r) in cx.runs.iter().enumerate() {
            if let Some(points) = friction(r, c) {
                let label = (cx.runs.len() > 1).then(|| r.tag.clone());
                if cx.spatial {
                    // A lap: one dot per node (a line through hundreds of
                    // nodes hides where the tyre works).
                    let color = if i == 0 { CORNER_COLORS[c] } else { GREY };
                    if let Some(l) = label {
                        keys.push((
                            l,
                            Pen {
                                color,
                                width: 4,
                                dash: Dash::Solid,
                            },
                        ));
                    }
                    painted.push(Painted {
                        colors: vec![color; points.len()],
                        points,
                        width: 2,
                        dots: true,
                    });
                } else {
                    curves.push(Curve {
                        points,
                        pen: cx.pen(i, CORNER_COLORS[c]),
                        label,
                    });
                }
            }
        }
        panels.push(Some(Panel {
            title: Some(CORNERS[c].1.to_string()),
            equal_aspect: true,
            range: Some([-1.15, 1.15, -1.15, 1.15]),
            keys,
            painted,
            ..Panel::new("μy/μy,max [-]", "μx/μx,max [-]", curves)
        }));
    }
    let cols = if cells.len() == 4 { 2 } else { cells.len() };
    let rows = cells.len().div_ceil(cols);
    Some(Figure {
        name: "friction_circles",
        title: format!(
            "Friction circles (unit circle = friction limit) — {}",
            cx.subtitle
        ),
        grid: (rows, cols),
        size: (580 * cols as u32 + 40, 560 * rows as u32 + 80),
        panels,
    })
}

/// Every figure the runs allow, in a fixed order, and a note for each skipped one.
pub fn build(runs: &[Run]) -> (Vec<Figure>, Vec<String>) {
    let cx = Ctx::new(runs);
    let mut notes = Vec::new();
    let mut out = Vec::new();
    let model = runs.first().map_or("", |r| r.model.as_str());
    let skip = |what: &str, why: &str, notes: &mut Vec<String>| {
        notes.push(format!("skipped {what} (model {model}): {why}"));
    };
    let lets = if cx.from_model {
        "in the solution or the model's lets"
    } else {
        "in the solution; pass --file FILE.vdm to recompute them from the model's lets"
    };
    if let Some(f) = runs.first().and_then(super::tornado::figure) {
        out.push(f);
    }
    if cx.spatial {
        out.extend(super::lap::figures(&cx, &mut notes));
    } else {
        out.extend(trajectory(&cx, &mut notes));
    }
    let pedals = cx
        .named(
            "pedal",
            &[("a", "throttle a", GREEN), ("b", "brake b", RED)],
        )
        .map(|mut p| {
            p.y_range = Some((-0.05, 1.05));
            p
        });
    match cx.stacked("pedals", "Pedals", vec![pedals]) {
        Some(f) => out.push(f),
        None => skip(
            "pedals",
            "no throttle `a` or brake `b` in the solution",
            &mut notes,
        ),
    }
    match cx.stacked(
        "steering",
        "Steering",
        vec![cx.named("steering δv", &[("dv", "dv", BLUE)])],
    ) {
        Some(f) => out.push(f),
        None => skip("steering", "no steering `dv` in the solution", &mut notes),
    }
    let groups: [(&'static str, &str, Vec<Option<Panel>>, String); 5] = [
        (
            "slips",
            "Tyre slips",
            vec![
                cx.corners("longitudinal slip", SLIP_X, &[]),
                cx.corners("lateral slip", SLIP_Y, &[]),
            ],
            format!("no slips sx<W>/kappa<W>, sy<W>/alpha<W> {lets}"),
        ),
        (
            "tyre_forces",
            "Tyre forces (tyre frame)",
            vec![
                cx.corners("longitudinal force Fx", FORCE_X, &[]),
                cx.corners("lateral force Fy", FORCE_Y, &[]),
            ],
            format!("no tyre forces Fx<W>, Fy<W> {lets}"),
        ),
        (
            "vertical_loads",
            "Vertical loads",
            vec![cx.corners("vertical load", LOAD, &[])],
            "no vertical loads Z<W>/Fz<W> in the solution".into(),
        ),
        (
            "wheel_speeds",
            "Wheel speeds",
            vec![cx.corners("wheel speed ω", SPIN, &[("omega_h", "cage ω_h")])],
            "no wheel speeds omega<W> in the solution".into(),
        ),
        (
            "drive_torques",
            "Drive torques",
            vec![cx.corners("drive torque", TORQUE, &[])],
            "no drive torques T<W> in the solution".into(),
        ),
    ];
    for (name, title, panels, why) in groups {
        match cx.stacked(name, title, panels) {
            Some(f) => out.push(f),
            None => skip(name, &why, &mut notes),
        }
    }
    let speeds = vec![
        cx.named("longitudinal speed u", &[("u", "u", BLUE)]),
        cx.named("lateral speed v", &[("v", "v", BLUE)]),
        cx.named("yaw rate r", &[("r", "r", BLUE)]),
    ];
    match cx.stacked("speeds", "Speeds", speeds) {
        Some(f) => out.push(f),
        None => skip(
            "speeds",
            "no speeds `u`, `v`, `r` in the solution",
            &mut notes,
        ),
    }
    out.extend(friction_circles(&cx, &mut notes));
    (out, notes)
}
