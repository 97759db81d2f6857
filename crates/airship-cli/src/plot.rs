//! SVG figures (plotters, SVG backend, the bundled DejaVu Sans for text layout).

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A palette that survives greyscale printing and colour blindness (Okabe & Ito).
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];
/// Reference / command lines.
pub const GREY: RGBColor = RGBColor(90, 90, 90);

/// One line.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points (t, y).
    pub xy: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Dashed (commands, references).
    pub dashed: bool,
}

/// A shaded band between two curves on the same x grid.
pub struct Band {
    /// Legend text.
    pub label: String,
    /// x grid.
    pub x: Vec<f64>,
    /// Lower curve.
    pub lo: Vec<f64>,
    /// Upper curve.
    pub hi: Vec<f64>,
    /// Colour.
    pub color: RGBColor,
    /// Fill opacity.
    pub alpha: f64,
}

/// One stacked panel.
#[derive(Default)]
pub struct Panel {
    /// y-axis label: the quantity in words, then its unit in brackets.
    pub y_label: String,
    /// The x axis counts something (realizations): ticks only at integers.
    pub x_integer: bool,
    /// The x axis numbers categories 1, 2, ...: under tick k, `x_names[k - 1]` instead of the
    /// number, written upright (cut at [`NAME_CHARS`]).
    pub x_names: Vec<String>,
    /// A margin of [`X_MARGIN`] of the span on each side of the data's x range: for an axis of
    /// values (a distribution), where a curve at the edge would hide under the frame. Time
    /// and counting axes start and end with the data.
    pub x_margin: bool,
    /// Bands, drawn first.
    pub bands: Vec<Band>,
    /// Lines.
    pub series: Vec<Series>,
    /// Point clouds (each point a dot, none dropped; `dashed` is ignored).
    pub scatter: Vec<Series>,
}

/// A figure: the file it is written to, the sentence under it in the report, its SVG text.
pub struct Figure {
    /// File name, e.g. `fig11_position.svg`.
    pub file: String,
    /// One sentence saying what the figure shows.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

/// The margin of a [`Panel::x_margin`] axis on each side, a fraction of the data's span.
pub const X_MARGIN: f64 = 0.04;

/// Tick text for an axis spanning `[y0, y1]`: scientific notation where plain decimals would
/// show nothing or too many digits (magnitudes below 1e-2 or from 1e6; an air pressure of
/// 101 325 Pa reads in plain digits), enough decimals to tell ticks apart on a
/// narrow range around a large value, and no more (a tick at 0.6 reads "0.6", not the
/// shortest round trip of the float plotters computed, "0.6000000000000001").
fn tick_format(y0: f64, y1: f64) -> impl Fn(&f64) -> String {
    let mag = y0.abs().max(y1.abs());
    let span = (y1 - y0).abs();
    let sci = mag > 0.0 && !(1e-2..1e6).contains(&mag);
    let decimals = if span > 0.0 { ((-span.log10()).ceil() as i64 + 1).clamp(0, 12) as usize } else { 2 };
    move |y: &f64| {
        // a tick a rounding error away from zero is zero
        if y.abs() <= 1e-9 * span {
            "0".to_string()
        } else if sci {
            format!("{y:.2e}")
        } else {
            format!("{y:.decimals$}")
        }
    }
}

/// Tick text for an x axis spanning `[x0, x1]`: as [`tick_format`], and on a counting axis
/// only integers are labelled, by their name where the panel names them ([`Panel::x_names`]).
fn x_tick_format<'a>(panel: &'a Panel, x0: f64, x1: f64) -> impl Fn(&f64) -> String + 'a {
    let plain = tick_format(x0, x1);
    move |x: &f64| {
        let k = x.round();
        if !panel.x_integer && panel.x_names.is_empty() {
            plain(x)
        } else if (x - k).abs() >= 1e-9 {
            String::new()
        } else if let Some(name) = (k >= 1.0).then(|| panel.x_names.get(k as usize - 1)).flatten() {
            shortened(name, NAME_CHARS)
        } else {
            format!("{k:.0}")
        }
    }
}

/// Most characters of a category's name on the axis (written upright, one under each tick).
pub const NAME_CHARS: usize = 28;

/// Height of a panel's x-label area, px: one line of numbers, or the longest name upright
/// (about 5 px a character at the labels' font).
fn x_label_area_px(panel: &Panel) -> u32 {
    let longest = panel.x_names.iter().map(|n| n.chars().count().min(NAME_CHARS)).max();
    longest.map_or(36, |c| 36 + 5 * c as u32)
}

/// `name` in at most `chars` characters: cut, with an ellipsis as its last, where longer.
fn shortened(name: &str, chars: usize) -> String {
    if name.chars().count() <= chars {
        name.to_string()
    } else {
        name.chars().take(chars.saturating_sub(1)).chain(std::iter::once('…')).collect()
    }
}

/// The corner of the panel whose legend box (about a third of the width, `rows` lines high)
/// covers the fewest data points.
fn legend_corner(xs: (f64, f64), ys: (f64, f64), drawn: &Drawn, rows: usize) -> SeriesLabelPosition {
    let (w, h) = ((xs.1 - xs.0) * 0.34, (ys.1 - ys.0) * (0.06 + 0.075 * rows as f64).min(0.9));
    let corners = [
        (SeriesLabelPosition::UpperRight, xs.1 - w, xs.1, ys.1 - h, ys.1),
        (SeriesLabelPosition::UpperLeft, xs.0, xs.0 + w, ys.1 - h, ys.1),
        (SeriesLabelPosition::LowerRight, xs.1 - w, xs.1, ys.0, ys.0 + h),
        (SeriesLabelPosition::LowerLeft, xs.0, xs.0 + w, ys.0, ys.0 + h),
    ];
    let points = || drawn.points();
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, x0, x1, y0, y1) in corners {
        let covered = points().filter(|&(x, y)| x >= x0 && x <= x1 && y >= y0 && y <= y1).count();
        if covered < best.0 {
            best = (covered, pos);
        }
    }
    best.1
}

/// The opacity a dashed line is drawn with, which no other element has: [`figure`] gives the
/// polylines that carry it full opacity and [`DASH_PATTERN`].
const DASH_MARK: f64 = 0.999;

/// A dashed line's dashes and gaps, px.
const DASH_PATTERN: &str = "6 4";

/// Width of a figure, px (the plotting area is about 770 px of it).
const WIDTH_PX: u32 = 900;
/// Columns a curve is decimated to: at least one per pixel of the plotting area.
const COLUMNS: usize = 800;

/// The indices of `(x[i], y[i])` to keep so that a line through them looks the same at
/// `columns` pixel columns over `[x0, x1]`: in each column, the points of least and greatest
/// `y` (in their order along the curve), so a spike of one sample survives; the first and last
/// points always. Curves of at most `2 columns` points are kept whole.
pub fn decimate(x: &[f64], y: &[f64], x0: f64, x1: f64, columns: usize) -> Vec<usize> {
    let n = x.len().min(y.len());
    if n <= 2 * columns {
        return (0..n).collect();
    }
    let scale = columns as f64 / (x1 - x0).max(f64::MIN_POSITIVE);
    let column = |i: usize| (((x[i] - x0) * scale).floor().max(0.0) as usize).min(columns - 1);
    let mut keep = Vec::with_capacity(2 * columns + 2);
    let mut i = 0;
    while i < n {
        let c = column(i);
        let (mut lo, mut hi) = (i, i);
        let mut j = i + 1;
        while j < n && column(j) == c {
            if y[j] < y[lo] {
                lo = j;
            }
            if y[j] > y[hi] {
                hi = j;
            }
            j += 1;
        }
        keep.push(lo.min(hi));
        if hi != lo {
            keep.push(lo.max(hi));
        }
        i = j;
    }
    if keep.first() != Some(&0) {
        keep.insert(0, 0);
    }
    if keep.last() != Some(&(n - 1)) {
        keep.push(n - 1);
    }
    keep
}

/// What is drawn of a panel: each band's outline (upper edge, then the lower one reversed)
/// and each line's points, all decimated to [`COLUMNS`] columns ([`decimate`]).
struct Drawn {
    outlines: Vec<Vec<(f64, f64)>>,
    lines: Vec<Vec<(f64, f64)>>,
}

impl Drawn {
    fn of(panel: &Panel, x0: f64, x1: f64) -> Drawn {
        let pick = |x: &[f64], y: &[f64]| decimate(x, y, x0, x1, COLUMNS).into_iter().map(|i| (x[i], y[i])).collect::<Vec<_>>();
        Drawn {
            outlines: panel
                .bands
                .iter()
                .map(|b| {
                    let mut outline = pick(&b.x, &b.hi);
                    outline.extend(pick(&b.x, &b.lo).into_iter().rev());
                    outline
                })
                .collect(),
            lines: panel
                .series
                .iter()
                .map(|s| {
                    let (x, y): (Vec<f64>, Vec<f64>) = s.xy.iter().copied().unzip();
                    pick(&x, &y)
                })
                .collect(),
        }
    }

    fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.outlines.iter().chain(&self.lines).flatten().copied()
    }
}

/// Renders panels stacked vertically under a title and returns the SVG text. Curves are
/// decimated to the figure's pixel columns ([`decimate`]) before they are drawn.
pub fn figure(title: &str, x_label: &str, panels: &[Panel]) -> Result<String> {
    register_font();
    // panels split the height evenly: each gets the tallest label area's extra
    let extra = panels.iter().map(x_label_area_px).max().unwrap_or(36) - 36;
    let h = 60 + (230 + extra) * panels.len() as u32;
    let mut svg = String::new();
    {
        // the whole canvas, in the backend's pixels (where category names are written)
        let canvas = SVGBackend::with_string(&mut svg, (WIDTH_PX, h)).into_drawing_area();
        canvas.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let root = canvas.titled(title, ("sans-serif", 22)).map_err(|e| anyhow!("{e:?}"))?;
        let areas = root.split_evenly((panels.len(), 1));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            let mut xs = panel
                .series
                .iter()
                .chain(&panel.scatter)
                .flat_map(|s| s.xy.iter().map(|p| p.0))
                .chain(panel.bands.iter().flat_map(|b| b.x.iter().copied()));
            let first = xs.next().unwrap_or(0.0);
            let (mut x0, mut x1) = xs.fold((first, first), |(a, b), x| (a.min(x), b.max(x)));
            if panel.x_margin {
                let m = ((x1 - x0) * X_MARGIN).max(1e-9 * x1.abs().max(1.0));
                (x0, x1) = (x0 - m, x1 + m);
            }
            let drawn = Drawn::of(panel, x0, x1);
            let ys: Vec<f64> = panel
                .series
                .iter()
                .chain(&panel.scatter)
                .flat_map(|s| s.xy.iter().map(|p| p.1))
                .chain(panel.bands.iter().flat_map(|b| b.lo.iter().chain(b.hi.iter()).copied()))
                .filter(|y| y.is_finite())
                .collect();
            let (mut y0, mut y1) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
            if !y0.is_finite() {
                (y0, y1) = (-1.0, 1.0);
            }
            let pad = ((y1 - y0) * 0.08).max(1e-9 * y1.abs().max(1.0)).max(1e-12);
            let (y0, y1) = (y0 - pad, y1 + pad);
            let x1 = x1.max(x0 + 1e-9);
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .margin_right(28)
                .x_label_area_size(x_label_area_px(panel))
                .y_label_area_size(90)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| anyhow!("{e:?}"))?;
            let y_fmt = tick_format(y0, y1);
            let x_fmt = x_tick_format(panel, x0, x1);
            let named = !panel.x_names.is_empty();
            let x_ticks = if named {
                // one tick a category
                panel.x_names.len() + 1
            } else if panel.x_integer {
                ((x1 - x0).round() as usize + 1).clamp(2, 11)
            } else {
                10
            };
            let blank = |_: &f64| String::new();
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(panel.y_label.as_str())
                .x_labels(x_ticks)
                .x_label_formatter(if named { &blank } else { &x_fmt })
                .y_label_formatter(&y_fmt)
                .label_style(("sans-serif", 13))
                .light_line_style(RGBColor(235, 235, 235))
                .max_light_lines(4)
                .draw()
                .map_err(|e| anyhow!("{e:?}"))?;
            if named {
                // upright, reading upwards, hanging from just under the axis (plotters centres
                // a tick's text on its tick, which would put half of an upright name in the panel)
                let upright = ("sans-serif", 13).into_font().transform(FontTransform::Rotate270);
                let style = TextStyle::from(upright).pos(Pos::new(HPos::Right, VPos::Center));
                for k in 1..=panel.x_names.len() {
                    let (px, py) = chart.backend_coord(&(k as f64, y0));
                    canvas.draw(&Text::new(x_fmt(&(k as f64)), (px, py + 8), style.clone())).map_err(|e| anyhow!("{e:?}"))?;
                }
            }
            for (b, poly) in panel.bands.iter().zip(&drawn.outlines) {
                let c = b.color;
                let anno = chart
                    .draw_series(std::iter::once(Polygon::new(poly.clone(), c.mix(b.alpha).filled())))
                    .map_err(|e| anyhow!("{e:?}"))?;
                if !b.label.is_empty() {
                    anno.label(b.label.as_str()).legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], c.mix(0.4).filled()));
                }
            }
            for (s, xy) in panel.series.iter().zip(&drawn.lines) {
                let c = s.color;
                // a dashed line is one polyline marked by its opacity, dashed by the SVG itself
                // below (plotters draws each dash as an element of its own: 267 in Fig. 6)
                let (color, stroke_width) = if s.dashed { (c.mix(DASH_MARK), 1) } else { (c.to_rgba(), 2) };
                let style = ShapeStyle { color, filled: false, stroke_width };
                let anno = chart.draw_series(LineSeries::new(xy.iter().copied(), style)).map_err(|e| anyhow!("{e:?}"))?;
                if !s.label.is_empty() {
                    let dashed = s.dashed;
                    anno.label(s.label.as_str()).legend(move |(x, y)| {
                        // the swatch is drawn as the line is: two dashes for a dashed line, one
                        // stroke (drawn twice) for a solid one
                        let (a, b, st) = if dashed { ((0, 6), (10, 16), c.stroke_width(1)) } else { ((0, 16), (0, 16), c.stroke_width(2)) };
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(a.0, 0), (a.1, 0)], st)
                            + PathElement::new(vec![(b.0, 0), (b.1, 0)], st)
                    });
                }
            }
            for s in &panel.scatter {
                let c = s.color;
                let dots = s.xy.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|&p| Circle::new(p, 2, c.mix(0.55).filled()));
                let anno = chart.draw_series(dots).map_err(|e| anyhow!("{e:?}"))?;
                if !s.label.is_empty() {
                    anno.label(s.label.as_str()).legend(move |(x, y)| Circle::new((x + 8, y), 3, c.filled()));
                }
            }
            let rows = panel.bands.iter().filter(|b| !b.label.is_empty()).count()
                + panel.series.iter().chain(&panel.scatter).filter(|s| !s.label.is_empty()).count();
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200))
                .label_font(("sans-serif", 12))
                .position(legend_corner((x0, x1), (y0, y1), &drawn, rows))
                .draw()
                .map_err(|e| anyhow!("{e:?}"))?;
        }
        root.present().map_err(|e| anyhow!("{e:?}"))?;
    }
    Ok(svg.replace(&format!("opacity=\"{DASH_MARK}\""), &format!("opacity=\"1\" stroke-dasharray=\"{DASH_PATTERN}\"")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_read_as_numbers_a_person_expects() {
        // a counting axis: integers only, no "2.5 realizations"
        let counting = Panel { x_integer: true, ..Default::default() };
        let x = x_tick_format(&counting, 0.0, 10.0);
        assert_eq!((x(&3.0), x(&2.5), x(&10.0)), ("3".into(), String::new(), "10".into()));
        // a yaw torque of 1e-4 N m: scientific, not "0.000"
        let y = tick_format(-3e-4, 3e-4);
        assert_eq!(y(&2e-4), "2.00e-4");
        // a rounding error away from zero reads as zero
        assert_eq!(y(&-4.7e-19), "0");
        // 5 m +- 3 micrometres: enough decimals to tell the ticks apart
        let y = tick_format(5.0 - 3e-6, 5.0 + 3e-6);
        assert_ne!(y(&(5.0 + 2e-6)), y(&(5.0 - 2e-6)));
        // ordinary ranges: plain decimals
        assert_eq!(tick_format(0.0, 60.0)(&40.0), "40");
        // an air pressure in plain digits, not 1.05e5 beside 9.90e4
        assert_eq!(tick_format(98_900.0, 105_100.0)(&99_000.0), "99000");
        // the float plotters computes for a tick is not its text: 0.6, not 0.6000000000000001
        let values = Panel::default();
        assert_eq!(x_tick_format(&values, 0.0, 1.0)(&(0.2 + 0.4)), "0.6");
        assert_eq!(x_tick_format(&values, -1.0, 0.0)(&(-1.0 + 0.6)), "-0.4");
    }

    /// Named categories: each integer tick reads its category's name, written upright and cut
    /// with an ellipsis beyond [`NAME_CHARS`], and a figure of twelve of them labels every one.
    #[test]
    fn categories_are_named_on_the_axis() {
        let long = "an_input_with_a_name_longer_than_any_axis_has_room_for".to_string();
        let panel = Panel { x_integer: true, x_names: vec!["density".into(), long], ..Default::default() };
        let x = x_tick_format(&panel, 0.5, 3.5);
        let cut = x(&2.0);
        assert_eq!((x(&1.0).as_str(), x(&1.5).as_str(), x(&3.0).as_str()), ("density", "", "3"));
        assert!(cut.chars().count() == NAME_CHARS && cut.starts_with("an_input_with") && cut.ends_with('…'), "{cut}");
        // the label area grows with the longest name (upright), up to the cut
        assert_eq!(x_label_area_px(&Panel::default()), 36);
        assert_eq!(x_label_area_px(&panel), 36 + 5 * NAME_CHARS as u32);
        // drawn: every category's tick is there
        let bars = (0..12).map(|g| Band {
            label: String::new(),
            x: vec![g as f64 + 0.7, g as f64 + 1.3],
            lo: vec![0.0; 2],
            hi: vec![0.5; 2],
            color: GREY,
            alpha: 0.7,
        });
        let few_names: Vec<String> = (1..=12).map(|k| format!("in{k}")).collect();
        let drawn = Panel { x_integer: true, x_names: few_names.clone(), bands: bars.collect(), ..Default::default() };
        let svg = figure("t", "input", &[drawn]).unwrap();
        for name in &few_names {
            assert!(svg.contains(&format!(">\n{name}\n</text>")), "{name} is not on the axis");
        }
    }

    #[test]
    fn the_legend_goes_where_the_data_is_not() {
        // a line rising from lower left to upper right leaves the upper-left corner empty
        let rising: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64, i as f64)).collect();
        let p = Panel { series: vec![Series { label: "a".into(), xy: rising, color: GREY, dashed: false }], ..Default::default() };
        assert!(matches!(legend_corner((0.0, 100.0), (0.0, 100.0), &Drawn::of(&p, 0.0, 100.0), 1), SeriesLabelPosition::UpperLeft));
        // a line along the top: a lower corner
        let top: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64, 95.0)).collect();
        let p = Panel { series: vec![Series { label: "a".into(), xy: top, color: GREY, dashed: false }], ..Default::default() };
        assert!(matches!(legend_corner((0.0, 100.0), (0.0, 100.0), &Drawn::of(&p, 0.0, 100.0), 1), SeriesLabelPosition::LowerRight));
    }

    /// The points of every `<polyline>` of an SVG, as (x, y) pairs.
    fn polylines(svg: &str) -> Vec<Vec<(i64, i64)>> {
        svg.split("<polyline")
            .skip(1)
            .filter_map(|p| {
                let pts = p.split("points=\"").nth(1)?.split('"').next()?;
                Some(
                    pts.split_whitespace()
                        .filter_map(|xy| {
                            let (x, y) = xy.split_once(',')?;
                            Some((x.parse::<f64>().ok()? as i64, y.parse::<f64>().ok()? as i64))
                        })
                        .collect(),
                )
            })
            .collect()
    }

    /// Decimation keeps a one-sample spike and every column's extremes: at each of the columns,
    /// the kept points' least and greatest y equal those of all the points in the column.
    #[test]
    fn decimation_keeps_every_column_extremes() {
        let n = 6001;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (3.0 * t).sin() + 0.1 * (40.0 * t).cos()).collect();
        y[3217] = 9.0; // one sample
        y[4000] = -7.0;
        let keep = decimate(&x, &y, 0.0, 60.0, 800);
        assert!(keep.len() <= 1602 && keep.len() >= 800, "{}", keep.len());
        assert!(keep.contains(&3217) && keep.contains(&4000) && keep[0] == 0 && *keep.last().unwrap() == n - 1);
        assert!(keep.windows(2).all(|w| w[0] < w[1]));
        let col = |t: f64| ((t * (800.0 / 60.0)).floor() as usize).min(799);
        for c in 0..800 {
            let all: Vec<f64> = (0..n).filter(|&i| col(x[i]) == c).map(|i| y[i]).collect();
            let kept: Vec<f64> = keep.iter().filter(|&&i| col(x[i]) == c).map(|&i| y[i]).collect();
            let ext = |v: &[f64]| (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max));
            assert_eq!(ext(&all), ext(&kept), "column {c}");
        }
        // short curves are kept whole
        assert_eq!(decimate(&x[..100], &y[..100], 0.0, 1.0, 800).len(), 100);
    }

    /// An ECDF whose flights all have the same value is a vertical line at that value: with
    /// the margin it stands inside the frame, not on it.
    #[test]
    fn a_margin_keeps_a_curve_at_the_edge_off_the_frame() {
        let xy = vec![(0.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
        let panel = |x_margin| Panel {
            y_label: "fraction [-]".into(),
            series: vec![Series { label: "ECDF".into(), xy: xy.clone(), color: GREY, dashed: false }],
            x_margin,
            ..Default::default()
        };
        // the curve is the polyline of 3 points; its first x against the leftmost long vertical
        // line (the frame's edge or the first grid line; tick marks are short)
        let gap = |svg: &str| {
            let lines = polylines(svg);
            let curve = lines.iter().find(|p| p.len() == 3 && p[0].0 == p[1].0).expect("the ECDF").clone();
            let long_vertical = |p: &&Vec<(i64, i64)>| p.len() == 2 && p[0].0 == p[1].0 && (p[0].1 - p[1].1).abs() > 50;
            let left = lines.iter().filter(long_vertical).map(|p| p[0].0).min().expect("the frame");
            curve[0].0 - left
        };
        assert!(gap(&figure("t", "value [-]", &[panel(false)]).unwrap()) <= 1, "on the frame, give or take a pixel");
        assert!(gap(&figure("t", "value [-]", &[panel(true)]).unwrap()) >= 10);
    }

    #[test]
    fn a_dashed_line_has_a_dashed_legend_swatch() {
        // a steep line: none of its own dashes is horizontal
        let xy: Vec<(f64, f64)> = (0..50).map(|i| (i as f64, 10.0 * i as f64)).collect();
        let panel = |dashed| Panel {
            y_label: "signal [m]".into(),
            series: vec![Series { label: "command".into(), xy: xy.clone(), color: GREY, dashed }],
            ..Default::default()
        };
        let short = |svg: &str| polylines(svg).iter().filter(|p| p.len() == 2 && p[0].1 == p[1].1 && (p[1].0 - p[0].0) == 6).count();
        // the legend swatch of a dashed line: two 6-px dashes on one row; of a solid line: none
        let dashed = figure("t", "time [s]", &[panel(true)]).unwrap();
        assert_eq!(short(&dashed), 2);
        assert_eq!(short(&figure("t", "time [s]", &[panel(false)]).unwrap()), 0);
        // the line itself: one polyline of all its points, dashed by the SVG, and no element is
        // left with the marking opacity
        let line: Vec<&str> = dashed.split("<polyline").filter(|p| p.contains("stroke-dasharray=\"6 4\"")).collect();
        assert_eq!(line.len(), 1);
        assert_eq!(line[0].split("points=\"").nth(1).unwrap().split('"').next().unwrap().split_whitespace().count(), 50);
        assert!(!dashed.contains(&format!("opacity=\"{DASH_MARK}\"")));
    }
}
