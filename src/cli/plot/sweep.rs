//! The figures of a study (`vdm sweep`): the final time against each
//! parameter (`sweep_final_time`: on a grid, one line per combination of
//! the other parameters, up to eight, else dots), and for two or more
//! parameters the map of the final time over the first two
//! (`sweep_contour`: each point a dot coloured by T; on a grid of exactly
//! two parameters, contour lines as well, by marching squares). Points that
//! did not solve are left out and counted in the title.

use vdm::sweep::Row;

use super::figures::{ColorBar, Curve, Dash, Figure, Note, Painted, Panel, Pen, Scale, BLACK};

/// Colours of the lines of one panel.
const LINE_COLORS: [(u8, u8, u8); 8] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
];

/// Contour levels drawn.
const LEVELS: usize = 8;

/// What the figures need of a study.
pub struct Study<'a> {
    /// The problem.
    pub problem: &'a str,
    /// Whether the points are every combination of the values.
    pub grid: bool,
    /// The parameters' keys and SI units.
    pub parameters: Vec<(&'a str, &'a str)>,
    /// The rows.
    pub rows: &'a [Row],
}

/// A value with at most 6 significant digits, without trailing zeros.
fn short(v: f64) -> String {
    let t = format!(
        "{:.*}",
        (5 - v.abs().log10().floor().clamp(-9.0, 5.0) as i32).max(0) as usize,
        v
    );
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

fn solved<'a>(s: &'a Study<'_>) -> Vec<&'a Row> {
    s.rows
        .iter()
        .filter(|r| r.status.is_success() && r.final_time.is_finite())
        .collect()
}

fn label((key, unit): (&str, &str)) -> String {
    if unit == "1" || unit.is_empty() {
        key.to_string()
    } else {
        format!("{key} [{unit}]")
    }
}

fn title(s: &Study<'_>, what: &str) -> String {
    let n = solved(s).len();
    let failed = s.rows.len() - n;
    let tail = if failed > 0 {
        format!(
            " ({failed} of {} points not solved, left out)",
            s.rows.len()
        )
    } else {
        String::new()
    };
    format!("{}: {what}{tail}", s.problem)
}

/// The figures of study `s` (none when no point solved).
pub fn figures(s: &Study<'_>) -> Vec<Figure> {
    if solved(s).is_empty() || s.parameters.is_empty() {
        return Vec::new();
    }
    let mut out = vec![against_each(s)];
    if s.parameters.len() >= 2 {
        out.push(contour(s));
    }
    out
}

/// The solved points of one combination of the other parameters' values
/// (`others`): (this parameter's value, T) each.
struct Group {
    others: Vec<f64>,
    points: Vec<(f64, f64)>,
}

/// T against each parameter, a panel each.
fn against_each(s: &Study<'_>) -> Figure {
    let rows = solved(s);
    let np = s.parameters.len();
    let mut panels = Vec::new();
    for k in 0..np {
        // The combinations of the other parameters' values.
        let mut groups: Vec<Group> = Vec::new();
        for r in &rows {
            let others: Vec<f64> = (0..np).filter(|&j| j != k).map(|j| r.values[j]).collect();
            let at = (r.values[k], r.final_time);
            match groups.iter_mut().find(|g| g.others == others) {
                Some(g) => g.points.push(at),
                None => groups.push(Group {
                    others,
                    points: vec![at],
                }),
            }
        }
        let mut panel = Panel::new(label(s.parameters[k]), "final time T [s]", Vec::new());
        if s.grid && groups.len() <= LINE_COLORS.len() {
            for (g, Group { others, mut points }) in groups.into_iter().enumerate() {
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                let name: Vec<String> = (0..np)
                    .filter(|&j| j != k)
                    .zip(&others)
                    .map(|(j, v)| {
                        let (key, unit) = s.parameters[j];
                        let unit = if unit == "1" {
                            String::new()
                        } else {
                            format!(" {unit}")
                        };
                        format!("{key} = {}{unit}", short(*v))
                    })
                    .collect();
                let color = LINE_COLORS[g];
                panel.painted.push(Painted {
                    colors: vec![color; points.len()],
                    points: points.clone(),
                    width: 4,
                    dots: true,
                });
                panel.curves.push(Curve {
                    points,
                    pen: Pen {
                        color,
                        width: 2,
                        dash: Dash::Solid,
                    },
                    label: (!name.is_empty()).then(|| name.join(", ")),
                });
            }
        } else {
            let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.values[k], r.final_time)).collect();
            panel.painted.push(Painted {
                colors: vec![LINE_COLORS[0]; pts.len()],
                points: pts,
                width: 4,
                dots: true,
            });
        }
        panels.push(Some(panel));
    }
    let cols = np.min(3);
    let rows_n = np.div_ceil(cols);
    Figure {
        name: "sweep_final_time",
        title: title(s, "final time against each parameter"),
        grid: (rows_n, cols),
        size: (560 * cols as u32 + 80, 440 * rows_n as u32 + 60),
        panels,
    }
}

/// The map of T over the first two parameters.
fn contour(s: &Study<'_>) -> Figure {
    let rows = solved(s);
    let t: Vec<f64> = rows.iter().map(|r| r.final_time).collect();
    let lo = t.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut panel = Panel::new(label(s.parameters[0]), label(s.parameters[1]), Vec::new());
    panel.painted.push(Painted {
        points: rows.iter().map(|r| (r.values[0], r.values[1])).collect(),
        colors: t.iter().map(|&v| Scale::Turbo.color(v, (lo, hi))).collect(),
        width: 9,
        dots: true,
    });
    panel.colorbar = Some(ColorBar {
        label: "final time T [s]".into(),
        range: (lo, hi),
        scale: Scale::Turbo,
    });
    if s.grid && s.parameters.len() == 2 && hi > lo {
        let (curves, notes) = lines(s.rows, lo, hi);
        panel.curves = curves;
        panel.notes = notes;
    }
    Figure {
        name: "sweep_contour",
        title: title(s, "final time over the first two parameters"),
        grid: (1, 1),
        size: (1000, 800),
        panels: vec![Some(panel)],
    }
}

/// Contour lines of T on a grid of two parameters (`rows` every
/// combination; a point that did not solve leaves its cells out), with
/// each level's value once beside its line.
fn lines(rows: &[Row], lo: f64, hi: f64) -> (Vec<Curve>, Vec<Note>) {
    let mut xs: Vec<f64> = rows.iter().map(|r| r.values[0]).collect();
    let mut ys: Vec<f64> = rows.iter().map(|r| r.values[1]).collect();
    for v in [&mut xs, &mut ys] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    let mut z = vec![vec![f64::NAN; ys.len()]; xs.len()];
    for r in rows {
        let i = xs.iter().position(|&x| x == r.values[0]);
        let j = ys.iter().position(|&y| y == r.values[1]);
        if let (Some(i), Some(j), true) = (i, j, r.status.is_success()) {
            z[i][j] = r.final_time;
        }
    }
    let pen = Pen {
        color: BLACK,
        width: 1,
        dash: Dash::Solid,
    };
    let mut curves = Vec::new();
    let mut notes = Vec::new();
    for l in 1..=LEVELS {
        let c = lo + (hi - lo) * l as f64 / (LEVELS + 1) as f64;
        let mut first = None;
        for i in 0..xs.len().saturating_sub(1) {
            for j in 0..ys.len().saturating_sub(1) {
                for seg in cell(&xs, &ys, &z, i, j, c) {
                    first.get_or_insert(seg[0]);
                    curves.push(Curve {
                        points: seg.to_vec(),
                        pen,
                        label: None,
                    });
                }
            }
        }
        if let Some(at) = first {
            notes.push(Note {
                at,
                text: format!("{c:.4}"),
            });
        }
    }
    (curves, notes)
}

/// The pieces of level `c` in cell `(i, j)`: where it crosses the cell's
/// edges, paired (a saddle by the value at the centre).
fn cell(
    xs: &[f64],
    ys: &[f64],
    z: &[Vec<f64>],
    i: usize,
    j: usize,
    c: f64,
) -> Vec<[(f64, f64); 2]> {
    // Corners counter-clockwise from (i, j).
    let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
    let v: Vec<f64> = corners.iter().map(|&(a, b)| z[a][b]).collect();
    if v.iter().any(|x| !x.is_finite()) {
        return Vec::new();
    }
    let mut cross = Vec::new();
    for e in 0..4 {
        let (p, q) = (e, (e + 1) % 4);
        let (zp, zq) = (v[p] - c, v[q] - c);
        if (zp < 0.0) != (zq < 0.0) {
            let t = zp / (zp - zq);
            let (a, b) = (corners[p], corners[q]);
            let x = xs[a.0] + t * (xs[b.0] - xs[a.0]);
            let y = ys[a.1] + t * (ys[b.1] - ys[a.1]);
            cross.push((x, y));
        }
    }
    match cross.len() {
        2 => vec![[cross[0], cross[1]]],
        4 => {
            // A saddle: the centre's side decides which edges pair up.
            let centre = v.iter().sum::<f64>() / 4.0 - c;
            if (centre < 0.0) == (v[0] - c < 0.0) {
                vec![[cross[0], cross[1]], [cross[2], cross[3]]]
            } else {
                vec![[cross[0], cross[3]], [cross[1], cross[2]]]
            }
        }
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdm::sweep::PointStart;
    use vdm::SolveStatus;

    #[test]
    fn legend_values_are_short() {
        assert_eq!(short(4.114285714285714), "4.11429");
        assert_eq!(short(265.7142857142857), "265.714");
        assert_eq!(short(4.0), "4");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(1200.0), "1200");
        assert_eq!(short(-0.0123456789), "-0.0123457");
    }

    #[test]
    fn a_contour_line_of_a_plane_is_straight_at_its_level() {
        // T = x + y on a 3 x 3 grid: the level 2 runs from (0, 2) to (2, 0).
        let mut rows = Vec::new();
        for x in 0..3 {
            for y in 0..3 {
                rows.push(Row {
                    point: rows.len(),
                    values: vec![x as f64, y as f64],
                    status: SolveStatus::Solved,
                    final_time: (x + y) as f64,
                    objective: 0.0,
                    iterations: 1,
                    seconds: 0.0,
                    start: PointStart::Chain,
                    from: None,
                    sensitivities: vec![],
                    final_time_sensitivities: vec![],
                    message: None,
                });
            }
        }
        let (curves, _) = lines(&rows, 0.0, 4.0);
        // Levels 4/9, 8/9, ...: every piece lies on x + y = level.
        assert!(!curves.is_empty());
        for c in &curves {
            let s0 = c.points[0].0 + c.points[0].1;
            let s1 = c.points[1].0 + c.points[1].1;
            assert!((s0 - s1).abs() < 1e-12, "{:?}", c.points);
            let level = s0 * 9.0 / 4.0;
            assert!((level - level.round()).abs() < 1e-9, "{s0}");
        }
    }
}
