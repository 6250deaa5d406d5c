//! The study's progress on stderr: a bar on a terminal; elsewhere (a CI log, a pipe, a
//! Python caller) one line per stage when it ends, with how long it took.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::Instant;

pub struct Stages {
    bar: ProgressBar,
    lines: bool,
    current: Option<(String, Instant)>,
    pub start: Instant,
}

impl Stages {
    pub fn new() -> Self {
        let capturing = crate::console::capturing();
        let target = if capturing {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        };
        let bar = ProgressBar::with_draw_target(Some(1), target);
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg:24} [{bar:30}] {pos}/{len} {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        Stages {
            bar,
            lines: capturing || !std::io::IsTerminal::is_terminal(&std::io::stderr()),
            current: None,
            start: Instant::now(),
        }
    }

    /// `done` of `total` steps of `stage`; a new stage ends the one before.
    pub fn update(&mut self, stage: &str, done: usize, total: usize) {
        if self.current.as_ref().is_none_or(|(s, _)| s != stage) {
            self.end_stage();
            self.current = Some((stage.to_string(), Instant::now()));
            self.bar.set_message(stage.to_string());
        }
        self.bar.set_length(total as u64);
        self.bar.set_position(done as u64);
    }

    fn end_stage(&mut self) {
        if let Some((stage, t)) = self.current.take()
            && self.lines
        {
            crate::console::note(&format!("{stage}: {:.1} s", t.elapsed().as_secs_f64()));
        }
    }

    /// Ends the last stage and clears the bar; the seconds since the start.
    pub fn finish(&mut self) -> f64 {
        self.end_stage();
        self.bar.finish_and_clear();
        self.start.elapsed().as_secs_f64()
    }
}

impl Drop for Stages {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
