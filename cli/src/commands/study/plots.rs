//! Figures: a small model (panels of named series) rendered by plotters to SVG and PNG.
//! The PNG text uses the DejaVu Sans font shipped in `cli/assets` (a fresh machine may have none).

use crate::CliError;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Palette index.
    pub color: usize,
    pub dashed: bool,
}

#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    /// A categorical y axis: category k (1-based) at y = k, labelled by its name.
    pub categories: Vec<String>,
    pub series: Vec<Series>,
}

impl Panel {
    fn has_data(&self) -> bool {
        self.series
            .iter()
            .any(|s| s.points.iter().any(|q| q.0.is_finite() && q.1.is_finite()))
    }
}

/// A figure: panels stacked in one column (legible at a phone's or an 800 px window's width).
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem.
    pub name: String,
    pub title: String,
    /// How to read figures of this kind and what to look at: each sentence said once per
    /// report page for all the figures that share it.
    pub guide: Vec<String>,
    /// What only this figure needs said (the panels left out), or nothing.
    pub caption: String,
    pub panels: Vec<Panel>,
}

impl Figure {
    /// A figure of the panels that have data; the caption names the ones left out.
    pub fn new(
        name: impl Into<String>,
        title: impl Into<String>,
        guide: impl Into<String>,
        panels: Vec<Panel>,
    ) -> Self {
        let (panels, empty): (Vec<Panel>, Vec<Panel>) = panels.into_iter().partition(Panel::has_data);
        let caption = if empty.is_empty() {
            String::new()
        } else {
            let names: Vec<&str> = empty.iter().map(|p| p.title.as_str()).collect();
            format!("Not drawn (no data to show): {}.", names.join(", "))
        };
        Figure {
            name: name.into(),
            title: title.into(),
            guide: vec![guide.into()],
            caption,
            panels,
        }
    }
}

/// Okabe–Ito: distinguishable with every common colour-vision deficiency.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(230, 159, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(140, 140, 140),
];

/// Width [px] of the legend column beside each panel.
const LEGEND_WIDTH: u32 = 230;
/// Width [px] of one panel with its legend: shown unscaled in an 800 px window, so the
/// smallest text ([`SMALL_TEXT`]) stays that size on screen.
const WIDTH: u32 = 740;
/// Height [px] of one panel.
const PANEL_HEIGHT: u32 = 340;
/// The smallest text of a figure: tick labels and legend entries (plotters writes 0.806 of
/// it as the SVG font size: 12.1 px).
const SMALL_TEXT: u32 = 15;

/// The ticks of one axis: where (chosen here, not by the plotting library) and how they
/// read: one notation per axis, and just enough digits that neighbouring ticks differ.
#[derive(Debug, Clone)]
struct Ticks {
    points: Vec<f64>,
    log: bool,
    sci: bool,
    digits: usize,
}

impl Ticks {
    /// At most about seven ticks at multiples of a 1-2-5 step inside [lo, hi].
    fn linear(lo: f64, hi: f64) -> Self {
        let raw = ((hi - lo) / 7.0).abs().max(f64::MIN_POSITIVE);
        let p = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * p)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * p);
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        let points: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();
        let scale = lo.abs().max(hi.abs());
        let sci = !(1e-3..1e4).contains(&scale);
        let digits = if sci {
            (scale / step).log10().ceil().clamp(0.0, 8.0) as usize
        } else {
            (-step.log10()).ceil().clamp(0.0, 10.0) as usize
        };
        Ticks {
            points,
            log: false,
            sci,
            digits,
        }
    }

    /// Every decade of [lo, hi] (both ends are decades, see [`range`]).
    fn decades(lo: f64, hi: f64) -> Self {
        let (a, b) = (lo.log10().round() as i32, hi.log10().round() as i32);
        Ticks {
            points: (a..=b).map(|k| 10f64.powi(k)).collect(),
            log: true,
            sci: lo < 1e-3 || hi >= 1e5,
            digits: 0,
        }
    }

    /// At the whole positions 1..=n of n categories.
    fn categories(n: usize) -> Self {
        Ticks {
            points: (1..=n).map(|k| k as f64).collect(),
            log: false,
            sci: false,
            digits: 0,
        }
    }

    fn label(&self, v: f64) -> String {
        let trim = |t: String| -> String {
            match t.split_once('e') {
                Some((m, e)) if m.contains('.') => {
                    format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
                }
                Some(_) => t,
                None if t.contains('.') => t.trim_end_matches('0').trim_end_matches('.').to_string(),
                None => t,
            }
        };
        let text = match (self.log, self.sci) {
            (true, true) => format!("{:e}", 10f64.powi(v.log10().round() as i32)),
            (true, false) => format!("{}", 10f64.powi(v.log10().round() as i32)),
            (false, true) => trim(format!("{v:.*e}", self.digits)),
            (false, false) => trim(format!("{v:.*}", self.digits)),
        };
        if v == 0.0 || matches!(text.as_str(), "-0" | "0e0" | "-0e0") {
            "0".into()
        } else {
            text
        }
    }
}

/// An axis whose ticks are the given points (the library's own choice can repeat a label or
/// leave an end without one).
struct Fixed<R> {
    inner: R,
    points: Vec<f64>,
}

impl<R: Ranged<ValueType = f64>> Ranged for Fixed<R> {
    type ValueType = f64;
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(v, limit)
    }
    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.points.clone()
        }
    }
}

/// A categorical axis label: the name at a whole position in 1..=n, nothing elsewhere.
fn category(names: &[String], v: f64) -> String {
    let k = v.round();
    if (v - k).abs() < 1e-6 && k >= 1.0 {
        names.get(k as usize - 1).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

static FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

/// Registers the shipped font for the PNG backend (once).
pub fn register_font() -> Result<(), CliError> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let loaded = DONE.get_or_init(|| plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if *loaded {
        Ok(())
    } else {
        Err(CliError::Figure {
            figure: "every figure".into(),
            message: "the shipped font cli/assets/DejaVuSans.ttf could not be loaded".into(),
        })
    }
}

fn range(v: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && (!log || *x > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    if !lo.is_finite() {
        return if log { (1.0, 10.0) } else { (-1.0, 1.0) };
    }
    if log {
        // Whole decades, so that both ends carry a tick label.
        let lo = 10f64.powf(lo.log10().floor());
        let hi = 10f64.powf(hi.max(lo * 10.0).log10().ceil());
        return (lo, hi);
    }
    // A flat curve gets a visible band around it, not a sliver of round-off.
    let pad = if hi - lo <= 1e-6 * hi.abs().max(1.0) {
        (0.05 * hi.abs()).max(1.0)
    } else {
        (hi - lo) * 0.06
    };
    (lo - pad, hi + pad)
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let xs = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0));
    let ys = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1));
    let (x0, x1) = range(xs, p.log_x);
    let (y0, y1) = if p.categories.is_empty() {
        range(ys, false)
    } else {
        (0.5, p.categories.len() as f64 + 0.5)
    };
    let x_ticks = if p.log_x {
        Ticks::decades(x0, x1)
    } else {
        Ticks::linear(x0, x1)
    };
    let y_ticks = if p.categories.is_empty() {
        Ticks::linear(y0, y1)
    } else {
        Ticks::categories(p.categories.len())
    };
    // The legend beside the plot, never over the data.
    let named: Vec<&Series> = p.series.iter().filter(|s| !s.name.is_empty()).collect();
    let legend = if named.is_empty() { 0 } else { LEGEND_WIDTH };
    let (plot_area, legend_area) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(legend));
    let mut b = ChartBuilder::on(&plot_area);
    let y_area = if p.categories.is_empty() {
        70
    } else {
        // The longest name at about 0.6 em per character.
        let longest = p.categories.iter().map(|c| c.chars().count()).max().unwrap_or(0) as u32;
        (longest * SMALL_TEXT * 6 / 10 + 16).clamp(70, 200)
    };
    b.caption(&p.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(42)
        .y_label_area_size(y_area);
    // A line breaks where a point is missing (not finite): it never bridges a gap.
    let lines = |s: &Series| -> Vec<Vec<(f64, f64)>> {
        s.points
            .split(|q| !(q.0.is_finite() && q.1.is_finite()))
            .filter(|run| !run.is_empty())
            .map(<[(f64, f64)]>::to_vec)
            .collect()
    };
    let y_label = |v: &f64| {
        if p.categories.is_empty() {
            y_ticks.label(*v)
        } else {
            category(&p.categories, *v)
        }
    };

    // The same drawing on a logarithmic or a linear x axis (different coordinate types).
    macro_rules! fill {
        ($chart:expr, $xfmt:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(&p.x_label)
                .y_desc(&p.y_label)
                .x_label_formatter(&$xfmt)
                .y_label_formatter(&y_label)
                .label_style(("sans-serif", SMALL_TEXT))
                .axis_desc_style(("sans-serif", 16))
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            for s in &p.series {
                let style = PALETTE[s.color % PALETTE.len()].stroke_width(2);
                for run in lines(s) {
                    if s.dashed {
                        chart.draw_series(DashedLineSeries::new(run, 7, 5, style))?;
                    } else {
                        chart.draw_series(LineSeries::new(run, style))?;
                    }
                }
            }
        }};
    }
    let x_label = |v: &f64| x_ticks.label(*v);
    let y_range = Fixed {
        inner: RangedCoordf64::from(y0..y1),
        points: y_ticks.points.clone(),
    };
    if p.log_x {
        let x = Fixed {
            inner: LogCoord::from((x0..x1).log_scale()),
            points: x_ticks.points.clone(),
        };
        fill!(b.build_cartesian_2d(x, y_range)?, x_label);
    } else {
        let x = Fixed {
            inner: RangedCoordf64::from(x0..x1),
            points: x_ticks.points.clone(),
        };
        fill!(b.build_cartesian_2d(x, y_range)?, x_label);
    }
    for (k, s) in named.iter().enumerate() {
        let y = 40 + 22 * k as i32;
        let color = PALETTE[s.color % PALETTE.len()];
        let style = color.stroke_width(2);
        if s.dashed {
            for x in [4, 16] {
                legend_area.draw(&PathElement::new(vec![(x, y), (x + 8, y)], style))?;
            }
        } else {
            legend_area.draw(&PathElement::new(vec![(4, y), (28, y)], style))?;
        }
        legend_area.draw(&Text::new(s.name.clone(), (34, y - 7), ("sans-serif", SMALL_TEXT)))?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(&f.title, ("sans-serif", 20))?;
    let areas = root.split_evenly((f.panels.len().max(1), 1));
    for (area, p) in areas.iter().zip(&f.panels) {
        draw_panel(area, p)?;
    }
    root.present()?;
    Ok(())
}

/// Pixel size of a figure.
pub fn size(f: &Figure) -> (u32, u32) {
    (WIDTH, PANEL_HEIGHT * f.panels.len().max(1) as u32 + 40)
}

/// The figure as an SVG document.
pub fn svg(f: &Figure) -> Result<String, CliError> {
    register_font()?;
    let mut s = String::new();
    draw(SVGBackend::with_string(&mut s, size(f)).into_drawing_area(), f).map_err(|e| CliError::Figure {
        figure: f.name.clone(),
        message: e.to_string(),
    })?;
    Ok(s)
}

/// The figure's SVG rendered anti-aliased as PNG (resvg), with the shipped font.
pub fn png(f: &Figure, svg: &str) -> Result<Vec<u8>, CliError> {
    let fail = |message: String| CliError::Figure {
        figure: format!("{}.png", f.name),
        message,
    };
    let mut options = resvg::usvg::Options::default();
    let db = options.fontdb_mut();
    db.load_font_data(FONT.to_vec());
    db.set_sans_serif_family("DejaVu Sans");
    options.font_family = "DejaVu Sans".into();
    let tree = resvg::usvg::Tree::from_str(svg, &options).map_err(|e| fail(e.to_string()))?;
    let (w, h) = size(f);
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h).ok_or_else(|| fail(format!("cannot make a {w}×{h} image")))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| fail(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_png_is_the_svg_rendered_anti_aliased_with_text() {
        let f = Figure::new(
            "t",
            "a title",
            "a caption",
            vec![Panel {
                title: "panel".into(),
                x_label: "t [s]".into(),
                y_label: "q [rad]".into(),
                series: vec![Series {
                    name: "a diagonal".into(),
                    points: vec![(0.0, 0.0), (1.0, 1.0)],
                    color: 0,
                    dashed: false,
                }],
                ..Panel::default()
            }],
        );
        let svg = svg(&f).unwrap();
        let png = png(&f, &svg).unwrap();
        let image = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
        assert_eq!((image.width(), image.height()), size(&f));
        // A slanted line drawn with anti-aliasing leaves partial tints of its colour.
        let tints: std::collections::BTreeSet<(u8, u8, u8)> = image
            .pixels()
            .iter()
            .map(|p| (p.red(), p.green(), p.blue()))
            .filter(|&(r, g, b)| b > r && b > g && r > 0 && r < 250)
            .collect();
        assert!(tints.len() > 20, "{} tints of blue", tints.len());
        // The text is rendered (dark pixels beyond the line's colour).
        assert!(
            image
                .pixels()
                .iter()
                .any(|p| p.red() < 40 && p.green() < 40 && p.blue() < 40)
        );
    }

    #[test]
    fn tick_labels_differ_in_one_notation_without_trailing_zeros() {
        let labels = |t: &Ticks| t.points.iter().map(|v| t.label(*v)).collect::<Vec<_>>();
        // The range that read "0.003, 0.003, 0.002, 0.002".
        assert_eq!(
            labels(&Ticks::linear(0.0019, 0.0031)),
            ["0.002", "0.0022", "0.0024", "0.0026", "0.0028", "0.003"]
        );
        let l = labels(&Ticks::linear(-1.0, 1.0));
        assert!(
            l.contains(&"0".to_string()) && l.contains(&"-1".to_string()) && l.contains(&"0.5".to_string()),
            "{l:?}"
        );
        assert_eq!(
            labels(&Ticks::linear(0.0, 3e4)),
            ["0", "5e3", "1e4", "1.5e4", "2e4", "2.5e4", "3e4"]
        );
        // A log axis over 0.01…1e4: every decade, positional, both ends labelled.
        assert_eq!(
            labels(&Ticks::decades(0.01, 1e4)),
            ["0.01", "0.1", "1", "10", "100", "1000", "10000"]
        );
        assert_eq!(
            labels(&Ticks::decades(1e-4, 1.0)),
            ["1e-4", "1e-3", "1e-2", "1e-1", "1e0"]
        );
        for (lo, hi) in [
            (0.0, 1.0),
            (-3.3e-7, 1.2e-6),
            (12.0, 13.0),
            (-200.0, 50.0),
            (0.0011, 0.0012),
        ] {
            let l = labels(&Ticks::linear(lo, hi));
            let mut d = l.clone();
            d.dedup();
            assert_eq!(d, l, "distinct ticks on [{lo}, {hi}]");
            assert!(l.len() >= 3, "{l:?}");
        }
        let names = ["a".to_string(), "b".to_string()];
        assert_eq!(
            (category(&names, 2.0), category(&names, 1.5), category(&names, 3.0)),
            ("b".into(), "".into(), "".into())
        );
    }
}
