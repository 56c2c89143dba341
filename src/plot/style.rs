//! Sizes, fonts and colours shared by all figures.

use plotters::style::RGBColor;

/// Titles of a figure and its axes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Labels {
    /// Caption above the plot.
    pub title: String,
    /// x-axis description.
    pub x: String,
    /// y-axis description.
    pub y: String,
}

impl Labels {
    /// Labels from a title and the two axis descriptions.
    pub fn new(title: impl Into<String>, x: impl Into<String>, y: impl Into<String>) -> Self {
        Labels { title: title.into(), x: x.into(), y: y.into() }
    }
}

/// Layout and colours of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureStyle {
    /// Width of the SVG, pixels.
    pub width: u32,
    /// Height of the SVG, pixels (arena figures and heat maps derive theirs
    /// from the arena's aspect ratio, within `min_height..=max_height`).
    pub height: u32,
    /// Smallest height of an aspect-ratio figure, pixels.
    pub min_height: u32,
    /// Largest height of an aspect-ratio figure, pixels.
    pub max_height: u32,
    /// Blank border around the figure, pixels.
    pub margin: u32,
    /// Height of the x-axis label area, pixels.
    pub x_label_area: u32,
    /// Width of the y-axis label area, pixels.
    pub y_label_area: u32,
    /// Width of a heat map's colour bar including its labels, pixels.
    pub colour_bar_width: u32,
    /// Font family written into the SVG (the viewer resolves it).
    pub font_family: String,
    /// Caption size, pixels.
    pub title_size: u32,
    /// Axis and legend text size, pixels.
    pub label_size: u32,
    /// Width of chart lines, pixels.
    pub line_width: u32,
    /// Opacity of one path in an arena drawing (many overlap).
    pub path_opacity: f64,
    /// Opacity of histogram bars (two overlap).
    pub bar_opacity: f64,
    /// Series and path-group colours, used in order and repeated.
    pub palette: Vec<RGBColor>,
    /// Region (start, goal, ...) colours, used in order and repeated.
    pub region_palette: Vec<RGBColor>,
    /// Wall colour.
    pub wall_colour: RGBColor,
    /// Heat-map colour of cells without a value.
    pub missing_colour: RGBColor,
    /// Number of colour steps drawn in a colour bar.
    pub colour_bar_steps: usize,
}

impl Default for FigureStyle {
    fn default() -> Self {
        FigureStyle {
            width: 800,
            height: 500,
            min_height: 300,
            max_height: 1000,
            margin: 12,
            x_label_area: 45,
            y_label_area: 60,
            colour_bar_width: 110,
            font_family: "sans-serif".to_string(),
            title_size: 20,
            label_size: 14,
            line_width: 2,
            path_opacity: 0.45,
            bar_opacity: 0.45,
            // Tableau 10: distinct on white and for common colour blindness.
            palette: vec![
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
            ],
            // Start and goal in colours no path group has.
            region_palette: vec![RGBColor(148, 103, 189), RGBColor(214, 39, 40)],
            wall_colour: RGBColor(40, 40, 40),
            missing_colour: RGBColor(200, 200, 200),
            colour_bar_steps: 64,
        }
    }
}

impl FigureStyle {
    /// Colour of series or group `index`.
    pub fn colour(&self, index: usize) -> RGBColor {
        pick(&self.palette, index)
    }

    /// Colour of region `index`.
    pub fn region_colour(&self, index: usize) -> RGBColor {
        pick(&self.region_palette, index)
    }

    /// Figure height that gives the plotting area the aspect ratio of an
    /// `x_span` by `y_span` rectangle, within the style's bounds.
    /// `extra_width` is taken off the width first (a colour bar).
    pub fn aspect_height(&self, x_span: f64, y_span: f64, extra_width: u32) -> u32 {
        let plot_width = self.width.saturating_sub(2 * self.margin + self.y_label_area + extra_width) as f64;
        let chrome = 2 * self.margin + self.x_label_area + 2 * self.title_size;
        let plot_height = if x_span > 0.0 { plot_width * y_span / x_span } else { plot_width };
        // Rounding to whole pixels is all that is wanted here.
        let height = (plot_height.round().max(0.0) as u32).saturating_add(chrome);
        height.clamp(self.min_height, self.max_height)
    }

    /// The caption font.
    pub(crate) fn title_font(&self) -> (&str, u32) {
        (self.font_family.as_str(), self.title_size)
    }

    /// The axis and legend font.
    pub(crate) fn label_font(&self) -> (&str, u32) {
        (self.font_family.as_str(), self.label_size)
    }
}

fn pick(palette: &[RGBColor], index: usize) -> RGBColor {
    if palette.is_empty() {
        RGBColor(0, 0, 0)
    } else {
        palette[index % palette.len()]
    }
}
