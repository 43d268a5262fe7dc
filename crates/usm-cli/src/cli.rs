//! The command line: what each subcommand takes, with its help text ([`clap`] derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use usm_scenario::ControllerKind;
use usm_scenario::parse::Override;
use usm_studies::figures::Figure;
use usm_studies::fit;
use usm_studies::sweep::Shard;

use crate::render::ImageFormat;

#[derive(Parser)]
#[command(
    name = "usm-cli",
    version,
    about = "Simulate ISMC-NN, ISMC and PID control of a piezoelectric ultrasonic motor",
    after_help = "Examples:\n  usm-cli run configs/paper.toml\n  usm-cli run configs/paper.toml --csv paper.csv --set controller.ismc-nn.k1=12\n  usm-cli compare configs/realistic.toml\n  usm-cli check configs/mismatch.toml\n  usm-cli describe plant.friction.karnopp\n  usm-cli analyze configs/realistic.toml\n  usm-cli run configs/paper.toml --plot figures\n  usm-cli fit --vs auto --plot fit.svg\n  usm-cli sweep configs/sweep.toml --csv sweep.csv --plot figures\n\nExit status: 0 success; 1 a file cannot be read or written, or the simulation failed or\ndiverged; 2 a bad scenario or bad arguments; 129, 130, 143 stopped by SIGHUP, SIGINT (Ctrl-C),\nSIGTERM (no trace is left); 141 stdout closed by its reader."
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Run a scenario, print its metrics and write its trace.
    #[command(
        after_help = "Example:\n  usm-cli run configs/paper.toml -o paper.mcap --csv paper.csv"
    )]
    Run(RunArgs),
    /// Run one scenario under several controllers and print their metrics side by side.
    #[command(
        after_help = "Examples:\n  usm-cli compare configs/paper.toml --controllers ismc-nn,ismc\n  usm-cli compare configs/paper.toml -o traces --csv traces"
    )]
    Compare(CompareArgs),
    /// The linear sampled loop of a scenario's controller: its closed-loop poles, its gain and
    /// phase margins at the plant input and its sensitivity peak.
    #[command(
        after_help = "The loop: the controller's nominal model with a zero-order hold at its Ts, the\nsensor's and actuator's delays, the velocity estimator, the controller's integral\nas it runs; ISMC-NN and ISMC with km = 0 and W frozen (their linear part); no\nlimits, friction or noise. An unstable loop is reported as such (exit status 0).\n\nExample:\n  usm-cli analyze configs/paper.toml --json"
    )]
    Analyze(AnalyzeArgs),
    /// Draw the figures of an MCAP trace: tracking, error, control, friction against the
    /// network's estimate, weights W and gain km, and the composite law's excitation and
    /// prediction error (those its controller has).
    #[command(
        after_help = "Files: DIR/<trace-stem>-<figure>.svg (or .png), <figure> one of tracking, error,\ncontrol, friction, weights, km, excitation, prediction-error; written all together or none.\n\nExamples:\n  usm-cli plot paper.mcap -o figures\n  usm-cli plot paper.mcap --figures error,weights --format png --size 1200x600"
    )]
    Plot(PlotArgs),
    /// Validate a scenario and print it fully resolved, every default filled in.
    Check(CheckArgs),
    /// Least-squares weights of the jump-basis network, eq. (3)-(5), for a friction model
    /// (Fig. 4), beside the paper's W = [2, -2.68, 2.05].
    #[command(
        after_help = "The friction: eq. (2) with the paper's parameters and sign, or the [plant.friction] of\nSCENARIO (or of the trace). Over the velocities SCENARIO's reference visits (without\none: v = sin(2 pi t) mm/s, t in [0, 1] s, Fig. 4), a range, or the velocities of a run.\nThe weights are printed ready to paste (v_s, w0) and as --set text. --vs auto searches\nv_s from 1e-3 to 1e2 times the largest speed.\n\nExamples:\n  usm-cli fit\n  usm-cli fit --nodes 4 --vs auto --json\n  usm-cli fit configs/karnopp.toml --range -2,2\n  usm-cli fit --from paper.mcap\n  usm-cli fit --from composite.mcap --at 5 --after 1\n\nWith --from, two measures of the learned curve: the RMS error over the run's samples\n(time-weighted, `rms error`), and the range measure, the RMS error over |v| uniform in\n[0, vmax], vmax the largest |v| visited up to --at, each beside its least-squares floor\n(the range's is that of --range 0,VMAX). The range measure weighs each speed alike; the\nclaims of composite learning are stated on it (docs/design.md §9)."
    )]
    Fit(FitArgs),
    /// Run a scenario over many samples of its uncertain settings (Monte Carlo or a grid),
    /// under several controllers, and print percentiles of their metrics and how often each
    /// wins.
    #[command(after_help = SWEEP_HELP)]
    Sweep(SweepArgs),
    /// Join the CSV files of a sweep's shards into the file the whole sweep writes.
    #[command(after_help = MERGE_HELP)]
    Merge(MergeArgs),
    /// Print the JSON Schema of a scenario file (what configs/scenario.schema.json holds).
    #[command(
        after_help = "Example:\n  usm-cli schema > configs/scenario.schema.json\n\nA scenario file whose first line is `#:schema ./scenario.schema.json` is completed and\nchecked as it is typed by editors that read Taplo's directive (VS Code's Even Better TOML)."
    )]
    Schema,
    /// Print the reference of a scenario section, variant or key: each field's type, unit,
    /// default and meaning.
    #[command(
        after_help = "Examples:\n  usm-cli describe\n  usm-cli describe reference.point-to-point\n  usm-cli describe plant.friction.karnopp\n  usm-cli describe controller.ismc-nn"
    )]
    Describe(DescribeArgs),
}

/// `usm-cli run`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct RunArgs {
    /// The scenario file (.toml or .json).
    pub scenario: PathBuf,
    /// The MCAP trace to write; default: the scenario's file stem with .mcap, here. A
    /// symbolic link is written through; a path that is not a regular file is refused.
    #[arg(short, long, value_name = "TRACE.mcap")]
    pub output: Option<PathBuf>,
    /// Also write the trace as CSV; `-`: to stdout, and the report goes to stderr.
    #[arg(long, value_name = "TRACE.csv")]
    pub csv: Option<PathBuf>,
    /// Write no MCAP file (--csv still writes its file).
    #[arg(long, conflicts_with = "output")]
    pub no_trace: bool,
    /// Also draw the run's figures (as `usm-cli plot` does) into this folder:
    /// DIR/<scenario>-tracking.svg, -error, -control, -friction, -weights, -km.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// The figures' format with --plot.
    #[arg(long, value_enum, default_value_t = ImageFormat::Svg, requires = "plot")]
    pub plot_format: ImageFormat,
    /// Print the metrics as JSON on stdout, for scripts.
    #[arg(long)]
    pub json: bool,
    /// Run this controller instead of the scenario's `controller.kind`.
    #[arg(long, value_enum)]
    pub controller: Option<ControllerKind>,
    /// Override a scenario field, e.g. `--set controller.ismc-nn.k1=12` (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<Override>,
}

/// `usm-cli compare`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct CompareArgs {
    /// The scenario file (.toml or .json).
    pub scenario: PathBuf,
    /// The controllers to run; default: each one the scenario has settings for.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub controllers: Vec<ControllerKind>,
    /// Write each controller's MCAP trace into this folder, as
    /// DIR/<scenario>-<controller>.mcap; a new folder is created when its parent exists.
    /// All or nothing: the traces appear together once every controller has run, and none
    /// if one fails or diverges.
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Also write each controller's trace as CSV into this folder (it may be that of -o),
    /// as DIR/<scenario>-<controller>.csv; all or nothing with the MCAP traces.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Also draw the controllers' errors, positions and controls overlaid into this
    /// folder: DIR/<scenario>-compare-error.svg, -compare-tracking, -compare-control.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// The figures' format with --plot.
    #[arg(long, value_enum, default_value_t = ImageFormat::Svg, requires = "plot")]
    pub plot_format: ImageFormat,
    /// Print the metrics as JSON on stdout, for scripts.
    #[arg(long)]
    pub json: bool,
    /// Override a scenario field (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<Override>,
}

/// `usm-cli analyze`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct AnalyzeArgs {
    /// The scenario file (.toml or .json).
    pub scenario: PathBuf,
    /// Analyse this controller instead of the scenario's `controller.kind`.
    #[arg(long, value_enum)]
    pub controller: Option<ControllerKind>,
    /// Print the analysis as JSON on stdout, for scripts.
    #[arg(long)]
    pub json: bool,
    /// Override a scenario field (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<Override>,
}

/// `usm-cli plot`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct PlotArgs {
    /// The MCAP trace written by `usm-cli run`.
    pub trace: PathBuf,
    /// The folder for the figures (an existing one, or a new one in an existing folder).
    #[arg(short, long, value_name = "DIR", default_value = ".")]
    pub output: PathBuf,
    /// The image format.
    #[arg(long, value_enum, default_value_t = ImageFormat::Svg)]
    pub format: ImageFormat,
    /// Only these figures (comma-separated); default: every one the controller has.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub figures: Vec<Figure>,
    /// The size of each figure in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "900x500", value_parser = crate::render::parse_size)]
    pub size: (u32, u32),
}

/// `usm-cli check`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct CheckArgs {
    /// The scenario file (.toml or .json).
    pub scenario: PathBuf,
    /// Print the resolved scenario as JSON instead of TOML.
    #[arg(long)]
    pub json: bool,
    /// Override a scenario field (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<Override>,
}

/// `usm-cli fit`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct FitArgs {
    /// A scenario whose [plant.friction] is fitted (.toml or .json) over the speeds its
    /// reference visits; its network's node count and v_s are the defaults. None: eq. (2)
    /// with the paper's parameters over Fig. 4's sine.
    pub scenario: Option<PathBuf>,
    /// Nodes of the network, 1 to 8; default the scenario's or trace's network's, else 3.
    #[arg(long, value_parser = fit::parse_nodes)]
    pub nodes: Option<usize>,
    /// Velocity scale v_s of eq. (3) (mm/s), or `auto` for the best; default the
    /// scenario's or trace's network's, else 1.
    #[arg(long, value_name = "S|auto", allow_hyphen_values = true)]
    pub vs: Option<fit::VsChoice>,
    /// Fit over velocities uniform in [VMIN, VMAX] (mm/s) instead of v = sin(2 pi t).
    #[arg(
        long,
        value_name = "VMIN,VMAX",
        allow_hyphen_values = true,
        conflicts_with = "from"
    )]
    pub range: Option<fit::VelocityRange>,
    /// Fit over the velocities a run visited (its MCAP trace), and compare with the
    /// weights W it learned.
    #[arg(long, value_name = "TRACE.mcap")]
    pub from: Option<PathBuf>,
    /// With --from: score the weights W the run had at time T (s, the sample at or before
    /// it), over the velocities visited up to T.
    #[arg(long, value_name = "T", value_parser = fit::parse_time, allow_hyphen_values = true)]
    pub at: Option<f64>,
    /// With --from: the worst ratio learned / floor on the range measure over every sample
    /// from T0 (s) on (up to --at).
    #[arg(long, value_name = "T0", value_parser = fit::parse_time, allow_hyphen_values = true)]
    pub after: Option<f64>,
    /// Print the fit as JSON on stdout, for scripts.
    #[arg(long)]
    pub json: bool,
    /// Draw the friction against the networks (Fig. 4) into this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Override a field of SCENARIO (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<Override>,
}

/// `usm-cli describe`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct DescribeArgs {
    /// A section, variant or key, e.g. `plant.friction.karnopp`; none: the top-level
    /// sections.
    #[arg(value_name = "KEY.PATH")]
    pub path: Option<String>,
}

/// `usm-cli sweep`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct SweepArgs {
    /// The scenario file (.toml or .json); its `[sweep]` section, if any, gives the defaults
    /// of the flags below.
    pub scenario: PathBuf,
    /// Monte Carlo samples; default: `[sweep] samples`, else 100. With --grid: the grid's
    /// size, which need not be given.
    #[arg(long, value_name = "N")]
    pub samples: Option<u64>,
    /// Seed of the parameters' draws; default: `[sweep] seed`, else 0. Each sample still runs
    /// with the scenario's own `seed` (its noise); vary it with `--vary seed=[0,1,2,3]`.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Vary a setting (repeatable): uniform(a,b), normal(mean,std), log-uniform(a,b) with
    /// 0 < a <= b, or a list `[v1,v2,...]`; bounds with % are relative to the scenario's value,
    /// e.g. `--vary plant.b0=uniform(-20%,+20%)`. Replaces the `[sweep.vary]` entry of its key.
    #[arg(long = "vary", value_name = "KEY.PATH=DIST")]
    pub vary: Vec<String>,
    /// Override a scenario field in every sample (repeatable), as `run --set`.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<Override>,
    /// The controllers each sample runs under; default: `[sweep] controllers`, else every one
    /// the scenario has settings for.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub controllers: Vec<ControllerKind>,
    /// Enumerate every combination of the varied lists (the first key varying slowest)
    /// instead of drawing at random; every distribution must be a list.
    #[arg(long)]
    pub grid: bool,
    /// Run only the K-th (0-based) of N disjoint parts of the samples, for `merge`; default,
    /// in a Slurm array task: K = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN,
    /// N = SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Write every sample's values and every controller's metrics to this CSV file (whole, or
    /// not at all when the sweep fails or is stopped).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Print the summary as JSON on stdout, for scripts.
    #[arg(long)]
    pub json: bool,
    /// Draw the distributions of e_ss, e_rms and u_tv per controller into this folder, as
    /// `DIR/<scenario>-sweep-<metric>.svg` (a new folder is created when its parent exists).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Worker threads; default: RAYON_NUM_THREADS (a whole number; 0: one per CPU), else one
    /// per CPU. The results are the same for any number.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
}

/// `usm-cli merge`'s arguments.
#[derive(Clone, Debug, Args)]
pub struct MergeArgs {
    /// The CSV files of every shard of one sweep (`sweep --shard K/N --csv FILE`), in any
    /// order.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
    /// The merged CSV file: the bytes `sweep --csv` writes for the whole sweep (`-` for stdout).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
}

/// The help text after `sweep`'s options.
pub const SWEEP_HELP: &str = "Sample i's values come from a generator seeded by (--seed, i) only, and the\n\
results are collected in sample order: the output is the same for any number of threads\n\
and shards. Every sample runs with the scenario's own `seed` (its sensor and disturbance\n\
noise). Every sample is checked before anything runs; a run that diverges or fails is\n\
recorded as such and the sweep goes on (exit status 0).\n\n\
Percentiles are nearest-rank (p of n values: the ceil(p n / 100)-th smallest), over the\n\
runs that ended. A sample's winner is the controller with the lowest e_ss among those\n\
whose run ended; an exact tie is counted apart.\n\n\
Examples:\n  \
usm-cli sweep configs/sweep.toml --csv sweep.csv\n  \
usm-cli sweep configs/paper.toml --samples 50 --vary 'plant.b0=uniform(-20%,+20%)'\n  \
usm-cli sweep configs/realistic.toml --grid --vary 'controller.ismc-nn.xi1=[800,1000,1200]' \\\n      --vary 'seed=[0,1,2,3]'\n  \
usm-cli sweep configs/sweep.toml --shard 0/4 --csv part-0.csv\n\n\
Exit status: 0 done; 1 a file cannot be read or written; 2 a bad scenario, flag or\n\
distribution (nothing was run); 129, 130, 143 stopped by a signal (no file is left).";

/// The help text after `merge`'s options.
pub const MERGE_HELP: &str = "A shard's CSV file starts with the sweep's identity,\n  \
    # usm-cli sweep <id> samples=N\n\
followed by lines describing the sweep (# scenario ..., # vary ...), the same in every shard\n\
and in the whole sweep's file; then `# shard K/N samples A..B`, in a shard's file only;\n\
then the header and one row per sample, whose first cell is the sample's index. The id is\n\
a hash of all that defines the sweep: the scenario after --set, the variations, the mode,\n\
seed, sample count and controllers.\n\n\
merge checks that every file is a shard of the same sweep, that each part 0..N-1 is given\n\
exactly once and holds the rows of its samples, and writes the first lines, the header\n\
and the rows in sample order: exactly the file `sweep --csv` writes without --shard. The\n\
output is written whole or not at all.\n\n\
Example:\n  \
for k in 0 1 2 3; do usm-cli sweep configs/sweep.toml --shard $k/4 --csv part-$k.csv; done\n  \
usm-cli merge part-*.csv -o sweep.csv";
