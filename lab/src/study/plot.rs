//! A study's figure: panels side by side (two per row), each a group of bars per case with the
//! mean over the seeds and a whisker over its 95% interval.

use std::path::Path;

use anyhow::anyhow;
use plotters::prelude::*;

/// The mean of one quantity over the seeds of a case, its 95% interval and its range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// Mean over the runs.
    pub mean: f64,
    /// Half-width of the 95% t interval of the mean.
    pub half: f64,
    /// Smallest run.
    pub min: f64,
    /// Largest run.
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (all NaN for none).
    pub fn of(values: &[f64]) -> Self {
        let i = crate::stats::Interval::of(values);
        let (min, max) = values
            .iter()
            .fold((f64::NAN, f64::NAN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        Self {
            mean: i.mean,
            half: i.half,
            min,
            max,
        }
    }

    /// The whisker: the interval, or the mean alone when there is none.
    fn whisker(&self) -> (f64, f64) {
        if self.half.is_finite() {
            (self.mean - self.half, self.mean + self.half)
        } else {
            (self.mean, self.mean)
        }
    }
}

/// One quantity across a panel's cases.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Bar colour.
    pub colour: RGBColor,
    /// One value per case.
    pub values: Vec<Spread>,
    /// Per case, the value of each seed, in seed order (what a paired comparison reads).
    pub raw: Vec<Vec<f64>>,
    /// The series this one is compared with, case by case (a law against Lee's); `None`: its
    /// cases are compared with its first.
    pub against: Option<usize>,
}

/// One chart of the figure.
pub struct Panel {
    /// Its caption.
    pub title: String,
    /// The x axis.
    pub x_desc: &'static str,
    /// The y axis (a `%` in it makes it end at 100).
    pub y_desc: &'static str,
    /// The cases, left to right.
    pub categories: Vec<String>,
    /// The quantities, one bar each per case.
    pub series: Vec<Series>,
}

/// Draws `panels` under `title` into `path`.
pub fn draw(title: &str, panels: &[Panel], path: &Path) -> anyhow::Result<()> {
    crate::figures::register_font()?;
    let rows = panels.len().div_ceil(2);
    let height = u32::try_from(60 + 460 * rows).unwrap_or(u32::MAX);
    let root = BitMapBackend::new(path, (1400, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let root = root
        .titled(title, ("sans-serif", 24))
        .map_err(|e| anyhow!("{e}"))?;
    let areas = root.split_evenly((rows, 2));
    for (panel, area) in panels.iter().zip(&areas) {
        draw_panel(panel, area)?;
    }
    root.present().map_err(|e| anyhow!("{e}"))
}

#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // category index from a coordinate
fn draw_panel(p: &Panel, area: &crate::figures::Area<'_>) -> anyhow::Result<()> {
    let n = p.categories.len();
    let top = p
        .series
        .iter()
        .flat_map(|s| s.values.iter().map(|v| v.whisker().1))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    // Below 0 only for a quantity whose means go there (an order parameter): a count or a
    // distance keeps its axis from 0, its whiskers cut there.
    let values = || p.series.iter().flat_map(|s| s.values.iter());
    let negative = values().any(|v| v.mean < 0.0);
    let bottom = if negative {
        values()
            .map(|v| v.whisker().0)
            .filter(|v| v.is_finite())
            .fold(0.0, f64::min)
            * 1.1
    } else {
        0.0
    };
    let top = if p.y_desc.contains('%') {
        100.0
    } else if top > 0.0 {
        top * 1.1
    } else if negative {
        -0.1 * bottom
    } else {
        1.0
    };
    // The legend beside the bars, so that it never covers one.
    let (w, _) = area.dim_in_pixel();
    let (bars_area, legend_area) = area.split_horizontally(w * 70 / 100);
    let mut chart = ChartBuilder::on(&bars_area)
        .caption(&p.title, ("sans-serif", 18))
        .margin(14)
        .x_label_area_size(if n > 6 { 70 } else { 40 })
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, bottom..top)
        .map_err(|e| anyhow!("{e}"))?;
    let labels = &p.categories;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(p.x_desc)
        .y_desc(p.y_desc)
        .x_labels(n)
        .x_label_formatter(&|v| {
            labels
                .get(v.round().max(0.0) as usize)
                .cloned()
                .unwrap_or_default()
        })
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    let width = 0.8 / p.series.len().max(1) as f64;
    let mut entries = Vec::new();
    for (k, s) in p.series.iter().enumerate() {
        let c = s.colour;
        let x0 = |i: usize| i as f64 - 0.4 + k as f64 * width;
        let bars = s
            .values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.mean.is_finite())
            .map(|(i, v)| {
                Rectangle::new([(x0(i), 0.0), (x0(i) + width * 0.9, v.mean)], c.filled())
            });
        chart.draw_series(bars).map_err(|e| anyhow!("{e}"))?;
        entries.push((s.name.clone(), crate::figures::Sample::Fill(c)));
        let whiskers = s
            .values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.half > 0.0)
            .map(|(i, v)| {
                let x = x0(i) + width * 0.45;
                let (lo, hi) = v.whisker();
                PathElement::new(vec![(x, lo.max(bottom)), (x, hi)], BLACK.stroke_width(2))
            });
        chart.draw_series(whiskers).map_err(|e| anyhow!("{e}"))?;
    }
    entries.push((
        "whisker: 95% interval".to_owned(),
        crate::figures::Sample::Whisker(BLACK),
    ));
    crate::figures::legend_beside(&legend_area, &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spread_is_the_mean_its_interval_and_the_range() {
        let s = Spread::of(&[1.0, 4.0, 7.0]);
        assert_eq!((s.mean, s.min, s.max), (4.0, 1.0, 7.0));
        assert!((s.half - 4.303 * 3.0 / 3f64.sqrt()).abs() < 1e-9);
        assert!(Spread::of(&[]).mean.is_nan());
    }
}
