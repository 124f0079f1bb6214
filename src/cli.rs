//! The command line (clap derive): one subcommand per job.

use std::path::PathBuf;

use clap::builder::PossibleValuesParser;
use clap::{Args, Parser, Subcommand};

use mixrank::engine::EngineConfig;
use mixrank::experiment::{paper, Shard};
use mixrank::inference::{Estimate, MhParams, Sampler, SparseModes, DEFAULT_MAX_MODES};
use mixrank::query::{FirstQuery, Method};

/// The most worker threads a command starts (the work is CPU-bound; more only thrashes).
pub const MAX_THREADS: usize = 256;
/// The most items per query: one digit key per item in the terminal.
pub const MAX_QUERY_SIZE: usize = 9;

/// A whole number in `lo..=hi`, or clap's message saying what is expected.
fn count_in(s: &str, lo: usize, hi: usize, why: &str) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number"))?;
    if (lo..=hi).contains(&n) {
        Ok(n)
    } else if hi == usize::MAX {
        Err(format!("must be at least {lo}"))
    } else {
        Err(format!("must be {lo} to {hi}{why}"))
    }
}

/// `diagnose --modes`: a count of at least 1; `auto` is named as what diagnose cannot check.
fn fixed_modes(s: &str) -> Result<usize, String> {
    if s.trim().eq_ignore_ascii_case("auto") {
        return Err(
            "diagnose checks a fixed number of modes: it traces the paper's or the \
                    elliptical chains, and `--modes auto` runs allocation sweeps, which keep no \
                    trace; give a number, e.g. 2"
                .to_string(),
        );
    }
    at_least_one(s)
}

/// A count of at least 1.
fn at_least_one(s: &str) -> Result<usize, String> {
    count_in(s, 1, usize::MAX, "")
}

/// Mixture components: a number, or `auto` (learned from the answers, up to `--max-modes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Modes {
    /// Exactly this many components (the paper's).
    Fixed(usize),
    /// The number in use learned from the answers (a sparse mixture of `--max-modes`).
    Auto,
}

impl Modes {
    /// The learner with these components and `flags`, every other setting the paper's
    /// (`auto`'s settings from `auto`). `--modes auto` runs its own allocation sweeps, so
    /// `flags.sampler` is for a fixed M only.
    pub fn learner(self, auto: &AutoArgs, flags: &LearnerFlags) -> EngineConfig {
        let mut engine = match self {
            Modes::Fixed(m) => EngineConfig::with_modes(m),
            Modes::Auto => EngineConfig {
                auto_modes: Some(auto.sparse()),
                ..EngineConfig::auto_modes(auto.max_modes)
            },
        };
        engine.query_size = flags.query_size;
        if self != Modes::Auto {
            engine.mh.sampler = flags.sampler;
        }
        engine.mh.warm_start = flags.warm_start;
        engine.mh.chains = flags.samples;
        engine.mh.steps = flags.mh_steps;
        engine.estimate = flags.estimate;
        engine.first_query = flags.first_query;
        engine
    }
}

/// The learner's settings that a command's flags may change; `Default` is the paper's.
#[derive(Debug, Clone, Copy)]
pub struct LearnerFlags {
    pub query_size: usize,
    pub sampler: Sampler,
    pub warm_start: bool,
    pub samples: usize,
    pub mh_steps: usize,
    pub estimate: Estimate,
    pub first_query: FirstQuery,
}

impl Default for LearnerFlags {
    fn default() -> Self {
        let paper = EngineConfig::default();
        LearnerFlags {
            query_size: paper.query_size,
            sampler: paper.mh.sampler,
            warm_start: paper.mh.warm_start,
            samples: paper.mh.chains,
            mh_steps: paper.mh.steps,
            estimate: paper.estimate,
            first_query: paper.first_query,
        }
    }
}

/// The learner settings that `bench` and `diagnose --dataset` share (each has its own
/// `--modes`: diagnose checks a fixed number only).
#[derive(Debug, Clone, Copy, Args)]
pub struct LearnerArgs {
    /// Posterior samples N (Metropolis–Hastings chains).
    #[arg(long, default_value_t = MhParams::default().chains, value_parser = at_least_one)]
    pub samples: usize,
    /// How the posterior's chains move (see `simulate --sampler`; `diagnose` traces `paper` and
    /// `elliptical` only: the allocation sweeps keep no trace).
    #[arg(long, value_enum, default_value_t = Sampler::Paper)]
    pub sampler: Sampler,
    /// Start the chains from the previous update's samples (see `simulate --warm-start`).
    #[arg(long)]
    pub warm_start: bool,
    /// Items per query K.
    #[arg(long, default_value_t = 6, value_parser = query_size)]
    pub query_size: usize,
}

impl LearnerArgs {
    /// The learner of `modes` these flags name.
    pub fn learner(&self, modes: Modes, auto: &AutoArgs) -> EngineConfig {
        modes.learner(
            auto,
            &LearnerFlags {
                query_size: self.query_size,
                sampler: self.sampler,
                warm_start: self.warm_start,
                samples: self.samples,
                ..LearnerFlags::default()
            },
        )
    }
}

/// How `--modes auto` learns the number of modes.
#[derive(Debug, Clone, Copy, Args)]
pub struct AutoArgs {
    /// The most components `--modes auto` may use.
    #[arg(long, default_value_t = DEFAULT_MAX_MODES, value_parser = max_modes)]
    pub max_modes: usize,
    /// `--modes auto`: the concentration e0 of the sparse Dirichlet prior on the modes'
    /// weights. Smaller empties unneeded components sooner and counts fewer modes; larger
    /// counts more (measured in docs/modes.md).
    #[arg(long, default_value_t = SparseModes::default().concentration, value_parser = concentration, allow_negative_numbers = true)]
    pub modes_concentration: f64,
    /// `--modes auto`: a component counts as in use when its weight exceeds this.
    #[arg(long, default_value_t = SparseModes::default().threshold, value_parser = weight_threshold, allow_negative_numbers = true)]
    pub modes_threshold: f64,
}

impl Default for AutoArgs {
    /// The flags' defaults.
    fn default() -> Self {
        AutoArgs {
            max_modes: DEFAULT_MAX_MODES,
            modes_concentration: SparseModes::default().concentration,
            modes_threshold: SparseModes::default().threshold,
        }
    }
}

impl AutoArgs {
    /// Refuses these settings given with no `--modes auto` learner to use them (they would be
    /// ignored without a word). A value equal to the default cannot be told from none.
    pub fn check_used(&self, auto: bool) -> Result<(), String> {
        match self.given().iter().find(|(_, g)| *g) {
            Some((flag, _)) if !auto => Err(format!(
                "{flag} is a setting of --modes auto, and no learner here learns its modes"
            )),
            _ => Ok(()),
        }
    }

    /// Each flag, and whether it was given (holds other than its default).
    pub fn given(&self) -> [(&'static str, bool); 3] {
        let defaults = SparseModes::default();
        [
            ("--max-modes", self.max_modes != DEFAULT_MAX_MODES),
            (
                "--modes-concentration",
                self.modes_concentration != defaults.concentration,
            ),
            (
                "--modes-threshold",
                self.modes_threshold != defaults.threshold,
            ),
        ]
    }

    /// The sparse prior and threshold these name.
    pub fn sparse(&self) -> SparseModes {
        SparseModes {
            concentration: self.modes_concentration,
            threshold: self.modes_threshold,
        }
    }
}

/// A sparse Dirichlet concentration: positive and finite.
fn concentration(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{s} must be a positive, finite number"))
    }
}

/// A weight threshold: strictly between 0 and 0.5.
fn weight_threshold(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v > 0.0 && v < 0.5 {
        Ok(v)
    } else {
        Err(format!("{s} must lie strictly between 0 and 0.5"))
    }
}

impl std::fmt::Display for Modes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Modes::Fixed(m) => write!(f, "{m}"),
            Modes::Auto => f.write_str("auto"),
        }
    }
}

fn modes(s: &str) -> Result<Modes, String> {
    if s.eq_ignore_ascii_case("auto") {
        return Ok(Modes::Auto);
    }
    count_in(s, 1, usize::MAX, " (or auto)").map(Modes::Fixed)
}

/// M_max of `--modes auto`: 2 to 9.
fn max_modes(s: &str) -> Result<usize, String> {
    count_in(s, 2, 9, "")
}

/// Items per query K: 2 to [`MAX_QUERY_SIZE`].
fn query_size(s: &str) -> Result<usize, String> {
    count_in(s, 2, MAX_QUERY_SIZE, " (one digit key per item)")
}

/// Worker threads: 1 to [`MAX_THREADS`].
fn threads(s: &str) -> Result<usize, String> {
    count_in(s, 1, MAX_THREADS, " (the work is CPU-bound)")
}

/// An experiment's name from the one table, or `list` or `all`.
fn experiment_name() -> PossibleValuesParser {
    PossibleValuesParser::new(paper::names().chain(["list", "all"]))
}

/// The flags of a sweep of seeded runs, shared by `simulate` and `experiment`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Independent runs (simulated experts) [default: simulate 75; experiment the paper's
    /// count, or a few with --quick].
    #[arg(long, value_parser = at_least_one)]
    pub runs: Option<usize>,
    /// Queries per run [default: 15].
    #[arg(long, value_parser = at_least_one)]
    pub queries: Option<usize>,
    /// Seed of everything.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (default: all cores; at most 256). Results do not depend on it.
    #[arg(long, value_parser = threads)]
    pub threads: Option<usize>,
    /// Run only shard I of N (I from 0): the runs r with r mod N = I, for `mixrank merge` to
    /// join [default: from a Slurm job array, or a Kubernetes Indexed Job with --shards].
    #[arg(long, value_parser = Shard::parse, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// How many shards: needed with a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`), checked
    /// against `--shard` and Slurm's count otherwise.
    #[arg(long, value_parser = at_least_one, value_name = "N")]
    pub shards: Option<usize>,
}

/// `--dataset`, shared by the commands that need a set.
#[derive(Debug, Args)]
pub struct DatasetArg {
    /// A bundled set's name, or a JSON/CSV file, or a set folder.
    #[arg(long)]
    pub dataset: String,
}

/// Learn multimodal reward functions from rankings of robot trajectories.
#[derive(Debug, Parser)]
#[command(name = "mixrank", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Rank trajectories in the terminal; the learner asks the next query (paper Sec. 6).
    Annotate(AnnotateArgs),
    /// Write the learned model of a session as JSON: MAP, posterior samples, query log.
    Export(ExportArgs),
    /// Move sessions onto their set's recomputed features (after `mixrank features`), so
    /// that their answers can be resumed, fitted and exported again.
    Rebase(RebaseArgs),
    /// Print a study session's result table (and optionally plot it).
    Report(ReportArgs),
    /// Simulated experts answer queries; compare query methods (paper Sec. 5).
    #[command(mut_arg("runs", |a| a.help("Independent runs (simulated experts) [default: 75]")))]
    Simulate(SimulateArgs),
    /// Time one learning step (posterior update + next IG query) and print medians.
    Bench(BenchArgs),
    /// List, show or export the bundled trajectory sets.
    Datasets(DatasetsArgs),
    /// Regenerate a bundled trajectory set with mixrank's own simulators.
    Generate(GenerateArgs),
    /// Run one of the paper's experiments (`list` names them, `all` runs every one).
    #[command(mut_arg("runs", |a| a.help(
        "Independent runs (simulated experts) [default: the paper's count, or a few with --quick]"
    )))]
    Experiment(ExperimentArgs),
    /// Write a Rerun recording of one trajectory, or of a query's trajectories on one timeline.
    Record(RecordArgs),
    /// Check a learner: sampler convergence (split-R̂, effective sample size, acceptance), the
    /// MAP against a long search, the chosen query against random ones.
    Diagnose(DiagnoseArgs),
    /// Join the parts that `simulate` or `experiment` wrote with `--shard I/N` into what one
    /// machine would have written.
    Merge(MergeArgs),
    /// Turn a LeRobot or Minari dataset into a trajectory set with generic motion (replay in
    /// Rerun, features from a spec).
    Import(ImportArgs),
    /// Recompute a set's feature table from its generic motion with a feature spec.
    Features(FeaturesArgs),
    /// Learn one mixture from the sessions of several annotators on one set, and say which mode
    /// each annotator belongs to.
    Fit(FitArgs),
}

/// `mixrank fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// Session files of one set (one per annotator).
    #[arg(long, num_args = 1.., required = true)]
    pub sessions: Vec<PathBuf>,
    /// Mixture components M, or `auto`: the number learned from the sessions (up to
    /// --max-modes), its posterior reported.
    #[arg(long, default_value = "2", value_parser = modes)]
    pub modes: Modes,
    #[command(flatten)]
    pub auto: AutoArgs,
    /// `annotator`: all of one annotator's rankings come from one mode (each person has their
    /// own preference); `ranking`: each ranking draws its mode (the paper's model).
    #[arg(long, value_enum, default_value_t = FitModel::Annotator)]
    pub model: FitModel,
    /// Random starts of the fit.
    #[arg(long, default_value_t = 10, value_parser = at_least_one)]
    pub restarts: usize,
    /// Seed of the starts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also write the model and the responsibilities as JSON.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The mixtures `mixrank fit` learns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FitModel {
    /// All of one annotator's rankings come from one mode.
    // The aliases are the names the JSON output gives the models.
    #[value(alias = "per_annotator", alias = "per-annotator")]
    Annotator,
    /// Each ranking draws its mode.
    #[value(alias = "per_ranking", alias = "per-ranking")]
    Ranking,
}

/// `mixrank import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The dataset's format.
    pub format: ImportFormat,
    /// The dataset: a LeRobot dataset folder (with meta/info.json); a Minari dataset folder,
    /// its data/ folder or its main_data.hdf5.
    pub path: PathBuf,
    /// The set folder to write (its name is the set's name), e.g. trajectories/NAME.
    #[arg(long)]
    pub out: PathBuf,
    /// A feature spec (TOML or JSON); default: duration, the final value and mean absolute
    /// change of every dimension of every vector series, and the return where rewards exist.
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Which episodes: `7`, `0..50` (end excluded), `0..=49`, or a comma-separated list.
    #[arg(long)]
    pub episodes: Option<mixrank::import::EpisodeRange>,
    /// Minari only: steps per second, for the time axis (Minari records no rate; default 1).
    #[arg(long)]
    pub fps: Option<f64>,
    /// Replace `--out` if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The formats `mixrank import` reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ImportFormat {
    /// LeRobot v3.0 or v2.1 (v2.0) datasets.
    Lerobot,
    /// Minari datasets in HDF5 storage.
    Minari,
}

/// `mixrank features`.
#[derive(Debug, Args)]
pub struct FeaturesArgs {
    /// A set folder with generic motion (or a bundled set's name).
    #[arg(long)]
    pub dataset: PathBuf,
    /// The feature spec (default: the set's own features.toml).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Write the table here (`.json` or `.csv`) instead of updating the set in place.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `mixrank diagnose`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("state").required(true).args(["session", "dataset"])))]
pub struct DiagnoseArgs {
    /// A session file: its information-gain learner (else its first) at its answers.
    #[arg(long, conflicts_with_all = ["samples", "sampler", "warm_start", "query_size"])]
    pub session: Option<PathBuf>,
    /// A set: a learner after --history random queries answered by a simulated expert.
    #[arg(long)]
    pub dataset: Option<String>,
    /// Answered queries before the check (with --dataset).
    #[arg(long, conflicts_with = "session", default_value_t = 15, value_parser = at_least_one)]
    pub history: usize,
    /// Mixture components (with --dataset; a fixed number, since `--modes auto` runs
    /// allocation sweeps, which keep no trace to check).
    #[arg(long, conflicts_with = "session", default_value_t = 2, value_parser = fixed_modes)]
    pub modes: usize,
    /// The learner checked with --dataset (a session's is its own).
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Random queries the chosen one is compared with.
    #[arg(long, default_value_t = 500, value_parser = at_least_one)]
    pub random_queries: usize,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// `mixrank merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Where the joined results go: for `simulate` parts the JSON file, for `experiment`
    /// parts the folder (with parts of several experiments, one subfolder each).
    pub out: PathBuf,
    /// The part files, one per shard, in any order.
    #[arg(required = true, num_args = 1..)]
    pub parts: Vec<PathBuf>,
}

/// `mixrank experiment`.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// An experiment's name, `list`, or `all`.
    #[arg(value_parser = experiment_name())]
    pub name: String,
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Output folder (default `results/<name>`; with `all`, one subfolder per experiment).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Few runs, to check that the experiment works (about a minute each).
    #[arg(long)]
    pub quick: bool,
    /// Study sessions for `unimodal-baseline`.
    #[arg(long, num_args = 1..)]
    pub sessions: Vec<PathBuf>,
}

/// `mixrank record`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["id", "query"])))]
pub struct RecordArgs {
    #[command(flatten)]
    pub set: DatasetArg,
    /// One trajectory id.
    #[arg(long)]
    pub id: Option<String>,
    /// Comma-separated trajectory ids, shown side by side on one timeline (the "Sync").
    #[arg(long, value_delimiter = ',')]
    pub query: Option<Vec<String>>,
    /// Also copy the recording here (it is always made in the cache folder first).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Open it in the Rerun viewer (in the background).
    #[arg(long)]
    pub open: bool,
    /// Cache folder (default: $MIXRANK_CACHE_DIR, else $XDG_CACHE_HOME/mixrank/recordings,
    /// else ~/.cache/mixrank/recordings).
    #[arg(long)]
    pub cache_dir: Option<PathBuf>,
}

/// `mixrank generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Which set: lunar_lander, fetch, synthetic or reach.
    pub name: String,
    /// Seed (the Fetch grid is deterministic and ignores it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder (default: where the shipped set `<name>` is found, `trajectories/<name>`
    /// unless `MIXRANK_TRAJECTORIES` names another folder first; regenerated in place).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing set at --out (never a file or a folder of anything else).
    #[arg(long)]
    pub force: bool,
    /// LunarLander only: instead of generating, run the fidelity check of the ported heuristic
    /// controller and print one JSON line.
    #[arg(long)]
    pub check: bool,
    /// Episodes of the fidelity check.
    #[arg(long, default_value_t = 1000, requires = "check")]
    pub episodes: usize,
}

/// `mixrank simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub set: DatasetArg,
    /// Comma-separated methods.
    #[arg(
        long,
        value_enum,
        ignore_case = true,
        value_delimiter = ',',
        default_value = "ig,random,volume"
    )]
    pub methods: Vec<Method>,
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Mixture components the learner fits, or `auto` (learned from the answers, up to
    /// --max-modes). Several, comma-separated, compare learners: each method then runs once
    /// per value, named like `ig-auto` and `ig-m2`.
    #[arg(long, value_delimiter = ',', default_value = "2", value_parser = modes)]
    pub modes: Vec<Modes>,
    #[command(flatten)]
    pub auto: AutoArgs,
    /// How the posterior's chains move: `paper` (App. C), `allocations` (Gibbs sweeps over
    /// the answers' components; always used by `--modes auto`) or `elliptical` (elliptical
    /// slice sampling of ω; about six times the paper's cost per step).
    #[arg(long, value_enum, default_value_t = Sampler::Paper)]
    pub sampler: Sampler,
    /// Start each update's chains from the previous update's samples instead of the prior
    /// (not the paper's scheme: the chains then run on from where they were).
    #[arg(long)]
    pub warm_start: bool,
    /// Posterior samples N: the chains, each keeping its last state (paper: 100). The
    /// information-gain search and the posterior mean use them all.
    #[arg(long, default_value_t = MhParams::default().chains, value_parser = at_least_one)]
    pub samples: usize,
    /// Steps per chain H_MH (paper: 200; sweeps with --modes auto).
    #[arg(long, default_value_t = MhParams::default().steps, value_parser = at_least_one)]
    pub mh_steps: usize,
    /// The estimate whose error the MSE measures: `map` (the paper's) or `mean` (the
    /// posterior mean, each sample's modes matched to the MAP's).
    #[arg(long, value_enum, default_value_t = Estimate::Map)]
    pub estimate: Estimate,
    /// How information gain and volume removal choose the first query, before any answer:
    /// `random`, or `prior` (by the method itself against samples of the prior, as the
    /// paper's companion code does).
    #[arg(long, value_enum, default_value_t = FirstQuery::Random)]
    pub first_query: FirstQuery,
    /// Mixture components of the simulated truth.
    #[arg(long, default_value_t = 2, value_parser = at_least_one)]
    pub true_modes: usize,
    /// Items per query K.
    #[arg(long, default_value_t = 6, value_parser = query_size)]
    pub query_size: usize,
    /// Evaluation queries per run for the log-likelihood metric.
    #[arg(long, default_value_t = 20, value_parser = at_least_one)]
    pub eval_queries: usize,
    /// Write every curve and the config as JSON here (needed with a shard: its part).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated experts rank only their best K of each query, the rest unranked (top-k
    /// answers), to measure what partial answers cost.
    #[arg(long, value_parser = at_least_one, value_name = "K")]
    pub top_k: Option<usize>,
    /// Stopping rule: each run stops asking once the next query's estimated information falls
    /// below this many nats (its curves keep their last values); the table says how many
    /// queries were asked.
    #[arg(long, value_name = "NATS", allow_negative_numbers = true)]
    pub stop_below: Option<f64>,
    /// Simulated experts tie neighbours of their ranking whose rewards differ by less than
    /// DELTA (standardised features), to measure what tied answers cost.
    #[arg(long, value_name = "DELTA")]
    pub tie_below: Option<f64>,
    /// Score each annealing proposal against freshly simulated answers, as the paper does,
    /// instead of common random numbers.
    #[arg(long)]
    pub fresh_answers: bool,
}

/// `mixrank bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// A bundled set's name, a JSON/CSV file, or a set folder (default: lunar_lander when
    /// bundled, else synthetic).
    #[arg(long)]
    pub dataset: Option<String>,
    /// Answered queries before the timed step.
    #[arg(long, default_value_t = 15)]
    pub history: usize,
    /// Timed repetitions.
    #[arg(long, default_value_t = 20, value_parser = at_least_one)]
    pub repeats: usize,
    /// Mixture components, or `auto` (up to --max-modes).
    #[arg(long, default_value = "2", value_parser = modes)]
    pub modes: Modes,
    #[command(flatten)]
    pub auto: AutoArgs,
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `mixrank datasets`.
#[derive(Debug, Args)]
pub struct DatasetsArgs {
    /// What to do; without one, list the bundled sets.
    #[command(subcommand)]
    pub action: Option<DatasetsAction>,
}

/// `mixrank datasets list|show|export`.
#[derive(Debug, Subcommand)]
pub enum DatasetsAction {
    /// The bundled sets, their sizes and descriptions (what plain `mixrank datasets` prints).
    List,
    /// Feature names, instructions and per-feature summary statistics of a set.
    Show {
        /// A bundled set's name, a JSON/CSV file, or a set folder.
        name: String,
    },
    /// Write a set in the single-file JSON import format.
    Export {
        /// A bundled set's name, a JSON/CSV file, or a set folder.
        name: String,
        /// Output file (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// `mixrank annotate`.
#[derive(Debug, Args)]
pub struct AnnotateArgs {
    /// A bundled set's name, a JSON/CSV file, or a set folder (default: lunar_lander; on
    /// resume, the session's set).
    #[arg(long)]
    pub dataset: Option<String>,
    /// The session file: resumed when it exists, created otherwise (default: a new file under
    /// --sessions-dir named by date and time).
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// Query method (default: ig).
    #[arg(long, value_enum, ignore_case = true)]
    pub method: Option<Method>,
    /// The paper's user-study protocol: 15 ig + 15 random queries shuffled, then 10 evaluation.
    #[arg(long)]
    pub study: bool,
    /// Mixture components M the learner fits, or `auto`: the number in use learned from the
    /// answers, up to --max-modes (default: 2).
    #[arg(long, value_parser = modes)]
    pub modes: Option<Modes>,
    #[command(flatten)]
    pub auto: AutoArgs,
    /// Items per query K (default: 6, at most 9: one digit key per item).
    #[arg(long, value_parser = query_size)]
    pub query_size: Option<usize>,
    /// How the posterior's chains move (default: paper; see `simulate --sampler`).
    #[arg(long, value_enum)]
    pub sampler: Option<Sampler>,
    /// Start each update's chains from the previous update's samples (see `simulate
    /// --warm-start`); stored in the session. The chains are not: a resumed session's first
    /// update starts from the prior.
    #[arg(long)]
    pub warm_start: bool,
    /// How the first query is chosen (default: random; see `simulate --first-query`); stored
    /// in the session.
    #[arg(long, value_enum)]
    pub first_query: Option<FirstQuery>,
    /// Seed of every random choice (default: drawn from the clock and stored).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Stop once the next query's estimated information falls below this many nats (one
    /// estimate decides; see the README's measurement of what it saves and costs). Not stored:
    /// resume without it to go on.
    #[arg(long, value_name = "NATS", allow_negative_numbers = true)]
    pub stop_below: Option<f64>,
    /// Where new sessions are created.
    #[arg(long, default_value = "sessions")]
    pub sessions_dir: PathBuf,
}

/// `mixrank export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The session file.
    #[arg(long)]
    pub session: PathBuf,
    /// Output file (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `mixrank rebase`.
#[derive(Debug, Args)]
pub struct RebaseArgs {
    /// The session files.
    #[arg(long, num_args = 1.., required = true)]
    pub sessions: Vec<PathBuf>,
    /// The set they move onto (default: where each session's set was loaded from).
    #[arg(long)]
    pub dataset: Option<String>,
}

/// `mixrank report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A study session file.
    #[arg(long)]
    pub session: PathBuf,
    /// Also write the curves as a PNG here.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}
