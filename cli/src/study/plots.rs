//! Figures: a small model (panels of named series) rendered by plotters to SVG and PNG.
//! The PNG text uses the DejaVu Sans font shipped in `cli/assets` (a fresh machine may have none).

use flexjoint_cli::CliError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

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

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
];

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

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
    let mut b = ChartBuilder::on(area);
    b.caption(&p.title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(58);
    let lines = |s: &Series| -> Vec<(f64, f64)> {
        s.points
            .iter()
            .copied()
            .filter(|q| q.0.is_finite() && q.1.is_finite())
            .collect()
    };
    // The same drawing on a logarithmic or a linear x axis (different coordinate types).
    macro_rules! fill {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(&p.x_label)
                .y_desc(&p.y_label)
                .label_style(("sans-serif", 12))
                .draw()?;
            for s in &p.series {
                let style = PALETTE[s.color % PALETTE.len()].stroke_width(if s.dashed { 1 } else { 2 });
                let drawn = chart.draw_series(LineSeries::new(lines(s), style))?;
                // A series without a name (a box plot's whiskers, say) stays out of the legend.
                if !s.name.is_empty() {
                    drawn
                        .label(s.name.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
                }
            }
            legend(&mut chart)?;
        }};
    }
    if p.log_x {
        fill!(b.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?);
    } else {
        fill!(b.build_cartesian_2d(x0..x1, y0..y1)?);
    }
    Ok(())
}

fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .label_font(("sans-serif", 11))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(&f.title, ("sans-serif", 20))?;
    let areas = root.split_evenly((f.rows, f.cols));
    for (area, p) in areas.iter().zip(&f.panels) {
        draw_panel(area, p)?;
    }
    root.present()?;
    Ok(())
}

/// Pixel size of a figure.
pub fn size(f: &Figure) -> (u32, u32) {
    (520 * f.cols as u32, 360 * f.rows as u32 + 40)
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

/// The figure written as PNG at `path`.
pub fn png(f: &Figure, path: &Path) -> Result<(), CliError> {
    register_font()?;
    draw(BitMapBackend::new(path, size(f)).into_drawing_area(), f).map_err(|e| CliError::Figure {
        figure: format!("{} ({})", f.name, path.display()),
        message: e.to_string(),
    })
}
