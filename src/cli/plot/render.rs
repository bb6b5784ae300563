//! Drawing the figures of [`super::figures`] with `plotters`, to PNG and to
//! SVG, the same layout on both: a title, panels on a grid, axis labels with
//! units, a light grid, a legend in the emptiest corner of each panel, equal
//! scales where a panel asks for them, coloured lines and dots with their
//! colour bar beside the axes, texts in the data. Text is laid out with `ab_glyph` in
//! the DejaVu Sans font the `dejavu` crate embeds, so nothing is read from
//! the system (no fontconfig, no font files).

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::chart::SeriesAnno;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use super::figures::{ColorBar, Dash, Figure, Painted, Panel, Pen, Rgb};

const FONT: &str = "sans-serif";
const TITLE_SIZE: u32 = 30;
const PANEL_TITLE_SIZE: u32 = 24;
const DESC_SIZE: u32 = 22;
const TICK_SIZE: u32 = 18;
const LEGEND_SIZE: u32 = 18;
const MARGIN: u32 = 12;
const MARGIN_RIGHT: u32 = 36;
const X_LABEL_AREA: u32 = 64;
const Y_LABEL_AREA: u32 = 96;
const X_LABELS: usize = 12;
const Y_LABELS: usize = 8;
const NOTE_SIZE: u32 = 17;
/// Width of a colour bar with its labels (pixels).
const BAR_AREA: u32 = 150;

/// Registers the embedded font once (the text of every figure uses it).
pub fn register_fonts() -> Result<(), String> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        let normal = register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let bold = register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
        if normal.is_err() || bold.is_err() {
            result = Err("the embedded DejaVu Sans font cannot be loaded".to_string());
        }
    });
    result
}

/// The output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Formats {
    /// Write `NAME.png`.
    pub png: bool,
    /// Write `NAME.svg`.
    pub svg: bool,
}

/// Draws `fig` into `dir` in the formats asked for; returns the files written.
pub fn write(fig: &Figure, dir: &Path, formats: Formats) -> Result<Vec<PathBuf>, String> {
    let mut written = Vec::new();
    if formats.png {
        let path = dir.join(format!("{}.png", fig.name));
        let root = BitMapBackend::new(&path, fig.size).into_drawing_area();
        draw(&root, fig).map_err(|e| format!("{}: {e}", path.display()))?;
        root.present()
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        drop(root);
        written.push(path);
    }
    if formats.svg {
        let path = dir.join(format!("{}.svg", fig.name));
        let root = SVGBackend::new(&path, fig.size).into_drawing_area();
        draw(&root, fig).map_err(|e| format!("{}: {e}", path.display()))?;
        root.present()
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        drop(root);
        written.push(path);
    }
    Ok(written)
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The whole figure: background, title, the panels on their grid.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let chars = fig.title.chars().count().max(1) as f64;
    let fit = (f64::from(fig.size.0) - 40.0) / (0.62 * chars);
    let size = f64::from(TITLE_SIZE).min(fit).max(14.0);
    let body = root
        .margin(10, 0, 0, 0)
        .titled(&fig.title, (FONT, size, FontStyle::Bold))
        .map_err(err)?;
    let cells = body.split_evenly(fig.grid);
    let last_row = fig.grid.0.saturating_sub(1) * fig.grid.1;
    for (k, (cell, panel)) in cells.iter().zip(&fig.panels).enumerate() {
        if let Some(p) = panel {
            let show_x = fig.grid.1 > 1 || k >= last_row;
            draw_panel(cell, p, show_x)?;
        }
    }
    Ok(())
}

fn style(pen: &Pen) -> ShapeStyle {
    let (r, g, b) = pen.color;
    ShapeStyle {
        color: RGBColor(r, g, b).to_rgba(),
        filled: false,
        stroke_width: pen.width,
    }
}

/// The finite runs of `points`, each at least two points long.
fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    out.push(cur);
    out.retain(|s| s.len() >= 2);
    out
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The pieces of `points` to stroke as separate lines: the finite runs, with
/// points on the pixel of the point before left out, and cut where the line
/// turns back by more than 120 degrees on the page. (A wide stroke of a
/// path is a polygon with mitred joins: a repeated pixel or a turn back
/// makes `plotters` draw spikes far outside the line.)
fn pieces<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    points: &[(f64, f64)],
) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for seg in segments(points) {
        let mut cur: Vec<(f64, f64)> = Vec::new();
        let mut px: Vec<(i32, i32)> = Vec::new();
        for q in seg {
            let p = chart.backend_coord(&q);
            if px.last() == Some(&p) {
                continue;
            }
            if let [.., a, b] = px[..] {
                let (u, v) = (
                    (f64::from(b.0 - a.0), f64::from(b.1 - a.1)),
                    (f64::from(p.0 - b.0), f64::from(p.1 - b.1)),
                );
                let dot = u.0 * v.0 + u.1 * v.1;
                if dot < -0.5 * u.0.hypot(u.1) * v.0.hypot(v.1) {
                    let last = *cur.last().expect("a point");
                    out.push(std::mem::replace(&mut cur, vec![last]));
                    px = vec![b];
                }
            }
            cur.push(q);
            px.push(p);
        }
        out.push(cur);
    }
    out.retain(|s| s.len() >= 2);
    out
}

/// `(lo, hi)` of the finite values, `None` when there are none.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Widens `(lo, hi)` by `frac` of its span (by a unit-sized amount when flat).
fn pad((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let span = hi - lo;
    let d = if span > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        frac * span
    } else {
        0.1 * lo.abs().max(1.0)
    };
    (lo - d, hi + d)
}

/// The tick spacing `plotters` picks for at most `max` labels over `(lo, hi)`
/// (its `compute_f64_key_points`): the smallest of 1, 2, 5 times a power of
/// ten whose multiples inside the range are at most `max`.
fn tick_step(lo: f64, hi: f64, max: usize) -> f64 {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let span = hi - lo;
    if !(span > f64::EPSILON && span.is_finite()) || max == 0 {
        return 1.0;
    }
    let rem = |a: f64, b: f64| {
        let r = a - (a / b).floor() * b;
        if (r - b).abs() < f64::EPSILON {
            0.0
        } else {
            r
        }
    };
    let mut scale = 10f64.powf(span.log10().floor());
    if 1 + (span / scale).floor() as usize > max {
        scale *= 10.0;
    }
    for _ in 0..64 {
        let old = scale;
        for nxt in [2.0, 5.0, 10.0] {
            let step = old / nxt;
            let mut left = lo - rem(lo, step);
            if left < lo {
                left += step;
            }
            let right = hi - rem(hi, step);
            let points = 1.0 + (right - left) / step;
            if points.round() as usize > max {
                return scale;
            }
            scale = step;
        }
    }
    scale
}

/// Tick labels with as many decimals as the tick spacing needs.
fn ticks(lo: f64, hi: f64, max: usize) -> impl Fn(&f64) -> String {
    let step = tick_step(lo, hi, max);
    let decimals = (-(step.log10() + 1e-9).floor()).clamp(0.0, 8.0) as usize;
    move |v: &f64| {
        let s = format!("{v:.decimals$}");
        if s.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            s.trim_start_matches('-').to_string()
        } else {
            s
        }
    }
}

/// The legend's entries: `(count, longest label in characters)`.
fn legend_size(p: &Panel) -> (usize, usize) {
    let labels = p
        .curves
        .iter()
        .filter_map(|c| c.label.as_deref())
        .chain(p.keys.iter().map(|k| k.0.as_str()));
    labels.fold((0, 0), |(n, w), l| (n + 1, w.max(l.chars().count())))
}

/// Every point of the panel's curves and painted lines.
fn all_points(p: &Panel) -> impl Iterator<Item = &(f64, f64)> {
    p.curves
        .iter()
        .flat_map(|c| c.points.iter())
        .chain(p.painted.iter().flat_map(|c| c.points.iter()))
}

/// Where the legend goes: the corner whose legend-sized box over the data
/// range `r` (plotting area `px` pixels) holds the fewest points, and how
/// many it holds.
fn legend_corner(p: &Panel, r: [f64; 4], px: (u32, u32)) -> (SeriesLabelPosition, usize) {
    let (n, chars) = legend_size(p);
    let (bw, bh) = (
        (chars as f64 * 0.5 * LEGEND_SIZE as f64 + 50.0) / px.0.max(1) as f64,
        (n as f64 * 1.2 * LEGEND_SIZE as f64 + 30.0) / px.1.max(1) as f64,
    );
    let (w, h) = (r[1] - r[0], r[3] - r[2]);
    let boxes = [
        (SeriesLabelPosition::UpperRight, 1.0 - bw, 1.0 - bh),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - bh),
        (SeriesLabelPosition::LowerRight, 1.0 - bw, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
    ];
    let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
    for (pos, fx, fy) in boxes {
        let (x0, y0) = (r[0] + fx * w, r[2] + fy * h);
        let (x1, y1) = (x0 + bw * w, y0 + bh * h);
        let n = all_points(p)
            .filter(|(x, y)| *x >= x0 && *x <= x1 && *y >= y0 && *y <= y1)
            .count();
        if n < best.1 {
            best = (pos, n);
        }
    }
    best
}

/// Room above the data for the legend when every corner is taken: the
/// fraction of the plotting area's height to leave empty at the top.
fn headroom(p: &Panel, px: (u32, u32)) -> f64 {
    let (n, _) = legend_size(p);
    let bh = (n as f64 * 1.35 * LEGEND_SIZE as f64 + 50.0) / px.1.max(1) as f64;
    bh.min(0.6)
}

/// The data ranges of a panel `[x0, x1, y0, y1]` with the fraction `top` of
/// the height left empty above the data; equal scales use the pixel size
/// `(w, h)` of the plotting area.
fn ranges(p: &Panel, (w, h): (u32, u32), top: f64) -> [f64; 4] {
    let pts = || all_points(p);
    let (mut x, mut y) = match p.range {
        Some(r) => ((r[0], r[1]), (r[2], r[3])),
        None => {
            let x = extent(pts().map(|q| q.0)).unwrap_or((0.0, 1.0));
            let y = extent(pts().map(|q| q.1)).unwrap_or((0.0, 1.0));
            if p.equal_aspect {
                (pad(x, 0.04), pad(y, 0.04))
            } else {
                (pad(x, 0.0), pad(y, 0.06))
            }
        }
    };
    if let Some(yr) = p.y_range {
        y = yr;
    }
    if top > 0.0 {
        y.1 += (y.1 - y.0) * top / (1.0 - top);
    }
    if p.equal_aspect && w > 0 && h > 0 {
        let (sx, sy) = ((x.1 - x.0) / w as f64, (y.1 - y.0) / h as f64);
        if sx > sy {
            let extra = (sx * h as f64 - (y.1 - y.0)) / 2.0;
            y = (y.0 - extra, y.1 + extra);
        } else {
            let extra = (sy * w as f64 - (x.1 - x.0)) / 2.0;
            x = (x.0 - extra, x.1 + extra);
        }
    }
    [x.0, x.1, y.0, y.1]
}

/// One set of axes with its curves and legend.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    show_x_label: bool,
) -> Result<(), String> {
    let area = match &p.title {
        Some(t) => area
            .titled(t, (FONT, PANEL_TITLE_SIZE, FontStyle::Bold))
            .map_err(err)?,
        None => area.clone(),
    };
    let area = match &p.colorbar {
        Some(bar) => {
            let (aw, _) = area.dim_in_pixel();
            let (main, side) = area.split_horizontally(aw.saturating_sub(BAR_AREA));
            draw_colorbar(&side, bar)?;
            main
        }
        None => area,
    };
    let (aw, ah) = area.dim_in_pixel();
    let plot_w = aw.saturating_sub(MARGIN + MARGIN_RIGHT + Y_LABEL_AREA);
    let plot_h = ah.saturating_sub(2 * MARGIN + X_LABEL_AREA);
    let px = (plot_w, plot_h);
    let mut r = ranges(p, px, 0.0);
    let (n_legend, _) = legend_size(p);
    let mut corner = legend_corner(p, r, px);
    if n_legend > 0 && corner.1 > 0 {
        r = ranges(p, px, headroom(p, px));
        corner = legend_corner(p, r, px);
    }
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(r[0]..r[1], r[2]..r[3])
        .map_err(err)?;
    let fx = ticks(r[0], r[1], X_LABELS);
    let fy = ticks(r[2], r[3], Y_LABELS);
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(p.y_label.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_labels(X_LABELS)
        .y_labels(Y_LABELS)
        .max_light_lines(4)
        .label_style((FONT, TICK_SIZE))
        .axis_desc_style((FONT, DESC_SIZE))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238));
    if show_x_label {
        mesh.x_desc(p.x_label.as_str());
    }
    mesh.draw().map_err(err)?;
    let mut legend = false;
    for c in &p.curves {
        let st = style(&c.pen);
        for (k, seg) in pieces(&chart, &c.points).into_iter().enumerate() {
            let anno = match c.pen.dash {
                Dash::Solid => chart.draw_series(LineSeries::new(seg, st)),
                Dash::Dashed => chart.draw_series(DashedLineSeries::new(seg, 14, 8, st)),
                Dash::Dotted => chart.draw_series(DashedLineSeries::new(seg, 4, 5, st)),
            }
            .map_err(err)?;
            if let (0, Some(label)) = (k, &c.label) {
                legend = true;
                add_legend(anno, label, c.pen);
            }
        }
    }
    for line in &p.painted {
        draw_painted(&mut chart, line)?;
    }
    let note_style = TextStyle::from((FONT, NOTE_SIZE).into_font())
        .color(&RGBColor(60, 60, 60))
        .pos(Pos::new(HPos::Center, VPos::Center));
    chart
        .draw_series(
            p.notes
                .iter()
                .filter(|n| n.at.0.is_finite() && n.at.1.is_finite())
                .map(|n| Text::new(n.text.clone(), n.at, note_style.clone())),
        )
        .map_err(err)?;
    for (label, pen) in &p.keys {
        legend = true;
        let anno = chart
            .draw_series(LineSeries::new(Vec::<(f64, f64)>::new(), style(pen)))
            .map_err(err)?;
        add_legend(anno, label, *pen);
    }
    if legend {
        chart
            .configure_series_labels()
            .position(corner.0)
            .margin(12)
            .label_font((FONT, LEGEND_SIZE))
            .background_style(WHITE.mix(0.88))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

fn rgb((r, g, b): Rgb) -> RGBColor {
    RGBColor(r, g, b)
}

/// A line of coloured pieces (neighbouring pieces of one colour drawn as
/// one polyline), or coloured dots.
fn draw_painted<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    line: &Painted,
) -> Result<(), String> {
    let ok = |q: &(f64, f64)| q.0.is_finite() && q.1.is_finite();
    if line.dots {
        let dots = line
            .points
            .iter()
            .zip(&line.colors)
            .filter(|(q, _)| ok(q))
            .map(|(q, c)| Circle::new(*q, line.width, rgb(*c).filled()));
        chart.draw_series(dots).map_err(err)?;
        return Ok(());
    }
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut color: Option<Rgb> = None;
    let mut flush = |run: &mut Vec<(f64, f64)>, color: Option<Rgb>| -> Result<(), String> {
        if let (Some(c), true) = (color, run.len() >= 2) {
            let st = ShapeStyle {
                color: rgb(c).to_rgba(),
                filled: false,
                stroke_width: line.width,
            };
            for piece in pieces(chart, run) {
                chart.draw_series(LineSeries::new(piece, st)).map_err(err)?;
            }
        }
        run.clear();
        Ok(())
    };
    for (k, c) in line.colors.iter().enumerate() {
        let (Some(a), Some(b)) = (line.points.get(k), line.points.get(k + 1)) else {
            break;
        };
        if !(ok(a) && ok(b)) {
            flush(&mut run, color)?;
            continue;
        }
        if color != Some(*c) || run.last() != Some(a) {
            flush(&mut run, color)?;
            color = Some(*c);
            run.push(*a);
        }
        run.push(*b);
    }
    flush(&mut run, color)
}

/// A vertical colour bar with its scale and label, aligned with the axes
/// beside it.
fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bar: &ColorBar,
) -> Result<(), String> {
    let (lo, hi) = if bar.range.1 > bar.range.0 {
        bar.range
    } else {
        pad(bar.range, 0.0)
    };
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_left(0)
        .margin_right(8)
        .x_label_area_size(X_LABEL_AREA)
        .right_y_label_area_size(BAR_AREA - 70)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    let fy = ticks(lo, hi, Y_LABELS);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_labels(Y_LABELS)
        .y_label_formatter(&fy)
        .y_desc(bar.label.as_str())
        .label_style((FONT, TICK_SIZE))
        .axis_desc_style((FONT, DESC_SIZE))
        .draw()
        .map_err(err)?;
    let n = 128;
    chart
        .draw_series((0..n).map(|k| {
            let (y0, y1) = (
                lo + (hi - lo) * k as f64 / n as f64,
                lo + (hi - lo) * (k + 1) as f64 / n as f64,
            );
            let c = bar.scale.color(0.5 * (y0 + y1), (lo, hi));
            Rectangle::new([(0.0, y0), (1.0, y1)], rgb(c).filled())
        }))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(0.0, lo), (1.0, hi)],
            RGBColor(120, 120, 120).stroke_width(1),
        )))
        .map_err(err)?;
    Ok(())
}

fn add_legend<DB: DrawingBackend>(anno: &mut SeriesAnno<'_, DB>, label: &str, pen: Pen) {
    let st = style(&pen);
    let anno = anno.label(label);
    match pen.dash {
        Dash::Solid => {
            anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], st));
        }
        Dash::Dashed => {
            anno.legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 28, y)], 8, 5, st));
        }
        Dash::Dotted => {
            anno.legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 28, y)], 3, 4, st));
        }
    }
}
