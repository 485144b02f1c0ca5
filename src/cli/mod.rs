//! The command line: one file per subcommand, each holding its arguments next to its
//! body; [`options`] holds the argument groups several subcommands share.

mod align;
mod console;
mod eval;
mod info;
mod models;
mod options;
mod pairs;
mod render;
mod run;
mod score;
mod shell;
mod synth;
mod view;

use clap::{Parser, Subcommand};

/// Room layout from a few unposed photos (after Plane-DUSt3R): floor, ceiling, walls,
/// their lines and junctions. Without a subcommand, opens the viewer.
#[derive(Parser, Debug)]
#[command(name = "roomlayout", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Say nothing but warnings and errors: no progress, no summary (`--json -` still
    /// writes its JSON).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// Say more: the details behind the summary (each view, wall and room).
    #[arg(short, long, global = true)]
    verbose: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Open the desktop viewer/editor on PATH, or on the built-in demo room.
    View(view::ViewArgs),
    /// Reconstruct a room's layout and export layout.json, layout.obj, layout.glb, cloud.ply, the floor plan (floorplan.svg, floorplan.dxf), the cameras as a COLMAP model (colmap/) and as nerfstudio's transforms.json.
    Run(run::RunArgs),
    /// Evaluate on every room of a Structured3D-format dataset.
    Eval(eval::EvalArgs),
    /// Write the oracle's pair predictions of a Structured3D room as a pairs.npz (DUSt3R's
    /// pairwise output, with the room's cameras as gt_world_from_cam), for other tools.
    Pairs(pairs::PairsArgs),
    /// Score a layout made by any tool against a Structured3D room's ground truth, as
    /// `eval` scores ours: LAYOUT is a layout.json, or any JSON with `cameras` (each with a
    /// row-major `world_from_cam`, in view order) and `planes` (each with `normal`, `offset`).
    Score(score::ScoreArgs),
    /// Global alignment of a pairs.npz: cameras, focal lengths and fused pointmaps.
    Align(align::AlignArgs),
    /// Render the app's panels of a reconstruction to PNG, with no window or display.
    Render(render::RenderArgs),
    /// Generate synthetic rooms with exact ground truth in the Structured3D format.
    Synth(synth::SynthArgs),
    /// Print which ONNX runtime is active and which models are configured, each checked.
    Models(models::ModelsArgs),
    /// Print what a path holds: scenes, rooms, views, image sizes, planes by kind.
    Info(info::InfoArgs),
    /// Print the shell completion script for SHELL (bash, zsh, fish, elvish, powershell).
    Completions(shell::CompletionsArgs),
    /// Print the manual page (roff; `roomlayout man | man -l -`), or write every command's.
    Man(shell::ManArgs),
}

/// Runs the parsed command line; no subcommand opens the viewer on the demo room.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    let command = match cli.command {
        Some(command) => command,
        None => Cli::try_parse_from(["roomlayout", "view"])?
            .command
            .ok_or_else(|| anyhow::anyhow!("no default command"))?,
    };
    let console = console::Console::new(match (cli.quiet, cli.verbose) {
        (true, _) => console::Verbosity::Quiet,
        (false, true) => console::Verbosity::Verbose,
        (false, false) => console::Verbosity::Normal,
    });
    match command {
        Command::View(args) => view::view(args, console),
        Command::Run(args) => run::run(args, console),
        Command::Eval(args) => eval::eval(args, console),
        Command::Pairs(args) => pairs::pairs(args, console),
        Command::Score(args) => score::score(args, console),
        Command::Align(args) => align::align(args, console),
        Command::Render(args) => render::render(args, console),
        Command::Synth(args) => synth::synth(args, console),
        Command::Models(args) => models::models(args, console),
        Command::Info(args) => info::info(args, console),
        Command::Completions(args) => shell::completions(args),
        Command::Man(args) => shell::man(args),
    }
}
