//! What a command says on the terminal: `-q` keeps only warnings and errors, `-v` adds
//! the details; `--json -` sends the JSON alone to stdout and the text to stderr.
//! Colour: clap's help and errors are coloured only on a terminal and never with
//! `NO_COLOR` set (anstream's rule); nothing else this program prints has colour.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::ProgressBar;

/// How much a command says (`-q`, none, `-v`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Verbosity {
    /// Warnings and errors only: no progress, no summary.
    Quiet,
    /// The summary and progress on a terminal.
    Normal,
    /// The summary and the details behind it (per view, per wall, per room).
    Verbose,
}

/// Where a command's text goes, and how much of it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Console {
    verbosity: Verbosity,
    /// stdout carries JSON (`--json -`): the text goes to stderr.
    text_to_stderr: bool,
}

impl Console {
    /// A console at this verbosity, writing its text to stdout.
    pub(super) fn new(verbosity: Verbosity) -> Self {
        Console {
            verbosity,
            text_to_stderr: false,
        }
    }

    /// This console, with its text moved to stderr when `json` is stdout.
    pub(super) fn for_json(self, json: Option<&JsonTarget>) -> Self {
        Console {
            text_to_stderr: self.text_to_stderr || matches!(json, Some(JsonTarget::Stdout)),
            ..self
        }
    }

    /// Prints a line of the summary (not with `-q`).
    pub(super) fn say(&self, line: impl std::fmt::Display) {
        if self.verbosity >= Verbosity::Normal {
            self.emit(&line.to_string());
        }
    }

    /// Prints a note on stderr, beside the summary (not with `-q`): what a run is about
    /// to do, which runtime it uses.
    pub(super) fn note(&self, line: impl std::fmt::Display) {
        if self.verbosity >= Verbosity::Normal {
            eprintln!("{line}");
        }
    }

    /// Prints a line of detail (only with `-v`).
    pub(super) fn detail(&self, line: impl std::fmt::Display) {
        if self.verbosity >= Verbosity::Verbose {
            self.emit(&line.to_string());
        }
    }

    /// Prints a warning on stderr, whatever the verbosity.
    #[cfg_attr(not(any(feature = "onnx", feature = "gui")), allow(dead_code))]
    pub(super) fn warn(&self, line: impl std::fmt::Display) {
        eprintln!("warning: {line}");
    }

    /// Whether details are printed (`-v`), for a caller that would compute them.
    pub(super) fn verbose(&self) -> bool {
        self.verbosity >= Verbosity::Verbose
    }

    /// A progress bar or spinner: `bar` as given on a terminal, hidden with `-q`
    /// (indicatif itself hides it when stderr is not a terminal).
    pub(super) fn progress(&self, bar: ProgressBar) -> ProgressBar {
        if self.verbosity == Verbosity::Quiet {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        bar
    }

    fn emit(&self, line: &str) {
        if self.text_to_stderr {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    }
}

/// Where `--json` writes: a file, or stdout (`-`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum JsonTarget {
    /// `--json -`: the JSON alone on stdout.
    Stdout,
    /// `--json FILE`: written atomically (a failed write leaves the old file).
    File(PathBuf),
}

impl JsonTarget {
    /// `-` is stdout; anything else a file path.
    pub(super) fn parse(text: &str) -> Result<JsonTarget, String> {
        match text {
            "" => Err("expected a file path, or `-` for stdout".to_string()),
            "-" => Ok(JsonTarget::Stdout),
            path => Ok(JsonTarget::File(PathBuf::from(path))),
        }
    }

    /// Writes `value` (pretty-printed) here; a file's path is then said as `what: PATH`.
    pub(super) fn write(
        &self,
        value: &serde_json::Value,
        what: &str,
        console: &Console,
    ) -> anyhow::Result<()> {
        let mut bytes =
            serde_json::to_vec_pretty(value).with_context(|| format!("serialising the {what}"))?;
        match self {
            JsonTarget::Stdout => {
                use std::io::Write as _;
                bytes.push(b'\n');
                let mut stdout = std::io::stdout().lock();
                stdout
                    .write_all(&bytes)
                    .and_then(|()| stdout.flush())
                    .with_context(|| format!("writing the {what} to stdout"))?;
            }
            JsonTarget::File(path) => {
                roomlayout::io::write_atomic(path, &bytes)?;
                console.say(format!("{what}: {}", path.display()));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dash_is_stdout_and_anything_else_a_file() {
        assert_eq!(JsonTarget::parse("-"), Ok(JsonTarget::Stdout));
        assert_eq!(
            JsonTarget::parse("out/report.json"),
            Ok(JsonTarget::File(PathBuf::from("out/report.json")))
        );
        assert!(JsonTarget::parse("").is_err());
    }

    #[test]
    fn json_on_stdout_moves_the_text_to_stderr() {
        let console = Console::new(Verbosity::Normal);
        assert!(!console.text_to_stderr);
        assert!(!console.for_json(None).text_to_stderr);
        let file = JsonTarget::File(PathBuf::from("r.json"));
        assert!(!console.for_json(Some(&file)).text_to_stderr);
        assert!(console.for_json(Some(&JsonTarget::Stdout)).text_to_stderr);
    }

    #[test]
    fn quiet_hides_progress_and_verbose_shows_details() {
        let quiet = Console::new(Verbosity::Quiet);
        assert!(quiet.progress(ProgressBar::new(3)).is_hidden());
        assert!(!quiet.verbose());
        assert!(Console::new(Verbosity::Verbose).verbose());
        assert!(!Console::new(Verbosity::Normal).verbose());
    }
}
