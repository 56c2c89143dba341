//! Histograms of several distributions overlaid on shared bins.

use plotters::prelude::*;

use super::legend::{self, Entry, Swatch};
use super::{axes, bounds, padded, render, Figure, FigureStyle, Labels, PlotError, Ticks};

/// Fraction of the tallest bar left blank above it.
const BAR_HEADROOM: f64 = 0.1;

/// One named set of values to bin.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Legend entry.
    pub name: String,
    /// The values.
    pub values: Vec<f64>,
}

impl Sample {
    /// A sample from a name and its values.
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Self {
        Sample { name: name.into(), values }
    }
}

/// Overlaid histograms: every sample is binned on the same edges spanning
/// all values, and drawn as translucent bars with an outline.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// Title and axis descriptions (the y description should say whether
    /// it is a count or a density).
    pub labels: Labels,
    /// The samples, coloured by position in the style's palette.
    pub samples: Vec<Sample>,
    /// Number of equal-width bins.
    pub bins: usize,
    /// Scale every sample to unit area (compare samples of different size).
    pub density: bool,
}

impl Histogram {
    /// Densities of `samples` over `bins` bins.
    pub fn new(labels: Labels, samples: Vec<Sample>, bins: usize) -> Self {
        Histogram { labels, samples, bins, density: true }
    }

    /// Left edge, bin width and per-sample bar heights.
    fn binned(&self) -> Result<(f64, f64, Vec<Vec<f64>>), PlotError> {
        let title = self.labels.title.as_str();
        for s in &self.samples {
            if s.values.iter().any(|v| !v.is_finite()) {
                return Err(PlotError::non_finite(title, &s.name));
            }
        }
        if self.bins == 0 {
            return Err(PlotError::empty(title, "zero bins"));
        }
        let Some((lo, hi)) = bounds(self.samples.iter().flat_map(|s| s.values.iter().copied())) else {
            return Err(PlotError::empty(title, "no values in any sample"));
        };
        let width = (hi - lo) / self.bins as f64;
        let heights = self
            .samples
            .iter()
            .map(|s| {
                let mut counts = vec![0.0; self.bins];
                for v in &s.values {
                    // Truncation picks the bin; the maximum falls into the last.
                    let bin = (((v - lo) / width) as usize).min(self.bins - 1);
                    counts[bin] += 1.0;
                }
                if self.density && !s.values.is_empty() {
                    let scale = 1.0 / (s.values.len() as f64 * width);
                    counts.iter_mut().for_each(|c| *c *= scale);
                }
                counts
            })
            .collect();
        Ok((lo, width, heights))
    }
}

impl Figure for Histogram {
    fn to_svg(&self, style: &FigureStyle) -> Result<String, PlotError> {
        let title = self.labels.title.as_str();
        let (lo, width, heights) = self.binned()?;
        let top = heights.iter().flatten().fold(0.0_f64, |a, &b| a.max(b));
        let top = if top > 0.0 { top * (1.0 + BAR_HEADROOM) } else { 1.0 };
        let xs = padded((lo, lo + width * self.bins as f64), BAR_HEADROOM / 2.0);
        let entries: Vec<Entry> = self
            .samples
            .iter()
            .enumerate()
            .map(|(i, s)| {
                Entry::new(s.name.as_str(), Swatch::Bar(style.colour(i).mix(style.bar_opacity), style.colour(i)))
            })
            .collect();
        let height = style.height + legend::height(&entries, style, style.width);
        let err = PlotError::draw(title);
        render(title, style.width, height, |root| {
            let plot = legend::below(root, &entries, style, title)?;
            let mut chart = axes(&plot, &self.labels, style, (xs, (0.0, top)), true, Ticks::Decimal)?;
            for (i, bars) in heights.iter().enumerate() {
                let colour = style.colour(i);
                let fill = colour.mix(style.bar_opacity).filled();
                let edge = colour.stroke_width(1);
                let rect = |(b, &h): (usize, &f64)| {
                    let x0 = lo + b as f64 * width;
                    [(x0, 0.0), (x0 + width, h)]
                };
                chart.draw_series(bars.iter().enumerate().map(|bar| Rectangle::new(rect(bar), fill))).map_err(&err)?;
                chart.draw_series(bars.iter().enumerate().map(|bar| Rectangle::new(rect(bar), edge))).map_err(&err)?;
            }
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_svg::svg_texts;
    use super::*;

    #[test]
    fn densities_integrate_to_one_and_share_edges() {
        let h = Histogram::new(
            Labels::new("speeds", "m/s", "density"),
            vec![Sample::new("a", vec![0.0, 0.5, 1.0, 1.0]), Sample::new("b", vec![2.0])],
            4,
        );
        let (lo, width, heights) = h.binned().unwrap();
        assert_eq!(lo, 0.0);
        assert_eq!(width, 0.5);
        for bars in &heights {
            let area: f64 = bars.iter().map(|b| b * width).sum();
            assert!((area - 1.0).abs() < 1e-12);
        }
        assert_eq!(heights[0], vec![0.5, 0.5, 1.0, 0.0]);
        assert_eq!(heights[1], vec![0.0, 0.0, 0.0, 2.0]);
        let svg = h.to_svg(&FigureStyle::default()).unwrap();
        let texts = svg_texts(&svg);
        assert!(texts.iter().any(|t| t == "a") && texts.iter().any(|t| t == "b"));
    }

    #[test]
    fn rejects_infinite_values() {
        let h = Histogram::new(Labels::default(), vec![Sample::new("a", vec![f64::INFINITY])], 3);
        assert!(matches!(h.binned(), Err(PlotError::NonFinite { .. })));
    }
}
