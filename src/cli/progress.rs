//! Progress of long work: an indicatif bar on a terminal, and plain lines
//! on stderr when it is not one (a log file, a pipe, a batch job), where a
//! bar would show nothing: one line at most every [`PLAIN_INTERVAL`] and
//! one when the work ends.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// Least time between two plain progress lines.
const PLAIN_INTERVAL: Duration = Duration::from_secs(10);

/// A progress display for `total` units of work.
pub struct Progress {
    bar: ProgressBar,
    unit: String,
    plain: Option<Plain>,
}

/// The state of plain-line progress.
struct Plain {
    started: Instant,
    last_line: std::cell::Cell<Instant>,
}

impl Progress {
    /// Progress over `total` units named `unit`.
    pub fn new(total: u64, unit: &str) -> Self {
        let bar = ProgressBar::new(total);
        let template = format!("{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{eta}} left) {{msg}}");
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style.progress_chars("=> "));
        }
        let plain = (!std::io::stderr().is_terminal())
            .then(|| Plain { started: Instant::now(), last_line: std::cell::Cell::new(Instant::now()) });
        Self { bar, unit: unit.to_string(), plain }
    }

    /// Sets the units done.
    pub fn set_position(&self, done: u64) {
        self.bar.set_position(done);
        self.plain_line(false);
    }

    /// Adds `delta` units done.
    pub fn inc(&self, delta: u64) {
        self.bar.inc(delta);
        self.plain_line(false);
    }

    /// Sets the message shown after the count.
    pub fn set_message(&self, message: String) {
        self.bar.set_message(message);
    }

    /// Ends the display (a plain line says how far the work got).
    pub fn finish_and_clear(&self) {
        self.plain_line(true);
        self.bar.finish_and_clear();
    }

    fn plain_line(&self, last: bool) {
        let Some(plain) = &self.plain else { return };
        if !last && plain.last_line.get().elapsed() < PLAIN_INTERVAL {
            return;
        }
        plain.last_line.set(Instant::now());
        let message = self.bar.message();
        let message = if message.is_empty() { String::new() } else { format!(", {message}") };
        noteln!(
            "progress: {}/{} {} after {:.1} s{message}",
            self.bar.position(),
            self.bar.length().unwrap_or(0),
            self.unit,
            plain.started.elapsed().as_secs_f64()
        );
    }
}
