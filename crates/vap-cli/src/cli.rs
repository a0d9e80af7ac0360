//! The command line, declared with clap's derive API. Parsing of numbers lives in [`crate::args`]
//! so that every bad value is refused before any file is read.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use vap_core::{BasisKind, Endpoints};

use crate::args::{self, DeltaArg, OrderSpec, Point};
use crate::batch::{BatchArgs, inputs_help};
use crate::progress::ProgressArgs;

/// `vap`: encode trajectories as Virtual Attention Points.
#[derive(Debug, Parser)]
#[command(
    name = "vap",
    version,
    about = "VAPs (Virtual Attention Points) encode a demonstrated trajectory as n+1 control points \
             P = [source, VAPs, sink] with F ≈ P·A(t).\n\
             The default basis A is N-Bernstein (Bernstein weighted by Gaussians), its width δ \
             chosen automatically to minimise the error.",
    after_help = "Input files: CSV/TSV with a header and a time column (t, time, timestamp), \
                  LASA .mat, JIGSAWS kinematics .txt, VAP documents .json.\n\
                  Errors: exit status 1 and one line on stderr, `vap: <file>: <problem>`; \
                  usage errors exit with 2."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Encode trajectory files as VAPs (several files are encoded in parallel).
    Encode(EncodeArgs),
    /// Compare the bases (Bernstein, N-Bernstein with automatic δ, power) on one file.
    Compare(CompareArgs),
    /// Fit the DMP baseline (docs/method.md §6) to trajectory files and report how well it reproduces
    /// them (several files or weight counts run in parallel).
    Dmp(DmpArgs),
    /// Encoding manipulability μ = s_max/s_min of a basis matrix (docs/method.md §5, eq. 20).
    Manipulability(ManipulabilityArgs),
    /// One encoding for a set of demonstrations (docs/method.md §9, eq. 13): every demonstration of every
    /// FILE is cloned to a common source and sink, then min L_Recons + α·max κ + β·L_Energy.
    Optimize(OptimizeArgs),
    /// Write a bundled synthetic example trajectory as CSV (`t,x,y[,z]`).
    Example(ExampleArgs),
    /// Clone demonstrations to a new sink, keeping their local shape (docs/method.md §7): a VAP document.
    Clone(CloneArgs),
    /// Curvature κ along demonstrations, raw (finite differences) and encoded (analytic), with
    /// max κ, energy and path length (docs/method.md §8).
    Curvature(CurvatureArgs),
    /// Re-run the paper's comparisons on the LASA data set (fetched into a cache): writes
    /// REPORT.md, results.json and SVG figures.
    Reproduce(ReproduceArgs),
    /// Skill features of demonstrations (docs/method.md §10), and a 2-D embedding of the set.
    Features(FeaturesArgs),
    /// The trajectory a VAP document decodes to: t, each dim, then <dim>_vel and <dim>_acc
    /// (per second, per second²), at the document's times, at --rate HZ or at --times FILE.
    Decode(crate::decode::DecodeArgs),
}

/// The basis names of the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BasisName {
    /// N-Bernstein (eq. 6): Bernstein weighted by Gaussians of precision δ.
    Nbernstein,
    /// Bernstein polynomials (eq. 5).
    Bernstein,
    /// Monomials tⁱ (for comparison).
    Power,
}

impl BasisName {
    /// The core's basis kind; `delta` is only used for N-Bernstein.
    pub fn kind(self, delta: f64) -> BasisKind {
        match self {
            Self::Nbernstein => BasisKind::NBernstein { delta },
            Self::Bernstein => BasisKind::Bernstein,
            Self::Power => BasisKind::Power,
        }
    }
}

/// The bases `vap manipulability` measures: the VAP bases and the DMP forcing basis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ManipulabilityBasis {
    /// N-Bernstein (eq. 6): Bernstein weighted by Gaussians of precision δ.
    Nbernstein,
    /// Bernstein polynomials (eq. 5).
    Bernstein,
    /// Monomials tⁱ (for comparison).
    Power,
    /// The DMP forcing basis x·ψ_k(x)/Σψ(x) (docs/method.md §2, §6, default gains); --order is the
    /// number of weights K.
    Dmp,
}

impl ManipulabilityBasis {
    /// The VAP basis, `None` for the DMP forcing basis.
    pub fn vap(self) -> Option<BasisName> {
        match self {
            Self::Nbernstein => Some(BasisName::Nbernstein),
            Self::Bernstein => Some(BasisName::Bernstein),
            Self::Power => Some(BasisName::Power),
            Self::Dmp => None,
        }
    }

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        self.vap().map_or("dmp", |b| b.kind(0.0).name())
    }
}

/// How the end points are chosen (docs/method.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EndpointsName {
    /// Source and sink are the first and last samples; the VAPs are fitted around them.
    Pinned,
    /// The paper's eq. 4: fit all points, then overwrite source and sink by the end samples.
    Paper,
}

impl From<EndpointsName> for Endpoints {
    fn from(e: EndpointsName) -> Self {
        match e {
            EndpointsName::Pinned => Endpoints::Pinned,
            EndpointsName::Paper => Endpoints::Paper,
        }
    }
}

/// How the VAPs are fitted (docs/method.md §14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FitName {
    /// Least squares alone (the paper's fit).
    Free,
    /// Least squares with every VAP within --reach of the path.
    Near,
}

impl From<FitName> for vap_core::near::Fit {
    fn from(f: FitName) -> Self {
        match f {
            FitName::Free => Self::Free,
            FitName::Near => Self::Near,
        }
    }
}

/// Options that say how to read an input file.
#[derive(Debug, Clone, Args)]
pub struct ReadArgs {
    /// Sample rate in Hz for a CSV/TSV without a time column (sample j is at t = j/rate).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true, value_parser = args::parse_rate)]
    pub rate: Option<f64>,
    /// JIGSAWS .txt: which arm.
    #[arg(long, value_enum, default_value_t = ArmName::SlaveRight)]
    pub arm: ArmName,
    /// JIGSAWS .txt: which group of the arm's 19 columns.
    #[arg(long, value_enum, default_value_t = GroupName::Position)]
    pub group: GroupName,
}

impl ReadArgs {
    /// What vap-io needs to know.
    pub fn hints(&self) -> vap_io::LoadHints {
        vap_io::LoadHints {
            table: vap_io::TableOptions {
                sample_rate_hz: self.rate,
            },
            jigsaws: vap_io::JigsawsSelection::new(self.arm.into(), self.group.into()),
        }
    }
}

/// The four arms of a JIGSAWS kinematics file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ArmName {
    MasterLeft,
    MasterRight,
    SlaveLeft,
    SlaveRight,
}

impl From<ArmName> for vap_io::Arm {
    fn from(a: ArmName) -> Self {
        match a {
            ArmName::MasterLeft => Self::MasterLeft,
            ArmName::MasterRight => Self::MasterRight,
            ArmName::SlaveLeft => Self::SlaveLeft,
            ArmName::SlaveRight => Self::SlaveRight,
        }
    }
}

/// Column groups of a JIGSAWS arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GroupName {
    /// Tool-tip position x, y, z.
    Position,
    /// Rotation matrix (9 values).
    Rotation,
    /// Linear velocity (3 values).
    LinearVelocity,
    /// Angular velocity (3 values).
    AngularVelocity,
    /// Gripper angle.
    Gripper,
    /// All 19 columns.
    All,
    /// Position and orientation: x, y, z and the rotation as four unit-quaternion dims
    /// (`*_qw`, `*_qx`, `*_qy`, `*_qz`, relative to the first frame) that decode to rotations.
    Pose,
}

impl From<GroupName> for vap_io::Group {
    fn from(g: GroupName) -> Self {
        match g {
            GroupName::Position => Self::Position,
            GroupName::Rotation => Self::Rotation,
            GroupName::LinearVelocity => Self::LinearVelocity,
            GroupName::AngularVelocity => Self::AngularVelocity,
            GroupName::Gripper => Self::Gripper,
            GroupName::All => Self::All,
            GroupName::Pose => Self::Pose,
        }
    }
}

/// Options of the encoding itself.
#[derive(Debug, Clone, Args)]
pub struct BasisArgs {
    /// Basis of the encoding.
    #[arg(long, value_enum, default_value_t = BasisName::Nbernstein)]
    pub basis: BasisName,
    /// Order n of the basis: n+1 points (source, n−1 VAPs, sink); 1 to 1000.
    #[arg(long, value_name = "N", default_value_t = 20, allow_negative_numbers = true, value_parser = args::parse_order)]
    pub order: usize,
    /// δ of the N-Bernstein basis: `auto` (minimise the error, eq. 7) or a positive number
    /// [default: auto]. Only for --basis nbernstein.
    #[arg(long, value_name = "auto|X", allow_negative_numbers = true, value_parser = args::parse_delta)]
    pub delta: Option<DeltaArg>,
    /// How source and sink are chosen.
    #[arg(long, value_enum, default_value_t = EndpointsName::Pinned)]
    pub endpoints: EndpointsName,
    /// How the VAPs are fitted: `free` minimises the error alone (the paper's fit, whose VAPs
    /// can lie far off the path); `near` minimises it with every VAP within --reach of the path
    /// (δ searched jointly under --delta auto).
    #[arg(long, value_enum, default_value_t = FitName::Free)]
    pub fit: FitName,
    /// With --fit near: the farthest a VAP may lie from the path (the polyline of the samples),
    /// as a fraction of the path's extent (its bounding-box diagonal).
    #[arg(long, value_name = "R", default_value_t = vap_core::near::DEFAULT_REACH, allow_negative_numbers = true, value_parser = args::parse_reach)]
    pub reach: f64,
    /// When the VAPs are attended: `uniform` at i/n (the paper's), or `warped` by a smooth
    /// two-parameter time warp fitted with δ (docs/method.md §16), which places them where the
    /// movement has its detail.
    #[arg(long, value_enum, default_value_t = TimingName::Uniform)]
    pub timing: TimingName,
}

/// When the VAPs are attended (docs/method.md §16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TimingName {
    /// At t = i/n.
    Uniform,
    /// At τ_i = u⁻¹(i/n), the warp u fitted to the movement.
    Warped,
}

#[derive(Debug, Clone, Args)]
#[command(after_help = inputs_help!())]
pub struct EncodeArgs {
    /// Trajectory files (CSV/TSV, LASA .mat, JIGSAWS .txt, VAP document .json), directories of
    /// them, or `-` for standard input.
    #[arg(required_unless_present = "files_from", value_name = "FILE")]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub basis: BasisArgs,
    /// Which demonstration of a file holding several (LASA .mat has 7), 1-based [default: 1].
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = args::parse_demo, conflicts_with = "all_demos")]
    pub demo: Option<usize>,
    /// Encode every demonstration of every file (output is a JSON array with "file" and "demo").
    #[arg(long)]
    pub all_demos: bool,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Print JSON (docs/method.md §13) instead of a readable summary, at the end: one object
    /// for one file and one demonstration, else an array whose objects also have "file" and
    /// "demo" (so a glob that matches one file gives an object; --jsonl prints one object a
    /// line, always).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub batch: BatchArgs,
    #[command(flatten)]
    pub progress: ProgressArgs,
    /// Print the VAP document instead (what the editor exports: the points, the trajectory
    /// they decode to, the fit and the samples; `vap decode` reads it); several
    /// demonstrations give a JSON array of documents, and with --jsonl one document a line.
    #[arg(long, conflicts_with = "json")]
    pub document: bool,
    /// A repeated movement on the periodic basis (docs/method.md §17): --order N points form a
    /// closed polygon (no source or sink), δ automatic or given; the whole file is one cycle
    /// (its first sample is its last) unless --period says otherwise.
    #[arg(long)]
    pub periodic: bool,
    /// With --periodic: one cycle's length in seconds, or `auto` to estimate it from a file of
    /// several cycles (all of them are fitted together) [default: the whole file].
    #[arg(long, value_name = "auto|S", requires = "periodic", value_parser = args::parse_period)]
    pub period: Option<args::PeriodArg>,
}

#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    /// One trajectory file.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Orders to compare: `N`, a list `10,20,30`, or a range `A..B` (B excluded) / `A..=B`.
    #[arg(long, value_name = "N|LIST|RANGE", default_value = "20", allow_negative_numbers = true, value_parser = args::parse_orders)]
    pub order: OrderSpec,
    /// How source and sink are chosen.
    #[arg(long, value_enum, default_value_t = EndpointsName::Pinned)]
    pub endpoints: EndpointsName,
    /// Which demonstration of a file holding several, 1-based [default: 1].
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = args::parse_demo)]
    pub demo: Option<usize>,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Print JSON: an array of {"order", "basis", "delta", "error", "manipulability"}.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub progress: ProgressArgs,
}

/// How `vap dmp` fits the weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DmpFitName {
    /// Least squares on the forcing term from the finite-difference acceleration.
    Acceleration,
    /// Least squares on the rolled-out positions.
    Trajectory,
}

impl From<DmpFitName> for vap_core::dmp::DmpFit {
    fn from(f: DmpFitName) -> Self {
        match f {
            DmpFitName::Acceleration => Self::Acceleration,
            DmpFitName::Trajectory => Self::Trajectory,
        }
    }
}

#[derive(Debug, Clone, Args)]
#[command(after_help = inputs_help!())]
pub struct DmpArgs {
    /// Trajectory files (CSV/TSV, LASA .mat, JIGSAWS .txt, VAP document .json), directories of
    /// them, or `-` for standard input.
    #[arg(required_unless_present = "files_from", value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Number of weights K per dimension (basis functions of the forcing term), 1 to 1000:
    /// `K`, a list `5,10,20`, or a range `A..B` (B excluded) / `A..=B`.
    #[arg(long, value_name = "K|LIST|RANGE", required = true, allow_negative_numbers = true, value_parser = args::parse_weights)]
    pub weights: OrderSpec,
    /// How the weights are fitted: `acceleration` (least squares on the target forcing term
    /// from the samples' finite-difference acceleration, the classical fit) or `trajectory`
    /// (least squares on the rolled-out positions: the same DMP, never a larger error).
    #[arg(long, value_enum, default_value_t = DmpFitName::Acceleration)]
    pub fit: DmpFitName,
    /// Which demonstration of a file holding several (LASA .mat has 7), 1-based [default: 1].
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = args::parse_demo, conflicts_with = "all_demos")]
    pub demo: Option<usize>,
    /// Fit every demonstration of every file (output is a JSON array with "file" and "demo").
    #[arg(long)]
    pub all_demos: bool,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Print JSON (docs/method.md §13: {"weights", "error": {"l2", "rmse", "max"}, …}) instead of a
    /// readable summary, at the end: one object for one file, one demonstration and one K, else
    /// an array whose objects also have "file" and "demo" (so a glob that matches one file gives
    /// an object; --jsonl prints one object a line, always, one per demonstration and K).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub batch: BatchArgs,
    #[command(flatten)]
    pub progress: ProgressArgs,
}

#[derive(Debug, Clone, Args)]
pub struct ManipulabilityArgs {
    /// Basis whose matrix A is measured (dmp: the DMP forcing basis).
    #[arg(long, value_enum)]
    pub basis: ManipulabilityBasis,
    /// Order n (for --basis dmp the number of weights K): `N`, a list `10,20,30`, or a range
    /// `A..B` (B excluded) / `A..=B` (a table).
    #[arg(long, value_name = "N|LIST|RANGE", allow_negative_numbers = true, value_parser = args::parse_orders)]
    pub order: OrderSpec,
    /// δ of the N-Bernstein basis (required for --basis nbernstein, refused for the others).
    #[arg(long, value_name = "D", required_if_eq("basis", "nbernstein"), allow_negative_numbers = true, value_parser = args::parse_fixed_delta)]
    pub delta: Option<f64>,
    /// Number of uniform samples m of [0, 1] (at least order + 1).
    #[arg(long, value_name = "M", default_value_t = vap_core::manipulability::DEFAULT_SAMPLES,
          allow_negative_numbers = true, value_parser = args::parse_samples)]
    pub samples: usize,
    /// Print JSON: {"mu"} for one order, an array of {"order", "mu"} for several.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub progress: ProgressArgs,
}

/// How a clone's inner points follow the moved sink.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CloneMethodName {
    /// Keep the shape: the rotation and uniform scale about the source that take the sink to
    /// the new one (an open movement), the ramp (a closed one), blended smoothly between; the
    /// curve moves by at most 2.6 × the sink's move.
    Shape,
    /// The paper's per-axis scaling: keep each dim's incidence row direction (eq. 9): exact where the sink moves away from the
    /// source on the same side; the ramp where no positive scale exists (the loss is reported).
    Cosine,
    /// Shift point k by (k/n)·(new sink − old sink).
    Ramp,
}

impl From<CloneMethodName> for vap_core::clone::CloneMethod {
    fn from(m: CloneMethodName) -> Self {
        match m {
            CloneMethodName::Shape => Self::Shape,
            CloneMethodName::Cosine => Self::Cosine,
            CloneMethodName::Ramp => Self::Ramp,
        }
    }
}

#[derive(Debug, Clone, Args)]
pub struct CloneArgs {
    /// Trajectory files (CSV/TSV, LASA .mat, JIGSAWS .txt, VAP document .json).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub basis: BasisArgs,
    /// The new sink, one coordinate per dim: `X,Y[,Z…]`.
    #[arg(long, required = true, value_name = "X,Y[,Z…]", allow_hyphen_values = true, value_parser = args::parse_point)]
    pub sink: Point,
    /// For a pose (a JIGSAWS file read with `--group pose`, or its document): the new end
    /// orientation as a rotation matrix, nine numbers row by row `R11,R12,…,R33`; --sink then
    /// gives the other dims only (x, y, z). The orientation is cloned by the ramp to the
    /// coordinates of this rotation nearest the old end's (so it turns the short way).
    #[arg(long, value_name = "R11,…,R33", allow_hyphen_values = true, value_parser = args::parse_point)]
    pub sink_rotation: Option<Point>,
    /// A new source (the points are translated there first). With several demonstrations they
    /// all start at one common source: this one, or the mean of their sources.
    #[arg(long, value_name = "X,Y[,Z…]", allow_hyphen_values = true, value_parser = args::parse_point)]
    pub source: Option<Point>,
    /// How the inner points follow the sink.
    #[arg(long, value_enum, default_value_t = CloneMethodName::Shape)]
    pub method: CloneMethodName,
    /// Which demonstration of a file holding several (LASA .mat has 7), 1-based [default: 1].
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = args::parse_demo, conflicts_with = "all_demos")]
    pub demo: Option<usize>,
    /// Clone every demonstration of every file to the common source and sink (a JSON array).
    #[arg(long)]
    pub all_demos: bool,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Print the VAP document (docs/method.md §12) as JSON instead of a readable summary; several
    /// demonstrations give a JSON array of documents.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub progress: ProgressArgs,
}

#[derive(Debug, Clone, Args)]
#[command(after_help = inputs_help!())]
pub struct CurvatureArgs {
    /// Trajectory files (CSV/TSV, LASA .mat, JIGSAWS .txt, VAP document .json) of 2 or more
    /// dims, directories of them, or `-` for standard input.
    #[arg(required_unless_present = "files_from", value_name = "FILE")]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub basis: BasisArgs,
    /// Which demonstration of a file holding several (LASA .mat has 7), 1-based [default: 1].
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = args::parse_demo, conflicts_with = "all_demos")]
    pub demo: Option<usize>,
    /// Every demonstration of every file (a JSON array with "file" and "demo").
    #[arg(long)]
    pub all_demos: bool,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Print JSON: {"max_curvature": {"raw","encoded","raw_t","encoded_t"}, "energy",
    /// "path_length", "t", "kappa": {"raw","encoded"}, …} (κ = +∞ at a cusp is null), at the
    /// end: one object for one file and one demonstration, else an array whose objects also
    /// have "file" and "demo" (so a glob that matches one file gives an object; --jsonl prints
    /// one object a line, always).
    #[arg(long)]
    pub json: bool,
    /// With --json or --jsonl, leave out the per-sample series "t" and "kappa".
    #[arg(long)]
    pub no_series: bool,
    #[command(flatten)]
    pub batch: BatchArgs,
    #[command(flatten)]
    pub progress: ProgressArgs,
}

#[derive(Debug, Clone, Args)]
pub struct ReproduceArgs {
    /// Folder for REPORT.md, results.json and the figures (created if missing).
    #[arg(long, value_name = "DIR", default_value = "target/reproduction")]
    pub out: PathBuf,
    /// A folder of LASA .mat files to use instead of the cached download.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Only these shapes, comma-separated (e.g. `Sharpc,Angle`) [default: all 30].
    #[arg(long, value_name = "A,B,…", value_delimiter = ',')]
    pub shapes: Option<Vec<String>>,
}

#[derive(Debug, Clone, Args)]
pub struct ExampleArgs {
    /// Example name (see --list).
    #[arg(value_name = "NAME", required_unless_present = "list")]
    pub name: Option<String>,
    /// Output CSV file [default: standard output].
    #[arg(long, short, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// List the example names.
    #[arg(long, conflicts_with_all = ["name", "out"])]
    pub list: bool,
}

/// The bases `vap optimize` offers (the power basis has no endpoints to clone).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SetBasisName {
    /// N-Bernstein (eq. 6), one δ for the whole set.
    Nbernstein,
    /// Bernstein polynomials (eq. 5).
    Bernstein,
}

impl From<SetBasisName> for BasisName {
    fn from(b: SetBasisName) -> Self {
        match b {
            SetBasisName::Nbernstein => Self::Nbernstein,
            SetBasisName::Bernstein => Self::Bernstein,
        }
    }
}

/// Where `vap features` takes the curvature from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CurvatureFromName {
    /// Analytic derivatives of the encoding (smooth).
    Encoding,
    /// Finite differences of the raw samples on their timestamps.
    Samples,
}

impl From<CurvatureFromName> for vap_core::features::CurvatureSource {
    fn from(c: CurvatureFromName) -> Self {
        match c {
            CurvatureFromName::Encoding => Self::Encoding,
            CurvatureFromName::Samples => Self::Samples,
        }
    }
}

/// How the members of a set are cloned to the common sink (docs/method.md
/// §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CloneMethodArg {
    /// Keep each member's shape: the rotation and uniform scale about the source that take its
    /// sink to the common one (an open movement), the ramp (a closed one), blended between.
    Shape,
    /// The paper's per-axis scaling: keep each incidence row's direction (eq. 9); ramp where
    /// no positive scale exists. A dim the member barely moves in is stretched without bound.
    Cosine,
    /// p̄_k = p_k + (k/n)(ζ̄ − ζ).
    Ramp,
}

impl From<CloneMethodArg> for vap_core::clone::CloneMethod {
    fn from(m: CloneMethodArg) -> Self {
        match m {
            CloneMethodArg::Shape => Self::Shape,
            CloneMethodArg::Cosine => Self::Cosine,
            CloneMethodArg::Ramp => Self::Ramp,
        }
    }
}

/// How `vap features` spaces the points of log κ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CurvatureAlongName {
    /// Uniformly in arc length: the path's curvature, whatever the speed.
    ArcLength,
    /// Uniformly in normalised time: also reflects the speed profile.
    Time,
}

impl From<CurvatureAlongName> for vap_core::features::CurvatureSpacing {
    fn from(c: CurvatureAlongName) -> Self {
        match c {
            CurvatureAlongName::ArcLength => Self::ArcLength,
            CurvatureAlongName::Time => Self::Time,
        }
    }
}

#[derive(Debug, Clone, Args)]
pub struct OptimizeArgs {
    /// Trajectory files; all their demonstrations form one set (a LASA .mat holds 7).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Order n of the basis: n+1 points (source, n−1 VAPs, sink); 1 to 1000.
    #[arg(long, value_name = "N", default_value_t = 20, allow_negative_numbers = true, value_parser = args::parse_order)]
    pub order: usize,
    /// Basis shared by the set.
    #[arg(long, value_enum, default_value_t = SetBasisName::Nbernstein)]
    pub basis: SetBasisName,
    /// δ of the N-Bernstein basis: `auto` (eq. 7 on the mean of the demonstrations) or a
    /// positive number [default: auto].
    #[arg(long, value_name = "auto|X", allow_negative_numbers = true, value_parser = args::parse_delta)]
    pub delta: Option<DeltaArg>,
    /// Weight α of the maximum curvature (1/length; the paper's value). Needs 2 or more dims
    /// when positive.
    #[arg(long, value_name = "A", default_value_t = vap_core::optimize::PAPER_ALPHA, allow_negative_numbers = true, value_parser = args::parse_weight)]
    pub alpha: f64,
    /// Weight β of the energy ½Σ‖τ_j − τ_{j−1}‖² (the paper's value).
    #[arg(long, value_name = "B", default_value_t = vap_core::optimize::PAPER_BETA, allow_negative_numbers = true, value_parser = args::parse_weight)]
    pub beta: f64,
    /// Run Table I's ablation instead: (α, β) = (5e-4, 50), (5e-4, 0), (0, 50).
    #[arg(long, conflicts_with_all = ["alpha", "beta"])]
    pub ablation: bool,
    /// How the demonstrations are cloned to the common sink.
    #[arg(long, value_enum, default_value_t = CloneMethodArg::Shape)]
    pub method: CloneMethodArg,
    /// How the members (and the start, the encoding of their mean) are fitted: `free`
    /// minimises the error alone; `near` keeps every VAP within --reach of its path. The
    /// optimiser then moves the VAPs freely; the result reports how far they went.
    #[arg(long, value_enum, default_value_t = FitName::Free)]
    pub fit: FitName,
    /// With --fit near: the farthest a VAP may lie from the path (the polyline of the samples),
    /// as a fraction of the path's extent (its bounding-box diagonal).
    #[arg(long, value_name = "R", default_value_t = vap_core::near::DEFAULT_REACH, allow_negative_numbers = true, value_parser = args::parse_reach)]
    pub reach: f64,
    /// Samples m of the common grid of normalised time [default: the longest demonstration's].
    #[arg(long, value_name = "M", allow_negative_numbers = true, value_parser = args::parse_samples)]
    pub samples: Option<usize>,
    /// Leave samples slower than R × the curve's median speed out of max κ (0 to 1): where a
    /// movement starts or ends at rest, κ there measures a negligible hook. 0 keeps every
    /// sample (docs/method.md §8).
    #[arg(long, value_name = "R", default_value_t = 0.0, allow_negative_numbers = true, value_parser = args::parse_fraction)]
    pub min_speed: f64,
    /// Most L-BFGS iterations per optimisation.
    #[arg(long, value_name = "K", default_value_t = 1000, allow_negative_numbers = true, value_parser = args::parse_iterations)]
    pub max_iterations: usize,
    /// Report progress on stderr (also on by default when stderr is a terminal).
    #[arg(long)]
    pub progress: bool,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Print JSON (docs/method.md §13): one object, or an array of three with --ablation.
    #[arg(long)]
    pub json: bool,
    /// Print the optimum as a VAP document (docs/method.md §12), the file the editor opens and
    /// `vap decode` decodes: its points the optimum, its samples the mean of the cloned
    /// demonstrations on the common grid over their mean duration.
    #[arg(long, conflicts_with_all = ["json", "ablation"])]
    pub document: bool,
}

/// The feature groups of `vap features --feature-groups`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GroupChoice {
    /// dev_<dim>_<k>: the deviation F − P·A of each dim.
    Deviation,
    /// log_kappa_min, log_kappa_max.
    KappaRange,
    /// log_kappa_fft_<k>: Fourier magnitudes of log κ.
    KappaSpectrum,
}

impl From<GroupChoice> for vap_core::features::FeatureGroup {
    fn from(g: GroupChoice) -> Self {
        match g {
            GroupChoice::Deviation => Self::Deviation,
            GroupChoice::KappaRange => Self::KappaRange,
            GroupChoice::KappaSpectrum => Self::KappaSpectrum,
        }
    }
}

/// How `vap features --embed` scales the centred columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScaleName {
    /// Not at all: distances in the features' own units.
    None,
    /// Each column to unit variance.
    Columns,
    /// Each feature group to unit total variance (unit-free; the groups weigh alike).
    Groups,
}

/// The 2-D embeddings of `vap features --embed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EmbedName {
    /// Principal component analysis: the two directions of largest variance (fast, linear).
    Pca,
    /// t-SNE (exact): keeps neighbourhoods, seeded and deterministic.
    Tsne,
}

#[derive(Debug, Clone, Args)]
#[command(
    after_help = concat!("Columns: dev_<dim>_<k> (the deviation F − P·A of each dim, resampled \
                        to L points of normalised time), log_kappa_min, log_kappa_max, \
                        log_kappa_fft_<k> (log curvature on K points equally spaced in arc length; its min, max and first F \
                        Fourier magnitudes). 1-D files have no curvature columns.\n\
                        Output: CSV (a header, one row per demonstration) or with --json \
                        {\"names\": [...], \"rows\": [{\"file\", \"demo\", \"label\"?, \"values\"}]}; \
                        with --embed, CSV file,demo[,label],x,y or JSON \
                        [{\"file\", \"demo\", \"x\", \"y\", \"label\"?}].\n\
                        --jsonl: one line per demonstration, {\"file\", \"demo\", \"label\"?, \
                        \"names\", \"values\"}, written as each file is done; with --embed, \
                        the points {\"file\", \"demo\", \"x\", \"y\", \"label\"?} once the \
                        whole set is embedded (its feature rows are kept until then, never its \
                        samples). With --keep-going a bad file is {\"file\", \"error\"} in \
                        its place (in \"rows\" with --json).\n",
    inputs_help!()
)
)]
pub struct FeaturesArgs {
    /// Trajectory files (CSV/TSV, LASA .mat, JIGSAWS .txt, VAP document .json), directories of
    /// them, or `-` for standard input; all must have the same dims.
    #[arg(required_unless_present = "files_from", value_name = "FILE")]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub basis: BasisArgs,
    /// Which demonstration of a file holding several (LASA .mat has 7), 1-based [default: 1].
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = args::parse_demo, conflicts_with = "all_demos")]
    pub demo: Option<usize>,
    /// Use every demonstration of every file (one row each).
    #[arg(long)]
    pub all_demos: bool,
    /// L: points each deviation component is resampled to (2 to 10000).
    #[arg(long, value_name = "L", default_value_t = vap_core::features::DEFAULT_DEVIATION_LEN,
          allow_negative_numbers = true, value_parser = args::parse_feature_len)]
    pub deviation_len: usize,
    /// K: points along the movement (see --curvature-along) log κ is taken on (4 to 10000).
    #[arg(long, value_name = "K", default_value_t = vap_core::features::DEFAULT_CURVATURE_LEN,
          allow_negative_numbers = true, value_parser = args::parse_feature_len)]
    pub curvature_grid: usize,
    /// F: Fourier magnitudes of log κ kept (1 to K/2 + 1).
    #[arg(long, value_name = "F", default_value_t = vap_core::features::DEFAULT_FFT_BINS,
          allow_negative_numbers = true, value_parser = args::parse_feature_len)]
    pub fft_bins: usize,
    /// Where the curvature comes from.
    #[arg(long, value_enum, default_value_t = CurvatureFromName::Encoding)]
    pub curvature_from: CurvatureFromName,
    /// How the K points of log κ are spaced along the movement.
    #[arg(long, value_enum, default_value_t = CurvatureAlongName::ArcLength)]
    pub curvature_along: CurvatureAlongName,
    /// With 3 or more dims, add curvature columns per coordinate plane (log_kappa_<a>_<b>_…).
    #[arg(long)]
    pub curvature_planes: bool,
    /// Print a 2-D embedding of the rows instead of the features. It needs the whole set: each
    /// demonstration's feature row (its numbers, not its samples) is kept until every file is
    /// read, so even with --jsonl the points come at the end.
    #[arg(long, value_enum, value_name = "pca|tsne")]
    pub embed: Option<EmbedName>,
    /// Feature groups to compute, print and embed (comma-separated) [default: all three].
    /// For telling paths apart, kappa-spectrum carries the information.
    #[arg(long, value_enum, value_name = "GROUP,…", value_delimiter = ',')]
    pub feature_groups: Vec<GroupChoice>,
    /// Embedding: how the centred feature columns are scaled first [default: groups].
    #[arg(long, value_enum, value_name = "none|columns|groups")]
    pub scale: Option<ScaleName>,
    /// t-SNE: perplexity, the effective number of neighbours (clamped to 1..(rows − 1)/3)
    /// [default: 30].
    #[arg(long, value_name = "P", allow_negative_numbers = true, value_parser = args::parse_perplexity)]
    pub perplexity: Option<f64>,
    /// t-SNE: seed of the random start (equal seeds give equal output) [default: 1].
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// t-SNE: gradient steps (1 to 100000) [default: 1000].
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = args::parse_tsne_iterations)]
    pub iterations: Option<usize>,
    /// Label each row by its file name without the extension (e.g. the LASA shape).
    #[arg(long)]
    pub label_from_name: bool,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Print JSON instead of CSV, at the end (see below for --jsonl).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub batch: BatchArgs,
    #[command(flatten)]
    pub progress: ProgressArgs,
}
