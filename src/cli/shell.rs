//! `roomlayout completions SHELL` and `roomlayout man`: shell completions and manual pages
//! generated from the same clap definition as `--help`, so they never fall behind it.

use std::path::PathBuf;

use anyhow::Context;
use clap::CommandFactory;

/// The arguments of `completions`.
#[derive(clap::Args, Debug)]
pub(super) struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// The arguments of `man`.
#[derive(clap::Args, Debug)]
pub(super) struct ManArgs {
    /// Write one page a command (`roomlayout.1`, `roomlayout-run.1`, …) into this folder
    /// instead of printing the main page (`roomlayout man | man -l -`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Prints the completion script of `args.shell` (e.g. `roomlayout completions bash >
/// ~/.local/share/bash-completion/completions/roomlayout`).
pub(super) fn completions(args: CompletionsArgs) -> anyhow::Result<()> {
    let mut command = super::Cli::command();
    clap_complete::generate(
        args.shell,
        &mut command,
        "roomlayout",
        &mut std::io::stdout(),
    );
    Ok(())
}

/// Prints the main manual page (roff), or writes every command's into `args.out`.
pub(super) fn man(args: ManArgs) -> anyhow::Result<()> {
    let command = super::Cli::command();
    match args.out {
        Some(dir) => {
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("{}: could not create the folder", dir.display()))?;
            clap_mangen::generate_to(command, &dir)
                .with_context(|| format!("{}: could not write the manual pages", dir.display()))?;
            println!("wrote the manual pages into {}", dir.display());
        }
        None => {
            let mut page = Vec::new();
            clap_mangen::Man::new(command)
                .render(&mut page)
                .context("rendering the manual page")?;
            std::io::Write::write_all(&mut std::io::stdout(), &page)
                .context("writing the manual page")?;
        }
    }
    Ok(())
}
