//! Progress of long work on stderr: a bar with an estimate on a terminal; on a pipe (logs, CI)
//! a plain line at most every few seconds, in order, and none for work that ends quickly.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between plain progress lines (and before the first one).
const LINE_INTERVAL: Duration = Duration::from_secs(2);

/// A progress report for one stage. Safe to update from worker threads.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    label: String,
    start: Instant,
    /// Plain mode: when the last line was printed, and the percentage it showed.
    last: Mutex<(Instant, usize)>,
}

impl Progress {
    #[must_use]
    pub fn new(label: &str) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>10} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b.set_prefix(label.to_string());
            b
        });
        let start = Instant::now();
        Self { bar, label: label.to_string(), start, last: Mutex::new((start, 0)) }
    }

    /// A report in plain lines even on a terminal (for work that runs beside other work).
    #[must_use]
    pub fn lines(label: &str) -> Self {
        let start = Instant::now();
        Self { bar: None, label: label.to_string(), start, last: Mutex::new((start, 0)) }
    }

    pub fn update(&self, done: usize, total: usize) {
        if let Some(b) = &self.bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
            return;
        }
        let percent = (done * 100).checked_div(total).unwrap_or(100);
        // One lock for the test and the print, so lines never come out of order.
        let Ok(mut last) = self.last.lock() else { return };
        let now = Instant::now();
        if percent > last.1 && now - last.0 >= LINE_INTERVAL && percent < 100 {
            let elapsed = (now - self.start).as_secs_f64();
            let eta = if done == 0 { f64::NAN } else { elapsed * (total - done) as f64 / done as f64 };
            eprintln!("{}: {percent:>3}% ({done}/{total}) {elapsed:.1} s, about {eta:.0} s left", self.label);
            *last = (now, percent);
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl sightline::compile::CompileObserver for Progress {
    fn progress(&self, _stage: &str, done: usize, total: usize) {
        self.update(done, total);
    }

    fn warning(&self, warning: &sightline::diag::Warning) {
        if let Some(b) = &self.bar {
            b.suspend(|| eprintln!("{warning}"));
        } else {
            eprintln!("{warning}");
        }
    }
}
