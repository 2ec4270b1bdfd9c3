//! Time-series figures: vertically stacked panels sharing the x (time)
//! axis, each with named series, a y label with units, a legend and ticks;
//! a title above and a caption below, as in the paper's Fig. 4, 6, 7, 11
//! and 12.

use std::path::Path;

use crate::axis::{next_step, nice_step, ticks, ticks_with_step, Range, Ticks};
use crate::error::PlotError;
use crate::font::Font;
use crate::lines::{clip_polyline, decimate, runs, Rect};
use crate::scene::{Anchor, Pt, Scene, Stroke};
use crate::style::{Color, LineStyle};
use crate::write::write_atomic;

/// Where a panel's legend goes.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub enum Legend {
    /// Inside the plot, in the corner that covers the fewest data points.
    #[default]
    Auto,
    /// Inside, top left.
    TopLeft,
    /// Inside, top right.
    TopRight,
    /// Inside, bottom left.
    BottomLeft,
    /// Inside, bottom right.
    BottomRight,
    /// Right of the plot, outside it (the figure's plots all narrow to make
    /// room, so that the panels stay aligned).
    Outside,
    /// In one row on the panel's title line, right-aligned above the plot
    /// (takes no room from the plot; a panel without a title has none, and
    /// gets [`Legend::Outside`]). Where an automatic legend goes when every
    /// inside corner would hide data and the row fits beside the title.
    Above,
    /// No legend.
    Hidden,
}

/// One named series of (x, y) points. NaN or infinite values break the
/// line; an isolated finite point is drawn as a dot.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    name: String,
    x: Vec<f64>,
    y: Vec<f64>,
    style: Option<LineStyle>,
}

impl Series {
    /// Name shown in the legend.
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// A panel: one plot area with its own y axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    y_label: String,
    title: Option<String>,
    series: Vec<Series>,
    y_range: Option<(f64, f64)>,
    legend: Legend,
}

impl Panel {
    /// A panel whose y axis is labelled `y_label` (with its unit, e.g.
    /// `"Torque [N·m]"`).
    pub fn new(y_label: impl Into<String>) -> Panel {
        Panel {
            y_label: y_label.into(),
            title: None,
            series: Vec::new(),
            y_range: None,
            legend: Legend::Auto,
        }
    }

    /// A heading above the plot, e.g. `"(b) Required powertrain torque"`.
    pub fn title(mut self, title: impl Into<String>) -> Panel {
        self.title = Some(title.into());
        self
    }

    /// Add a series in the next default style (colour and dash change from
    /// one series to the next). Lengths are checked when the figure is drawn.
    pub fn series(mut self, name: impl Into<String>, x: &[f64], y: &[f64]) -> Panel {
        self.series.push(Series {
            name: name.into(),
            x: x.to_vec(),
            y: y.to_vec(),
            style: None,
        });
        self
    }

    /// Add a series in a given style.
    pub fn series_styled(
        mut self,
        name: impl Into<String>,
        x: &[f64],
        y: &[f64],
        style: LineStyle,
    ) -> Panel {
        self.series.push(Series {
            name: name.into(),
            x: x.to_vec(),
            y: y.to_vec(),
            style: Some(style),
        });
        self
    }

    /// A fixed y range instead of the automatic one (data outside is clipped).
    pub fn y_range(mut self, min: f64, max: f64) -> Panel {
        self.y_range = Some((min, max));
        self
    }

    /// Where the legend goes.
    pub fn legend(mut self, legend: Legend) -> Panel {
        self.legend = legend;
        self
    }

    /// The series, in order.
    pub fn series_list(&self) -> &[Series] {
        &self.series
    }
}

/// A figure of one or more panels stacked over a shared x axis.
///
/// Problems with the data (empty or mismatched series, bad ranges) are
/// reported when it is drawn, as [`PlotError`].
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    title: String,
    panels: Vec<Panel>,
    caption: Option<String>,
    x_label: String,
    x_range: Option<(f64, f64)>,
    size: Option<(u32, u32)>,
}

// Layout constants, in logical px (the reference figure is 800 px wide).
const PAD: f32 = 14.0;
const TITLE_SIZE: f32 = 17.0;
const PANEL_TITLE_SIZE: f32 = 13.0;
const LABEL_SIZE: f32 = 13.0;
const TICK_SIZE: f32 = 11.5;
const LEGEND_SIZE: f32 = 12.0;
const CAPTION_SIZE: f32 = 12.0;
const TICK_LEN: f32 = 5.0;
const PANEL_GAP: f32 = 12.0;
const MIN_PLOT: f32 = 40.0;
const REFERENCE_WIDTH: f32 = 800.0;

const FRAME: Color = Color::rgb(0x30, 0x30, 0x30);
const GRID: Color = Color::rgb(0xe3, 0xe3, 0xe3);
const ZERO: Color = Color::rgb(0xa0, 0xa0, 0xa0);
const TEXT: Color = Color::rgb(0x10, 0x10, 0x10);

impl Figure {
    /// A figure with a title (may be empty: then no room is kept for it).
    pub fn new(title: impl Into<String>) -> Figure {
        Figure {
            title: title.into(),
            panels: Vec::new(),
            caption: None,
            x_label: "Time [s]".to_string(),
            x_range: None,
            size: None,
        }
    }

    /// Replace the title.
    pub fn title(mut self, title: impl Into<String>) -> Figure {
        self.title = title.into();
        self
    }

    /// Add a panel below the others.
    pub fn panel(mut self, panel: Panel) -> Figure {
        self.panels.push(panel);
        self
    }

    /// Caption text under the figure, wrapped to its width; `\n` starts a
    /// new paragraph.
    pub fn caption(mut self, caption: impl Into<String>) -> Figure {
        self.caption = Some(caption.into());
        self
    }

    /// Label of the shared x axis (default `"Time [s]"`).
    pub fn x_label(mut self, label: impl Into<String>) -> Figure {
        self.x_label = label.into();
        self
    }

    /// A fixed x range instead of the data's (data outside is clipped).
    pub fn x_range(mut self, min: f64, max: f64) -> Figure {
        self.x_range = Some((min, max));
        self
    }

    /// Size of the SVG in px (default 800 wide, 230 px of height a panel).
    pub fn size(mut self, width: u32, height: u32) -> Figure {
        self.size = Some((width, height));
        self
    }

    /// The panels, top first.
    pub fn panels(&self) -> &[Panel] {
        &self.panels
    }

    /// The SVG size: the one set, or the default for the panel count.
    pub fn svg_size(&self) -> (u32, u32) {
        self.size.unwrap_or_else(|| {
            let n = self.panels.len().max(1) as u32;
            let caption = if self.caption.is_some() { 40 } else { 0 };
            (800, 100 + 230 * n + caption)
        })
    }

    /// The figure as an SVG document.
    pub fn to_svg_string(&self) -> Result<String, PlotError> {
        let (w, h) = self.svg_size();
        crate::png::check_size(w, h)?;
        let font = Font::embedded();
        let scene = self.scene(&font, w, h)?;
        Ok(crate::svg::render(&scene, w as f32, h as f32))
    }

    /// Write the SVG to `path` (atomically).
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        let svg = self.to_svg_string()?;
        write_atomic(path.as_ref(), svg.as_bytes())
    }

    /// The figure as a PNG of `width`×`height` px. Text scales with the
    /// width (the reference is 800 px), within limits.
    pub fn to_png(&self, width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
        crate::png::check_size(width, height)?;
        let font = Font::embedded();
        let scene = self.scene(&font, width, height)?;
        crate::png::render(&scene, &font, width, height)
    }

    /// Write a PNG of `width`×`height` px to `path` (atomically).
    pub fn write_png(
        &self,
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
    ) -> Result<(), PlotError> {
        let png = self.to_png(width, height)?;
        write_atomic(path.as_ref(), &png)
    }

    fn validate(&self) -> Result<(), PlotError> {
        if self.panels.is_empty() {
            return Err(PlotError::NoPanels);
        }
        for (i, p) in self.panels.iter().enumerate() {
            if p.series.is_empty() {
                return Err(PlotError::NoSeries {
                    panel: i + 1,
                    label: p.y_label.clone(),
                });
            }
            for s in &p.series {
                if s.x.len() != s.y.len() {
                    return Err(PlotError::LengthMismatch {
                        series: s.name.clone(),
                        x: s.x.len(),
                        y: s.y.len(),
                    });
                }
                if s.x.is_empty() {
                    return Err(PlotError::EmptySeries {
                        series: s.name.clone(),
                    });
                }
                if !s
                    .x
                    .iter()
                    .zip(&s.y)
                    .any(|(x, y)| x.is_finite() && y.is_finite())
                {
                    return Err(PlotError::AllNaN {
                        series: s.name.clone(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Lay the figure out on a canvas of `width`×`height` px: ranges, then
    /// the vertical bands, the ticks and the margins they need, the
    /// legends' places; then draw title, panels, x label and caption.
    pub(crate) fn scene(&self, font: &Font, width: u32, height: u32) -> Result<Scene, PlotError> {
        self.validate()?;
        let (wp, hp) = (width as f32, height as f32);
        // Text and lines scale with the canvas against the reference size
        // (800 px wide, 230 px a panel), within limits that keep small
        // images readable and large ones from looking empty.
        let reference_h = 100.0 + 230.0 * self.panels.len() as f32;
        let scale = (wp / REFERENCE_WIDTH).min(hp / reference_h).clamp(0.6, 4.0);
        let (w, h) = (wp / scale, hp / scale);
        let mut sc = Scene::new(w, h);
        let too_small = || PlotError::InvalidSize {
            width,
            height,
            reason: "too small for the panels and their labels",
        };

        let x_range = self.x_range_of_data()?;
        let mut y_ranges = Vec::with_capacity(self.panels.len());
        // The data's extent, for automatic ranges.
        let mut y_data: Vec<Option<(f64, f64)>> = Vec::with_capacity(self.panels.len());
        for p in &self.panels {
            let (r, data) = y_range(p, x_range)?;
            y_ranges.push(r);
            y_data.push(data);
        }
        let bands = self.bands(font, w, h).ok_or_else(too_small)?;
        let y_ticks = y_ticks(&mut y_ranges, &y_data, bands.plot_h);
        let (left, y_label_size) = self.left_margin(font, &y_ticks, bands.plot_h);
        let legends = self.legend_places(font, w, left, &bands, x_range, &y_ranges);
        let right = self.right_edge(font, &legends, w);
        let plot_w = right - left;
        if plot_w < MIN_PLOT {
            return Err(too_small());
        }
        let xt = x_ticks(font, x_range, plot_w);

        self.draw_title(&mut sc, font, w);
        for (i, p) in self.panels.iter().enumerate() {
            let rect = Rect {
                x: left,
                y: bands.plot_tops[i],
                w: plot_w,
                h: bands.plot_h,
            };
            let last = i + 1 == self.panels.len();
            draw_panel(
                &mut sc,
                font,
                p,
                legends[i],
                rect,
                x_range,
                y_ranges[i],
                &xt,
                &y_ticks[i],
                last,
                y_label_size,
            );
        }
        self.draw_x_label_and_caption(&mut sc, font, &bands, (left, plot_w), w);
        Ok(sc)
    }

    /// The x range: fixed, or tight around the finite points.
    fn x_range_of_data(&self) -> Result<Range, PlotError> {
        match self.x_range {
            Some((a, b)) => Range::fixed(a, b).ok_or(PlotError::InvalidRange {
                axis: "x".into(),
                min: a,
                max: b,
            }),
            None => {
                let (lo, hi) = finite_points(&self.panels)
                    .map(|(x, _)| x)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                        (lo.min(x), hi.max(x))
                    });
                Range::auto(lo, hi, 0.0).ok_or(PlotError::InvalidRange {
                    axis: "x".into(),
                    min: lo,
                    max: hi,
                })
            }
        }
    }

    /// The vertical bands: title, plots (with their titles), x ticks,
    /// x label, caption; `None` when the plots would be too short.
    fn bands(&self, font: &Font, w: f32, h: f32) -> Option<Bands> {
        let mut top = PAD;
        if !self.title.is_empty() {
            top += line_height(font, TITLE_SIZE) + 6.0;
        }
        let caption_lines = match &self.caption {
            Some(c) => font.wrap(c, CAPTION_SIZE, w - 2.0 * PAD),
            None => Vec::new(),
        };
        let caption_h = if caption_lines.is_empty() {
            0.0
        } else {
            8.0 + caption_lines.len() as f32 * line_height(font, CAPTION_SIZE) * 1.1
        };
        let x_ticks_h = TICK_LEN + 3.0 + line_height(font, TICK_SIZE);
        let x_label_h = if self.x_label.is_empty() {
            0.0
        } else {
            4.0 + line_height(font, LABEL_SIZE)
        };
        let bottom = h - PAD - caption_h - x_label_h - x_ticks_h;
        let n = self.panels.len() as f32;
        let titles_h: f32 = self
            .panels
            .iter()
            .map(|p| {
                if p.title.is_some() {
                    line_height(font, PANEL_TITLE_SIZE) + 2.0
                } else {
                    0.0
                }
            })
            .sum();
        let plot_h = (bottom - top - titles_h - PANEL_GAP * (n - 1.0)) / n;
        if plot_h < MIN_PLOT {
            return None;
        }
        let mut plot_tops = Vec::with_capacity(self.panels.len());
        let mut y = top;
        for p in &self.panels {
            if p.title.is_some() {
                y += line_height(font, PANEL_TITLE_SIZE) + 2.0;
            }
            plot_tops.push(y);
            y += plot_h + PANEL_GAP;
        }
        Some(Bands {
            plot_tops,
            plot_h,
            bottom,
            x_ticks_h,
            caption_lines,
        })
    }

    /// The left edge of the plots, leaving room for the y tick labels and
    /// the y labels; and the size of the y labels (one for all panels, the
    /// largest at which every one fits its plot's height).
    fn left_margin(&self, font: &Font, y_ticks: &[Ticks], plot_h: f32) -> (f32, f32) {
        let tick_w = y_ticks
            .iter()
            .flat_map(|t| t.labels.iter())
            .map(|l| font.width(l, TICK_SIZE))
            .fold(0.0f32, f32::max);
        let y_label_size = self
            .panels
            .iter()
            .map(|p| fit_size(font, &p.y_label, LABEL_SIZE, plot_h))
            .fold(LABEL_SIZE, f32::min);
        let any_y_label = self.panels.iter().any(|p| !p.y_label.is_empty());
        let label_band = if any_y_label {
            line_height(font, y_label_size) + 6.0
        } else {
            0.0
        };
        (PAD + label_band + tick_w + TICK_LEN + 4.0, y_label_size)
    }

    /// Where each panel's legend goes. A legend too big for the inside of
    /// its plot goes outside, and so does an automatic one that would hide
    /// data in every corner (on the title line instead, if it fits there).
    fn legend_places(
        &self,
        font: &Font,
        w: f32,
        left: f32,
        bands: &Bands,
        x_range: Range,
        y_ranges: &[Range],
    ) -> Vec<Legend> {
        let inside_w = w - PAD - 10.0 - left;
        let plot_h = bands.plot_h;
        self.panels
            .iter()
            .zip(&bands.plot_tops)
            .zip(y_ranges)
            .map(|((p, &top), &yr)| {
                let (lw, lh) = legend_size(font, p);
                let inside = !matches!(p.legend, Legend::Outside | Legend::Hidden);
                let r = Rect {
                    x: left,
                    y: top,
                    w: inside_w,
                    h: plot_h,
                };
                let inside = inside && p.legend != Legend::Above;
                let too_big = inside && (lw > 0.6 * inside_w || lh > 0.9 * plot_h);
                let hides_data = p.legend == Legend::Auto
                    && best_corner(font, p, r, x_range, yr).1 > HIDDEN_DATA;
                let row_fits = p.title.as_deref().is_some_and(|t| {
                    font.width(t, PANEL_TITLE_SIZE) + 20.0 + legend_row_width(font, p)
                        <= inside_w - 20.0
                });
                if p.legend == Legend::Above && !row_fits {
                    Legend::Outside
                } else if (too_big || hides_data) && p.legend == Legend::Auto && row_fits {
                    Legend::Above
                } else if too_big || hides_data {
                    Legend::Outside
                } else {
                    p.legend
                }
            })
            .collect()
    }

    /// The right edge of the plots: room for the widest outside legend,
    /// else for half a tick label.
    fn right_edge(&self, font: &Font, legends: &[Legend], w: f32) -> f32 {
        let outside_w = self
            .panels
            .iter()
            .zip(legends)
            .filter(|(_, l)| **l == Legend::Outside)
            .map(|(p, _)| legend_size(font, p).0)
            .fold(0.0f32, f32::max);
        if outside_w > 0.0 {
            w - PAD - outside_w - 10.0
        } else {
            w - PAD - 10.0
        }
    }

    fn draw_title(&self, sc: &mut Scene, font: &Font, w: f32) {
        if !self.title.is_empty() {
            sc.text(
                Pt::new(w / 2.0, PAD + font.ascent(TITLE_SIZE)),
                &self.title,
                fit_size(font, &self.title, TITLE_SIZE, w - 2.0 * PAD),
                Anchor::Middle,
                TEXT,
            );
        }
    }

    /// The x label, centred under the plots (`left`, `plot_w`), then the
    /// caption's lines.
    fn draw_x_label_and_caption(
        &self,
        sc: &mut Scene,
        font: &Font,
        bands: &Bands,
        (left, plot_w): (f32, f32),
        w: f32,
    ) {
        let mut yb = bands.bottom + bands.x_ticks_h;
        if !self.x_label.is_empty() {
            yb += 4.0 + font.ascent(LABEL_SIZE);
            sc.text(
                Pt::new(left + plot_w / 2.0, yb),
                &self.x_label,
                fit_size(font, &self.x_label, LABEL_SIZE, w - 2.0 * PAD),
                Anchor::Middle,
                TEXT,
            );
            yb += font.descent(LABEL_SIZE);
        }
        if !bands.caption_lines.is_empty() {
            yb += 8.0;
            for line in &bands.caption_lines {
                yb += font.ascent(CAPTION_SIZE);
                sc.text(Pt::new(PAD, yb), line, CAPTION_SIZE, Anchor::Start, TEXT);
                yb += font.descent(CAPTION_SIZE) + 0.1 * line_height(font, CAPTION_SIZE);
            }
        }
    }
}

/// The figure's vertical layout, in logical px.
struct Bands {
    /// Top of each panel's plot.
    plot_tops: Vec<f32>,
    /// Height of every plot.
    plot_h: f32,
    /// Bottom of the last plot.
    bottom: f32,
    /// Room for the x tick labels under it.
    x_ticks_h: f32,
    /// The caption, wrapped to the width.
    caption_lines: Vec<String>,
}

/// Height of a line of text.
fn line_height(font: &Font, size: f32) -> f32 {
    font.ascent(size) + font.descent(size)
}

/// A panel's y range: fixed, or the points within the x range plus 5 %;
/// with the data's extent when automatic.
fn y_range(p: &Panel, x_range: Range) -> Result<(Range, Option<(f64, f64)>), PlotError> {
    if let Some((a, b)) = p.y_range {
        let r = Range::fixed(a, b).ok_or(PlotError::InvalidRange {
            axis: p.y_label.clone(),
            min: a,
            max: b,
        })?;
        return Ok((r, None));
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &p.series {
        for (x, y) in s.x.iter().zip(&s.y) {
            if x.is_finite() && y.is_finite() && *x >= x_range.min && *x <= x_range.max {
                lo = lo.min(*y);
                hi = hi.max(*y);
            }
        }
    }
    if lo > hi {
        // Nothing inside the x range: a neutral range.
        (lo, hi) = (0.0, 0.0);
    }
    let mut r = Range::auto(lo, hi, 0.05).ok_or(PlotError::InvalidRange {
        axis: p.y_label.clone(),
        min: lo,
        max: hi,
    })?;
    // The margin does not cross zero: data that are never negative (to
    // rounding) get no negative axis, nor the other way.
    let tiny = 1e-9 * (hi - lo);
    if lo >= -tiny && r.min < 0.0 && lo < hi {
        r.min = 0.0;
    }
    if hi <= tiny && r.max > 0.0 && lo < hi {
        r.max = 0.0;
    }
    Ok((r, Some((lo, hi))))
}

/// The y ticks of each panel, about one per 36 px. An automatic range
/// (`data` is its extent) widens to the ticks beyond its data, so that
/// every value drawn lies between two labelled ticks.
fn y_ticks(ranges: &mut [Range], data: &[Option<(f64, f64)>], plot_h: f32) -> Vec<Ticks> {
    let y_target = ((plot_h / 36.0).floor() as usize).clamp(2, 10);
    ranges
        .iter_mut()
        .zip(data)
        .map(|(r, data)| match *data {
            Some(extent) => widen_to_ticks(r, extent, y_target),
            None => ticks(*r, y_target),
        })
        .collect()
}

/// Widen `r` to the ticks just beyond the data `lo..hi`, at the step for
/// `target` ticks or the next finer 1-2-5 one if it widens the range less
/// (at most twice the ticks asked for). A value within 1 % of a step of a
/// tick counts as on it.
fn widen_to_ticks(r: &mut Range, (lo, hi): (f64, f64), target: usize) -> Ticks {
    let t = ticks(*r, target);
    let widened = |step: f64| {
        let below = (lo / step + 0.01).floor() * step;
        let above = (hi / step - 0.01).ceil() * step;
        (step, r.min.min(below), r.max.max(above))
    };
    let finer = nice_step(t.step / 2.5 * (1.0 + 1e-9));
    let best = [widened(t.step), widened(finer)]
        .into_iter()
        .filter(|(step, a, b)| (b - a) / step <= 2.0 * target as f64 + 1e-9)
        .min_by(|x, y| (x.2 - x.1).total_cmp(&(y.2 - y.1)))
        .unwrap_or(widened(t.step));
    if let Some(wide) = Range::fixed(best.1, best.2) {
        *r = wide;
    }
    ticks_with_step(*r, best.0)
}

/// x ticks: about one per 90 px, fewer if their labels would touch.
fn x_ticks(font: &Font, x_range: Range, plot_w: f32) -> Ticks {
    let mut xt = ticks(x_range, ((plot_w / 90.0).floor() as usize).max(2));
    for _ in 0..20 {
        let widest = xt
            .labels
            .iter()
            .map(|l| font.width(l, TICK_SIZE))
            .fold(0.0f32, f32::max);
        let step_px = (xt.step / x_range.span()) as f32 * plot_w;
        if step_px >= widest + 14.0 || xt.values.len() <= 2 {
            break;
        }
        xt = ticks_with_step(x_range, next_step(xt.step));
    }
    xt
}

/// The largest size up to `size` at which `text` fits in `room` px.
fn fit_size(font: &Font, text: &str, size: f32, room: f32) -> f32 {
    let w = font.width(text, size);
    if w <= room || w <= 0.0 {
        size
    } else {
        (size * room / w).max(7.0)
    }
}

fn finite_points(panels: &[Panel]) -> impl Iterator<Item = (f64, f64)> + '_ {
    panels
        .iter()
        .flat_map(|p| p.series.iter())
        .flat_map(|s| s.x.iter().copied().zip(s.y.iter().copied()))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

fn style_of(p: &Panel, i: usize) -> LineStyle {
    p.series[i].style.unwrap_or_else(|| LineStyle::nth(i))
}

#[allow(clippy::too_many_arguments)]
fn draw_panel(
    sc: &mut Scene,
    font: &Font,
    p: &Panel,
    legend: Legend,
    r: Rect,
    xr: Range,
    yr: Range,
    xt: &Ticks,
    yt: &Ticks,
    last: bool,
    y_label_size: f32,
) {
    let px = |x: f64| r.x + (xr.frac(x) as f32) * r.w;
    let py = |y: f64| r.bottom() - (yr.frac(y) as f32) * r.h;
    let grid = Stroke::solid(GRID, 0.8);
    let frame = Stroke::solid(FRAME, 1.0);

    if let Some(t) = &p.title {
        sc.text(
            Pt::new(r.x, r.y - font.descent(PANEL_TITLE_SIZE) - 2.0),
            t,
            fit_size(font, t, PANEL_TITLE_SIZE, r.w),
            Anchor::Start,
            TEXT,
        );
    }
    // Grid and zero line.
    for &v in &xt.values {
        let x = px(v);
        sc.line(Pt::new(x, r.y), Pt::new(x, r.bottom()), grid);
    }
    for &v in &yt.values {
        let y = py(v);
        sc.line(Pt::new(r.x, y), Pt::new(r.right(), y), grid);
    }
    if yr.min < 0.0 && yr.max > 0.0 {
        let y = py(0.0);
        sc.line(
            Pt::new(r.x, y),
            Pt::new(r.right(), y),
            Stroke::solid(ZERO, 1.0),
        );
    }

    // Series, clipped to the plot.
    let clip = Rect {
        x: r.x - 1.0,
        y: r.y - 1.0,
        w: r.w + 2.0,
        h: r.h + 2.0,
    };
    for (i, s) in p.series.iter().enumerate() {
        let st = style_of(p, i);
        let stroke = Stroke {
            color: st.color,
            width: st.width,
            dash: st.dash,
            round: true,
        };
        sc.group(&s.name);
        for run in runs(&s.x, &s.y) {
            let pts: Vec<Pt> = run.iter().map(|&(x, y)| Pt::new(px(x), py(y))).collect();
            if pts.len() == 1 {
                if clip.contains(pts[0]) {
                    sc.dot(pts[0], st.width * 1.3, st.color);
                }
                continue;
            }
            let pts = decimate(&pts, r.w);
            for line in clip_polyline(&pts, clip) {
                if line.len() >= 2 {
                    sc.polyline(&line, stroke);
                }
            }
        }
        sc.end_group();
    }

    // Frame, ticks, tick labels.
    sc.rect((r.x, r.y, r.w, r.h), None, Some(frame), 1.0);
    let tick_stroke = Stroke::solid(FRAME, 1.0);
    let cap = font.cap_height(TICK_SIZE);
    for (v, label) in yt.values.iter().zip(&yt.labels) {
        let y = py(*v);
        sc.line(Pt::new(r.x - TICK_LEN, y), Pt::new(r.x, y), tick_stroke);
        sc.text(
            Pt::new(r.x - TICK_LEN - 3.0, y + cap / 2.0),
            label,
            TICK_SIZE,
            Anchor::End,
            TEXT,
        );
    }
    for (v, label) in xt.values.iter().zip(&xt.labels) {
        let x = px(*v);
        sc.line(
            Pt::new(x, r.bottom()),
            Pt::new(x, r.bottom() + TICK_LEN),
            tick_stroke,
        );
        if last {
            // Keep the outermost labels inside the canvas.
            let half = font.width(label, TICK_SIZE) / 2.0;
            let x = x.clamp(half + 2.0, sc.width - half - 2.0);
            sc.text(
                Pt::new(x, r.bottom() + TICK_LEN + 3.0 + font.ascent(TICK_SIZE)),
                label,
                TICK_SIZE,
                Anchor::Middle,
                TEXT,
            );
        }
    }
    // y label, turned, centred on the plot.
    if !p.y_label.is_empty() {
        sc.vertical_text(
            Pt::new(PAD + font.ascent(y_label_size), r.y + r.h / 2.0),
            &p.y_label,
            y_label_size,
            TEXT,
        );
    }

    draw_legend(sc, font, p, legend, r, xr, yr);
}

/// Width and height of a panel's legend box.
fn legend_size(font: &Font, p: &Panel) -> (f32, f32) {
    let text_w = p
        .series
        .iter()
        .map(|s| font.width(&s.name, LEGEND_SIZE))
        .fold(0.0f32, f32::max);
    let row = LEGEND_ROW;
    (
        LEGEND_PAD * 2.0 + LEGEND_SAMPLE + 6.0 + text_w,
        LEGEND_PAD * 2.0 + row * p.series.len() as f32 - (row - font_line(font)),
    )
}

const LEGEND_ROW: f32 = 17.0;
/// Space between the entries of a legend in one row.
const LEGEND_GAP: f32 = 14.0;

/// Width of a panel's legend as one row ([`Legend::Above`]).
fn legend_row_width(font: &Font, p: &Panel) -> f32 {
    let w: f32 = p
        .series
        .iter()
        .map(|s| LEGEND_SAMPLE + 6.0 + font.width(&s.name, LEGEND_SIZE) + LEGEND_GAP)
        .sum();
    (w - LEGEND_GAP).max(0.0)
}
const LEGEND_PAD: f32 = 6.0;
const LEGEND_SAMPLE: f32 = 28.0;
const LEGEND_INSET: f32 = 6.0;
/// Samples (about 5 px apart) of data an automatic legend may cover before
/// it moves out of the plot.
const HIDDEN_DATA: usize = 12;

fn font_line(font: &Font) -> f32 {
    font.ascent(LEGEND_SIZE) + font.descent(LEGEND_SIZE)
}

/// Top-left corner of a legend box of `lw`×`lh` at `place` around plot `r`.
fn legend_origin(place: Legend, r: Rect, lw: f32, lh: f32) -> Pt {
    match place {
        Legend::TopLeft => Pt::new(r.x + LEGEND_INSET, r.y + LEGEND_INSET),
        Legend::BottomLeft => Pt::new(r.x + LEGEND_INSET, r.bottom() - LEGEND_INSET - lh),
        Legend::BottomRight => Pt::new(
            r.right() - LEGEND_INSET - lw,
            r.bottom() - LEGEND_INSET - lh,
        ),
        Legend::Outside => Pt::new(r.right() + 10.0, r.y),
        _ => Pt::new(r.right() - LEGEND_INSET - lw, r.y + LEGEND_INSET),
    }
}

/// The inside corner whose legend box covers the least data, and how much
/// it covers (in samples a few px apart).
fn best_corner(font: &Font, p: &Panel, r: Rect, xr: Range, yr: Range) -> (Legend, usize) {
    let (lw, lh) = legend_size(font, p);
    [
        Legend::TopRight,
        Legend::TopLeft,
        Legend::BottomRight,
        Legend::BottomLeft,
    ]
    .into_iter()
    .map(|c| {
        let o = legend_origin(c, r, lw, lh);
        let b = Rect {
            x: o.x,
            y: o.y,
            w: lw,
            h: lh,
        };
        (c, covered(p, &b, r, xr, yr))
    })
    .min_by_key(|&(_, n)| n)
    .unwrap_or((Legend::TopRight, 0))
}

fn draw_legend(
    sc: &mut Scene,
    font: &Font,
    p: &Panel,
    legend: Legend,
    r: Rect,
    xr: Range,
    yr: Range,
) {
    if legend == Legend::Hidden {
        return;
    }
    if legend == Legend::Above {
        // One row, right-aligned on the title's baseline.
        let base = r.y - font.descent(PANEL_TITLE_SIZE) - 2.0;
        let cap = font.cap_height(LEGEND_SIZE);
        let mut x = r.right() - legend_row_width(font, p);
        for (i, s) in p.series.iter().enumerate() {
            let st = style_of(p, i);
            let cy = base - cap / 2.0;
            sc.line(
                Pt::new(x, cy),
                Pt::new(x + LEGEND_SAMPLE, cy),
                Stroke {
                    color: st.color,
                    width: st.width,
                    dash: st.dash,
                    round: true,
                },
            );
            sc.text(
                Pt::new(x + LEGEND_SAMPLE + 6.0, base),
                &s.name,
                LEGEND_SIZE,
                Anchor::Start,
                TEXT,
            );
            x += LEGEND_SAMPLE + 6.0 + font.width(&s.name, LEGEND_SIZE) + LEGEND_GAP;
        }
        return;
    }
    let (lw, lh) = legend_size(font, p);
    let at = match legend {
        Legend::Auto => legend_origin(best_corner(font, p, r, xr, yr).0, r, lw, lh),
        other => legend_origin(other, r, lw, lh),
    };
    sc.rect(
        (at.x, at.y, lw, lh),
        Some(Color::WHITE),
        Some(Stroke::solid(Color::rgb(0xb0, 0xb0, 0xb0), 0.8)),
        0.88,
    );
    let cap = font.cap_height(LEGEND_SIZE);
    for (i, s) in p.series.iter().enumerate() {
        let st = style_of(p, i);
        let cy = at.y + LEGEND_PAD + font_line(font) / 2.0 + i as f32 * LEGEND_ROW;
        let x0 = at.x + LEGEND_PAD;
        sc.line(
            Pt::new(x0, cy),
            Pt::new(x0 + LEGEND_SAMPLE, cy),
            Stroke {
                color: st.color,
                width: st.width,
                dash: st.dash,
                round: true,
            },
        );
        sc.text(
            Pt::new(x0 + LEGEND_SAMPLE + 6.0, cy + cap / 2.0),
            &s.name,
            LEGEND_SIZE,
            Anchor::Start,
            TEXT,
        );
    }
}

/// How much of a panel's data falls in `b`: points, and for sparse series
/// points along the segments every few px.
fn covered(p: &Panel, b: &Rect, r: Rect, xr: Range, yr: Range) -> usize {
    let px = |x: f64, y: f64| {
        Pt::new(
            r.x + (xr.frac(x) as f32) * r.w,
            r.bottom() - (yr.frac(y) as f32) * r.h,
        )
    };
    let mut n = 0;
    for s in &p.series {
        let len = s.x.len().min(s.y.len());
        if len > 2000 {
            let step = (len / 4000).max(1);
            for k in (0..len).step_by(step) {
                if s.x[k].is_finite() && s.y[k].is_finite() && b.contains(px(s.x[k], s.y[k])) {
                    n += 1;
                }
            }
            continue;
        }
        for run in runs(&s.x, &s.y) {
            for (k, &(x, y)) in run.iter().enumerate() {
                let a = px(x, y);
                if b.contains(a) {
                    n += 1;
                }
                if let Some(&(x2, y2)) = run.get(k + 1) {
                    let c = px(x2, y2);
                    let d = ((c.x - a.x).hypot(c.y - a.y) / 5.0).min(400.0) as usize;
                    for m in 1..d {
                        let t = m as f32 / d as f32;
                        if b.contains(Pt::new(a.x + t * (c.x - a.x), a.y + t * (c.y - a.y))) {
                            n += 1;
                        }
                    }
                }
            }
        }
    }
    n
}
