//! Figures: a small model (panels of named series) rendered by plotters to SVG and PNG.
//! The PNG text uses the DejaVu Sans font shipped in `cli/assets` (a fresh machine may have none).

use crate::CliError;
use plotters::coord::Shift;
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

#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub series: Vec<Series>,
}

#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem.
    pub name: String,
    pub title: String,
    pub rows: usize,
    pub cols: usize,
    pub panels: Vec<Panel>,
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
const LEGEND_WIDTH: u32 = 190;

/// A tick label: no trailing `.0`, no `-0`.
fn tick(v: &f64) -> String {
    let v = if v.abs() < 1e-12 { 0.0 } else { *v };
    let text = if v.abs() >= 1e4 || (v != 0.0 && v.abs() < 1e-3) {
        format!("{v:.0e}")
    } else {
        let t = format!("{v:.3}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    if text == "-0" { "0".into() } else { text }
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
        return (lo, hi.max(lo * 10.0));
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
    let (y0, y1) = range(ys, false);
    // The legend beside the plot, never over the data.
    let named: Vec<&Series> = p.series.iter().filter(|s| !s.name.is_empty()).collect();
    let (plot_area, legend_area) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(LEGEND_WIDTH));
    let mut b = ChartBuilder::on(&plot_area);
    b.caption(&p.title, ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(62);
    let lines = |s: &Series| -> Vec<(f64, f64)> {
        s.points
            .iter()
            .copied()
            .filter(|q| q.0.is_finite() && q.1.is_finite())
            .collect()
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
                .y_label_formatter(&tick)
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 13))
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            for s in &p.series {
                let style = PALETTE[s.color % PALETTE.len()].stroke_width(2);
                if s.dashed {
                    chart.draw_series(DashedLineSeries::new(lines(s), 7, 5, style))?;
                } else {
                    chart.draw_series(LineSeries::new(lines(s), style))?;
                }
            }
        }};
    }
    if p.log_x {
        let decade = |v: &f64| tick(v);
        fill!(b.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?, decade);
    } else {
        fill!(b.build_cartesian_2d(x0..x1, y0..y1)?, tick);
    }
    for (k, s) in named.iter().enumerate() {
        let y = 40 + 18 * k as i32;
        let color = PALETTE[s.color % PALETTE.len()];
        let style = color.stroke_width(2);
        if s.dashed {
            for x in [4, 16] {
                legend_area.draw(&PathElement::new(vec![(x, y), (x + 8, y)], style))?;
            }
        } else {
            legend_area.draw(&PathElement::new(vec![(4, y), (28, y)], style))?;
        }
        legend_area.draw(&Text::new(s.name.clone(), (34, y - 7), ("sans-serif", 12)))?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(&f.title, ("sans-serif", 18))?;
    let areas = root.split_evenly((f.rows, f.cols));
    for (area, p) in areas.iter().zip(&f.panels) {
        draw_panel(area, p)?;
    }
    root.present()?;
    Ok(())
}

/// Pixel size of a figure.
pub fn size(f: &Figure) -> (u32, u32) {
    ((520 + LEGEND_WIDTH) * f.cols as u32, 380 * f.rows as u32 + 40)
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
        let f = Figure {
            name: "t".into(),
            title: "a title".into(),
            rows: 1,
            cols: 1,
            panels: vec![Panel {
                title: "panel".into(),
                x_label: "t [s]".into(),
                y_label: "q [rad]".into(),
                log_x: false,
                series: vec![Series {
                    name: "a diagonal".into(),
                    points: vec![(0.0, 0.0), (1.0, 1.0)],
                    color: 0,
                    dashed: false,
                }],
            }],
        };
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
    fn tick_labels_have_no_trailing_zero_nor_negative_zero() {
        assert_eq!(tick(&1.0), "1");
        assert_eq!(tick(&-0.0), "0");
        assert_eq!(tick(&-1e-15), "0");
        assert_eq!(tick(&0.25), "0.25");
        assert_eq!(tick(&10000.0), "1e4");
        assert_eq!(tick(&-0.01), "-0.01");
    }
}
