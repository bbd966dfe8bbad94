//! The one plot of the examples: curves (or scatter points) with a legend, written as PNG or
//! SVG.
//!
//! Text is drawn with DejaVu Sans from the `dejavu` crate through plotters' `ab_glyph` feature,
//! and the PNG is encoded by the pure-Rust `image` crate, so plotting needs no system library
//! or installed font.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// The font family name under which the bundled font is registered.
const FONT: &str = "sans-serif";

/// Curve colours, in order: distinct on white and for the common colour-vision deficiencies
/// (the "tableau 10" set).
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One curve, or with `line: false` a set of points (a scatter plot).
pub struct Series {
    /// The legend entry.
    pub label: String,
    /// `(x, y)` in data units, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Join the points with a line; without one each point is a large dot and the legend
    /// shows a dot (`dashed` and `markers` are then ignored).
    pub line: bool,
    /// A dashed instead of a solid line.
    pub dashed: bool,
    /// A dot at every point of the line.
    pub markers: bool,
    /// The standard error of each point's `y`, drawn as a vertical bar of `y -+ error`; empty
    /// for none.
    pub y_errors: Vec<f64>,
}

/// The radius in pixels of the dot at each point of a line (`markers`) and of a scatter point.
const MARKER_RADIUS: u32 = 3;
const SCATTER_RADIUS: u32 = 6;
/// The width in pixels of an error bar's caps.
const ERROR_BAR_WIDTH: u32 = 10;

/// A figure: a title over one or more panels side by side.
pub struct Figure {
    pub title: String,
    /// The image size in pixels.
    pub size: (u32, u32),
    pub panels: Vec<Panel>,
}

/// One chart: axes, their labels, the curves and their legend.
pub struct Panel {
    pub x_label: String,
    pub y_label: String,
    pub x_range: Range<f64>,
    pub y_range: Range<f64>,
    /// A logarithmic x axis (labels in powers of ten).
    pub log_x: bool,
    pub legend_position: SeriesLabelPosition,
    pub series: Vec<Series>,
}

impl Figure {
    /// Draws the figure into `path`: PNG for a `.png` name, SVG for `.svg`.
    pub fn draw(&self, path: &Path) -> Result<(), String> {
        register_font()?;
        let fail = |e: String| format!("cannot draw {}: {e}", path.display());
        match path.extension().and_then(|e| e.to_str()) {
            Some("png") => {
                let root = BitMapBackend::new(path, self.size).into_drawing_area();
                self.draw_on(&root).map_err(fail)
            }
            Some("svg") => {
                let root = SVGBackend::new(path, self.size).into_drawing_area();
                self.draw_on(&root).map_err(fail)
            }
            _ => Err(format!(
                "cannot draw {}: the name must end in .png or .svg",
                path.display()
            )),
        }
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let text = |e: &dyn std::fmt::Display| e.to_string();
        root.fill(&WHITE).map_err(|e| text(&e))?;
        let body = root.titled(&self.title, (FONT, 22)).map_err(|e| text(&e))?;
        for (panel, area) in self
            .panels
            .iter()
            .zip(body.split_evenly((1, self.panels.len().max(1))))
        {
            if panel.log_x {
                panel.draw(&area, panel.x_range.clone().log_scale())?;
            } else {
                panel.draw(&area, panel.x_range.clone())?;
            }
        }
        root.present().map_err(|e| text(&e))
    }
}

impl Panel {
    fn draw<DB, X>(&self, area: &DrawingArea<DB, Shift>, x_axis: X) -> Result<(), String>
    where
        DB: DrawingBackend,
        X: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
    {
        let text = |e: &dyn std::fmt::Display| e.to_string();
        let mut chart = ChartBuilder::on(area)
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(x_axis, self.y_range.clone())
            .map_err(|e| text(&e))?;
        // Within a decade plotters marks 2, 3, ... 9 times the power of ten, too close to
        // label all: only 1, 2 and 5 times it are.
        let power_of_ten = |x: &f64| {
            let label = format!("{x:.0e}");
            let shown = ["1e", "2e", "5e"].iter().any(|m| label.starts_with(m));
            if shown { label } else { String::new() }
        };
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .label_style((FONT, 14))
            // Only the major grid: the fine one doubles the PNG's size and adds nothing.
            .light_line_style(TRANSPARENT)
            .axis_desc_style((FONT, 17));
        if self.log_x {
            mesh.x_label_formatter(&power_of_ten);
        }
        mesh.draw().map_err(|e| text(&e))?;
        for (i, series) in self.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let bars = series.points.iter().zip(&series.y_errors);
            chart
                .draw_series(bars.map(|(&(x, y), &e)| {
                    let style = color.stroke_width(2);
                    ErrorBar::new_vertical(x, y - e, y, y + e, style, ERROR_BAR_WIDTH)
                }))
                .map_err(|e| text(&e))?;
            if !series.line {
                let dot = move |p| Circle::new(p, SCATTER_RADIUS, color.filled());
                chart
                    .draw_series(series.points.iter().map(|&p| dot(p)))
                    .map_err(|e| text(&e))?
                    .label(series.label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 10, y), SCATTER_RADIUS, color.filled()));
                continue;
            }
            let style = color.stroke_width(2);
            let line = series.points.iter().copied();
            let drawn = if series.dashed {
                chart.draw_series(DashedLineSeries::new(line, 8, 5, style))
            } else {
                chart.draw_series(LineSeries::new(line, style))
            }
            .map_err(|e| text(&e))?;
            // A solid legend line is one dash longer than the line itself.
            let (dash, gap) = if series.dashed { (6, 4) } else { (24, 0) };
            drawn.label(series.label.as_str()).legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 20, y)], dash, gap, style)
            });
            if series.markers {
                chart
                    .draw_series(
                        series
                            .points
                            .iter()
                            .map(|&p| Circle::new(p, MARKER_RADIUS, color.filled())),
                    )
                    .map_err(|e| text(&e))?;
            }
        }
        chart
            .configure_series_labels()
            .position(self.legend_position.clone())
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 15))
            .draw()
            .map_err(|e| text(&e))
    }
}

/// Registers DejaVu Sans as the family [`FONT`], once per process.
fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the bundled DejaVu Sans font could not be parsed".to_string())
    }
}
