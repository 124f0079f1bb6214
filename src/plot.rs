//! Every PNG figure mixrank draws (experiments and study reports), with plotters: lines over the
//! query budget with shaded bands, text in the compiled-in font.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::{Error, Result};

/// DejaVu Sans (its licence is beside it in `assets/fonts/`), compiled in so figures have text on
/// any machine.
static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// One line with its band.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// The line, one value per x.
    pub center: Vec<f64>,
    /// Lower edge of the band.
    pub lower: Vec<f64>,
    /// Upper edge of the band.
    pub upper: Vec<f64>,
    /// Dashed line instead of solid (e.g. a mean beside a median).
    pub dashed: bool,
    /// Colour index into the palette (series of one method share it).
    pub color: usize,
}

/// The first three are the query methods' own ([`method_color`]); the rest are for other arms.
const PALETTE: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// The colour of the arm named `name`, the `index`-th of its figure: IG, random and volume
/// removal keep one colour in every figure (blue, red, green); any other arm (a learner variant,
/// such as Fig. 3's unimodal and bimodal or Fig. 10's M) takes the other colours in turn, so it
/// never reads as one of those methods.
pub fn method_color(name: &str, index: usize) -> usize {
    match name {
        "ig" => 0,
        "random" => 1,
        "volume" => 2,
        _ => 3 + index % (PALETTE.len() - 3),
    }
}

/// Draws `series` against x = 1..=n into a PNG at `path`.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let n = series.iter().map(|s| s.center.len()).max().unwrap_or(1);
    let xs: Vec<f64> = (1..n + 1).map(|x| x as f64).collect();
    line_chart_at(path, title, x_label, y_label, &xs, series)
}

/// Draws `series` against the given x positions (one per value) into a PNG at `path`.
pub fn line_chart_at(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    series: &[Series],
) -> Result<()> {
    draw(path, title, x_label, y_label, xs, series).map_err(|e| Error::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// The corner of the plot that the fewest curve and band points fall in (the right ones first
/// on a tie), so the legend covers as little of the curves as it can.
fn emptiest_corner(
    x_at: &[f64],
    series: &[Series],
    (x_lo, x_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
) -> SeriesLabelPosition {
    // The legend's box takes about this share of the plot's width and height.
    const SHARE: f64 = 0.4;
    let corners = [
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerLeft, false, false),
        (SeriesLabelPosition::UpperLeft, false, true),
    ];
    let inside = |x: f64, y: f64, right: bool, upper: bool| {
        let fx = (x - x_lo) / (x_hi - x_lo);
        let fy = (y - y_lo) / (y_hi - y_lo);
        let in_x = if right {
            fx >= 1.0 - SHARE
        } else {
            fx <= SHARE
        };
        let in_y = if upper {
            fy >= 1.0 - SHARE
        } else {
            fy <= SHARE
        };
        in_x && in_y
    };
    let count = |right: bool, upper: bool| {
        series
            .iter()
            .flat_map(|s| [&s.center, &s.lower, &s.upper])
            .flat_map(|values| x_at.iter().zip(values.iter()))
            .filter(|&(&x, &y)| y.is_finite() && inside(x, y, right, upper))
            .count()
    };
    let mut best = (usize::MAX, SeriesLabelPosition::LowerRight);
    for (position, right, upper) in corners {
        let n = count(right, upper);
        if n < best.0 {
            best = (n, position);
        }
    }
    best.1
}

fn draw(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    x_at: &[f64],
    series: &[Series],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
    let x_lo = x_at.first().copied().unwrap_or(1.0);
    let x_hi = x_at.last().copied().unwrap_or(2.0).max(x_lo + 1.0);
    // One point (one query, one checkpoint) sits in the middle of the axis, not on its edge.
    let (x_lo, x_hi) = if x_at.len() == 1 {
        (x_lo - 1.0, x_lo + 1.0)
    } else {
        (x_lo, x_hi)
    };
    let values = series
        .iter()
        .flat_map(|s| s.center.iter().chain(&s.lower).chain(&s.upper))
        .copied()
        .filter(|v| v.is_finite());
    let (mut lo, mut hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-6);
    let root = BitMapBackend::new(path, (960, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(18)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(x_lo..x_hi, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(((x_hi - x_lo) as usize + 1).min(16))
        .x_label_formatter(&|x| format!("{}", x.round() as i64))
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()?;
    // Every band first, so no band tints a line drawn before it.
    for s in series.iter().filter(|s| !s.dashed) {
        let color = PALETTE[s.color % PALETTE.len()];
        let xs = x_at.iter().copied().take(s.center.len());
        let mut band: Vec<(f64, f64)> = xs.clone().zip(s.upper.iter().copied()).collect();
        let lower: Vec<(f64, f64)> = xs.clone().zip(s.lower.iter().copied()).collect();
        band.extend(lower.into_iter().rev());
        chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.18))))?;
    }
    // Points that are not every x (checkpoints such as 5, 10, 15) are marked, so the lines
    // between them do not read as measured.
    let sparse = x_at.len() <= 5 || x_at.windows(2).any(|w| w[1] - w[0] > 1.0);
    for s in series {
        let color = PALETTE[s.color % PALETTE.len()];
        let xs = x_at.iter().copied().take(s.center.len());
        let points: Vec<(f64, f64)> = xs.clone().zip(s.center.iter().copied()).collect();
        let style = color.stroke_width(3);
        if sparse && points.len() > 1 {
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 5, color.filled())))?;
        }
        if let [(x, y)] = points[..] {
            // A line of one point draws nothing: a marker, with its band as an error bar.
            chart.draw_series(std::iter::once(Circle::new((x, y), 6, color.filled())))?;
            if let (Some(&l), Some(&u)) = (s.lower.first(), s.upper.first()) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x, l), (x, u)],
                    color.stroke_width(2),
                )))?;
            }
        }
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(points, 10, 6, style))?
        } else {
            chart.draw_series(LineSeries::new(points, style))?
        };
        let dashed = s.dashed;
        drawn.label(s.label.clone()).legend(move |(x, y)| {
            let dash = |a: i32, b: i32| {
                PathElement::new(vec![(x + a, y), (x + b, y)], color.stroke_width(3))
            };
            if dashed {
                EmptyElement::at((0, 0)) + dash(0, 9) + dash(15, 24)
            } else {
                EmptyElement::at((0, 0)) + dash(0, 12) + dash(12, 24)
            }
        });
    }
    // The first series is the reference (the paper's learner, the correctly specified M): drawn
    // again on top, so curves that coincide with it do not hide it.
    if let Some(first) = series.first().filter(|s| !s.dashed && series.len() > 1) {
        let color = PALETTE[first.color % PALETTE.len()];
        let points: Vec<(f64, f64)> = x_at
            .iter()
            .copied()
            .zip(first.center.iter().copied())
            .collect();
        chart.draw_series(LineSeries::new(points, color.stroke_width(3)))?;
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 18))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(emptiest_corner(
            x_at,
            series,
            (x_lo, x_hi),
            (lo - pad, hi + pad),
        ))
        .draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(values: &[f64]) -> Series {
        Series {
            label: "a".into(),
            center: values.to_vec(),
            lower: values.to_vec(),
            upper: values.to_vec(),
            dashed: false,
            color: 0,
        }
    }

    #[test]
    fn the_legend_goes_where_the_curves_are_not() {
        let xs: Vec<f64> = (1..=10).map(f64::from).collect();
        let corner = |values: &[f64]| {
            let s = [line(values)];
            emptiest_corner(&xs, &s, (1.0, 10.0), (0.0, 10.0))
        };
        let rising: Vec<f64> = (1..=10).map(f64::from).collect();
        let falling: Vec<f64> = rising.iter().rev().copied().collect();
        assert!(matches!(corner(&rising), SeriesLabelPosition::LowerRight));
        assert!(matches!(corner(&falling), SeriesLabelPosition::UpperRight));
        // One curve high all along, one that ends low: the lower left is the free corner.
        let both = [
            line(&[9.0; 10]),
            line(&[5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 1.0, 1.0, 1.0, 1.0]),
        ];
        assert!(matches!(
            emptiest_corner(&xs, &both, (1.0, 10.0), (0.0, 10.0)),
            SeriesLabelPosition::LowerLeft
        ));
    }
}
