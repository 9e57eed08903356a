//! `hcr-explorer`: see `hcr-explorer --help` and the README.
//!
//! The binary is the one place where the command line and the explorer meet: it parses the
//! arguments and hands a command to [`hcr_explorer::cli`], the window and the screenshot to
//! [`hcr_explorer::app`].

use std::io::Write as _;
use std::process::ExitCode;

use clap::Parser;
use hcr_explorer::cli::{self, Cli, Command};

fn main() -> ExitCode {
    let args = match Cli::try_parse() {
        Ok(args) => args,
        Err(e) => return usage_error(&e),
    };
    // Ctrl-C or SIGTERM removes this run's temporary files before it exits.
    hcr_explorer::output::write::remove_temporaries_on_signal();
    let result = match &args.command {
        None => {
            quiet_graphics_stack();
            window(&args)
        }
        Some(Command::Screenshot(s)) => {
            quiet_graphics_stack();
            screenshot(s)
        }
        Some(c) => {
            // Still one thread. Not for the window: it builds its scene's buffers every frame,
            // and a fixed threshold maps and unmaps them each time.
            hcr_explorer::units::return_freed_memory();
            cli::run(c)
        }
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            // A broken stderr has nowhere left to say so: the exit code still does.
            let _ = writeln!(std::io::stderr(), "error: {}", message(&e));
            ExitCode::from(2)
        }
    }
}

/// Without `XDG_RUNTIME_DIR` (a plain `ssh` or `su` session, CI, a container) the graphics
/// stack's Wayland probe prints "error: XDG_RUNTIME_DIR is invalid or not set" twice before
/// falling back, on every start, although nothing is wrong. Where it is unset, a private folder
/// (mode 700) of the temporary directory stands in. Called first, while the program has one
/// thread.
fn quiet_graphics_stack() {
    #[cfg(all(target_os = "linux", feature = "gui"))]
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt};
        // SAFETY: getuid has no preconditions and touches no memory.
        let uid = unsafe { libc::getuid() };
        let dir = std::env::temp_dir().join(format!("hcr-explorer-runtime-{uid}"));
        let made = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        // Only a folder of ours that no one else can enter: otherwise the probe just says its line.
        let ours = std::fs::symlink_metadata(&dir)
            .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.mode() & 0o077 == 0);
        if (made.is_ok() || dir.exists()) && ours {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}

/// A command line clap refuses: help and version as clap prints them; anything else on one
/// line (clap's several lines joined: the message, the arguments it names, its tip), exit 2.
fn usage_error(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    let rendered = e.render().to_string();
    let parts: Vec<String> = rendered
        .split("\n\n")
        .filter(|p| !p.starts_with("Usage:") && !p.starts_with("For more information"))
        .map(|p| {
            p.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .filter(|p| !p.is_empty())
        .collect();
    let line = parts.join("; ");
    let line = line.strip_prefix("error: ").unwrap_or(&line);
    let _ = writeln!(std::io::stderr(), "error: {line} (see --help)");
    ExitCode::from(2)
}

/// The error and its causes on one line, each cause once: a cause that a message above it
/// already quotes (a range error inside "pair \"HCR\": …") is not repeated.
fn message(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        if !out.contains(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
    }
    out
}

#[cfg(feature = "gui")]
fn window(args: &Cli) -> anyhow::Result<ExitCode> {
    let study = cli::load_study(args.window.config.as_deref())?;
    hcr_explorer::app::window::run_explorer(
        study,
        args.window.bench_frames,
        closeup_mode(args.window.closeup),
    )?;
    Ok(ExitCode::SUCCESS)
}

/// The close-up the command line asks for, as the explorer names it.
#[cfg(feature = "gui")]
fn closeup_mode(arg: cli::args::CloseupArg) -> hcr_explorer::app::CloseupMode {
    match arg {
        cli::args::CloseupArg::Running => hcr_explorer::app::CloseupMode::Running,
        cli::args::CloseupArg::Paper => hcr_explorer::app::CloseupMode::PaperPair,
        cli::args::CloseupArg::Off => hcr_explorer::app::CloseupMode::Off,
    }
}

#[cfg(feature = "gui")]
fn screenshot(args: &cli::args::ScreenshotArgs) -> anyhow::Result<ExitCode> {
    use hcr_explorer::study::fields;
    let speed = cli::check_option("--speed", fields::SPEED, args.speed)?;
    for (option, v) in [("--width", args.width), ("--height", args.height)] {
        cli::check_option(option, fields::PIXELS, f64::from(v))?;
    }
    let study = args.study.load()?;
    study.select(std::slice::from_ref(&args.design))?;
    // The design's mesh stiffness first, as every command computes it: a design the model
    // refuses (a helix angle) is a one-line error here, not a window waiting for a state.
    if let Some(d) = study.design(&args.design) {
        hcr_explorer::study::designs::tvms(&study, d)?;
    }
    hcr_explorer::app::headless::screenshot_of(
        study,
        &args.design,
        speed,
        [args.width, args.height],
        &args.out,
        !args.no_sweep,
        args.map.as_deref(),
        closeup_mode(args.closeup),
        match args.view {
            cli::args::FramingArg::Mesh => hcr_explorer::app::Framing::Mesh,
            cli::args::FramingArg::Gearbox => hcr_explorer::app::Framing::Gearbox,
        },
    )?;
    let _ = writeln!(std::io::stderr(), "wrote {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "gui"))]
fn window(_args: &Cli) -> anyhow::Result<ExitCode> {
    use clap::CommandFactory;
    let _ = writeln!(
        std::io::stderr(),
        "this build has no explorer window (built without the `gui` feature); the commands:"
    );
    Cli::command().print_help()?;
    let _ = writeln!(std::io::stdout());
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "gui"))]
fn screenshot(_args: &cli::args::ScreenshotArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("this build has no explorer (built without the `gui` feature): no screenshot")
}
