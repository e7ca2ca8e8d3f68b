//! What every figure of the lab shares: the embedded font, one colour per robot, square plots
//! in metres, legends, circles. Figures need no system font or graphics library.

use anyhow::anyhow;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use swarm_common::model::id::RobotId;

/// The `DejaVu Sans` font, embedded so drawing needs no system font.
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Makes the embedded font the `sans-serif` of every figure; call before drawing.
pub fn register_font() -> anyhow::Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| anyhow!("the embedded font is invalid"))
}

/// A chart in metres on a bitmap.
pub type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A drawing area of a bitmap.
pub type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

/// An RGB triple of the shared palette as a plotters colour.
pub fn rgb((r, g, b): (u8, u8, u8)) -> RGBColor {
    RGBColor(r, g, b)
}

/// The colour of robot `id`, the same in every figure and in the monitor.
pub fn color(id: RobotId) -> RGBColor {
    rgb(swarm_common::run::palette::robot(id))
}

/// The colour of a behaviour, the same in every figure and in the monitor.
pub fn behaviour_color(b: swarm_common::model::state::Behaviour) -> RGBColor {
    rgb(swarm_common::run::palette::behaviour(b))
}

/// The colour of reference circles, which is never a robot's.
pub fn reference_color() -> RGBColor {
    rgb(swarm_common::run::palette::REFERENCE)
}

/// A square plot of `extent` metres around the origin, axes in metres.
pub fn square<'a, 'b>(
    root: &'a Area<'b>,
    title: &str,
    extent: f64,
) -> anyhow::Result<Chart<'a, 'b>> {
    square_at(root, title, (0.0, 0.0), extent)
}

/// A square plot of `extent` metres around `centre`, axes in metres.
pub fn square_at<'a, 'b>(
    root: &'a Area<'b>,
    title: &str,
    centre: (f64, f64),
    extent: f64,
) -> anyhow::Result<Chart<'a, 'b>> {
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(
            centre.0 - extent..centre.0 + extent,
            centre.1 - extent..centre.1 + extent,
        )
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    Ok(chart)
}

/// The series legend, in the upper right corner.
pub fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow!("{e}"))
}

/// A circle of radius `r` around the origin, as a closed path.
pub fn circle(r: f64) -> Vec<(f64, f64)> {
    (0..=360)
        .map(|d| f64::from(d).to_radians())
        .map(|a| (r * a.cos(), r * a.sin()))
        .collect()
}

/// The half-width of a square plot that holds every point (and at least `at_least`).
pub fn extent_of<'a>(points: impl Iterator<Item = &'a (f64, f64)>, at_least: f64) -> f64 {
    points.fold(at_least, |e, &(x, y)| e.max(x.abs()).max(y.abs())) * 1.08
}

/// What a legend entry shows.
#[derive(Clone, Copy, Debug)]
pub enum Sample {
    /// A filled box: a bar.
    Fill(RGBColor),
    /// An outlined box.
    Outline(RGBColor),
    /// A vertical line: a whisker.
    Whisker(RGBColor),
}

/// A legend in an area of its own beside the chart (so it never covers a bar): one line per
/// entry, top down.
pub fn legend_beside(area: &Area<'_>, entries: &[(String, Sample)]) -> anyhow::Result<()> {
    let font = ("sans-serif", 14).into_font();
    for (k, (label, sample)) in entries.iter().enumerate() {
        let y = 40 + 26 * i32::try_from(k).unwrap_or(i32::MAX / 26);
        let corners = [(6, y - 7), (22, y + 7)];
        match *sample {
            Sample::Fill(c) => area.draw(&Rectangle::new(corners, c.filled())),
            Sample::Outline(c) => area.draw(&Rectangle::new(corners, c.stroke_width(2))),
            Sample::Whisker(c) => area.draw(&PathElement::new(
                vec![(14, y - 9), (14, y + 9)],
                c.stroke_width(2),
            )),
        }
        .map_err(|e| anyhow!("{e}"))?;
        area.draw(&Text::new(label.clone(), (30, y - 8), font.clone()))
            .map_err(|e| anyhow!("{e}"))?;
    }
    Ok(())
}

/// A legend sample of a dashed line, drawn with the plot's own dash and gap (pixels) over 24
/// pixels, so two grey circles told apart by their dashes are told apart in the legend too.
pub fn dashed_sample<'a, DB: DrawingBackend + 'a>(
    (x, y): (i32, i32),
    dash: i32,
    gap: i32,
    style: ShapeStyle,
) -> impl IntoDynElement<'a, DB, (i32, i32)> {
    const LENGTH: i32 = 24;
    let segment = |k: i32| {
        let from = (k * (dash + gap)).min(LENGTH);
        let to = (from + dash).min(LENGTH);
        PathElement::new(vec![(from, 0), (to, 0)], style)
    };
    EmptyElement::at((x, y)) + segment(0) + segment(1) + segment(2)
}
