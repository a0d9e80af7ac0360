//! A set of demonstrations: several files (or every demo of a LASA `.mat`), listed and drawn
//! together, cloned to a common source and sink (docs/method.md §7; the sink can be dragged) and
//! optimised together (docs/method.md §9) with α and β, in time slices ([`crate::run`]).
//!
//! The set is kept outside the undo document: it is input data, like the loaded file. The
//! optimised trajectory enters the document (and so undo and autosave) when the user opens it
//! in the editor; from there Export saves it as a VAP document.

use nalgebra::DMatrix;
use vap_core::optimize::{OptimizeOptions, PAPER_ALPHA, PAPER_BETA, SetBasis, SetProblem};
use vap_core::{Demonstration, Endpoints, Real};
use vap_io::Loaded;

use crate::document::{DemoData, Document, Family, default_view_dims, from_matrix};
use crate::run::{Job, Outcome, Slicing};

/// One demonstration of the set.
#[derive(Debug, Clone)]
pub struct SetMember {
    /// The file it came from.
    pub file: String,
    /// Its label: the table's label column (`label`, `skill`, `class`, …) where it has one,
    /// else the file name without extension and trailing numbering ("arc-a-2.csv" → "arc-a"),
    /// so the demos of one kind share a colour.
    pub label: String,
    /// The demonstration.
    pub demo: Demonstration,
}

/// The set's problem, prepared for the current options.
#[derive(Debug)]
pub struct Prepared {
    key: ProblemKey,
    /// The prepared problem (common grid, basis, clones, targets, start).
    pub problem: SetProblem,
    /// Each clone decoded on the grid, d × m.
    pub clones_decoded: Vec<DMatrix<Real>>,
    /// The options it was built with.
    pub options: OptimizeOptions,
    /// Wall time of the preparation, ms.
    pub prepare_ms: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct ProblemKey {
    generation: u64,
    options: OptimizeOptions,
}

/// The set and its optimisation.
#[derive(Debug)]
pub struct SetState {
    /// The members.
    pub members: Vec<SetMember>,
    /// Bumped whenever the members change.
    pub generation: u64,
    /// Order n of the common basis.
    pub order: usize,
    /// α (weight of max κ).
    pub alpha: Real,
    /// β (weight of the energy).
    pub beta: Real,
    /// L-BFGS iteration budget.
    pub iterations: usize,
    /// The dragged common sink (`None`: the mean of the sinks).
    pub sink: Option<Vec<Real>>,
    /// How runs are sliced (tests set a fixed budget per slice).
    pub slicing: Slicing,
    /// The prepared problem.
    pub prepared: Option<Prepared>,
    /// δ searched for (generation, order), reused while the sink is dragged.
    searched_delta: Option<(u64, usize, Real)>,
    /// The run in progress.
    pub job: Option<Job>,
    /// The last finished run.
    pub outcome: Option<Outcome>,
    /// The last error.
    pub error: Option<String>,
}

impl Default for SetState {
    fn default() -> Self {
        Self {
            members: Vec::new(),
            generation: 0,
            order: 20,
            alpha: PAPER_ALPHA,
            beta: PAPER_BETA,
            iterations: 200,
            sink: None,
            slicing: Slicing::default(),
            prepared: None,
            searched_delta: None,
            job: None,
            outcome: None,
            error: None,
        }
    }
}

/// "arc-a-2.csv" → "arc-a"; a stem of digits only stays as it is. A generic stem ("demo",
/// "trial", "run", "sample", "rec" …) in a folder takes the folder's name instead:
/// "Sharpc/demo1.csv" → "Sharpc", so LASA's CSVs, each folder's named demo1 … demo7, are told
/// apart by shape.
pub fn label_of(file: &str) -> String {
    let path = std::path::Path::new(file);
    let stem = path
        .file_stem()
        .map_or_else(|| file.to_string(), |s| s.to_string_lossy().into_owned());
    let trimmed = stem.trim_end_matches(|c: char| c.is_ascii_digit() || "-_ #".contains(c));
    let label = if trimmed.is_empty() { &stem } else { trimmed };
    const GENERIC: [&str; 7] = ["demo", "trial", "run", "sample", "rec", "recording", "data"];
    let folder = path
        .parent()
        .and_then(|p| p.file_name())
        .map(|f| f.to_string_lossy().into_owned())
        .filter(|f| !f.is_empty());
    match folder {
        Some(folder) if GENERIC.contains(&label.to_ascii_lowercase().as_str()) => folder,
        _ => label.to_string(),
    }
}

impl SetState {
    /// Replaces the set by the demonstrations in these files.
    pub fn load_files(&mut self, files: &[(String, Vec<u8>)]) -> Result<(), String> {
        let mut members = Vec::new();
        for (name, bytes) in files {
            members.extend(read_members(name, bytes)?);
        }
        self.replace(members)
    }

    /// Replaces the set by these demonstrations (all of one file, e.g. a LASA `.mat`).
    pub fn replace_with_demos(
        &mut self,
        file: &str,
        demos: &[Demonstration],
    ) -> Result<(), String> {
        let members = demos
            .iter()
            .map(|d| SetMember {
                file: file.to_string(),
                label: label_of(file),
                demo: d.clone(),
            })
            .collect();
        self.replace(members)
    }

    /// Adds the demonstrations of a file to the set.
    pub fn add_file(&mut self, name: &str, bytes: &[u8]) -> Result<(), String> {
        let new = read_members(name, bytes)?;
        // The same file twice (same name, same demonstrations) would weigh twice in the mean.
        let already: Vec<&SetMember> = self.members.iter().filter(|m| m.file == name).collect();
        if !already.is_empty()
            && already.len() == new.len()
            && already.iter().zip(&new).all(|(a, b)| a.demo == b.demo)
        {
            return Err(format!("{name} is already in the set"));
        }
        let mut members = self.members.clone();
        members.extend(new);
        self.replace(members)
    }

    fn replace(&mut self, members: Vec<SetMember>) -> Result<(), String> {
        if let Some(first) = members.first()
            && let Some(bad) = members.iter().find(|m| m.demo.dims() != first.demo.dims())
        {
            return Err(format!(
                "{}: dims ({}) differ from {}'s ({}); a set needs the same dims",
                bad.file,
                bad.demo.dims().join(", "),
                first.file,
                first.demo.dims().join(", ")
            ));
        }
        let min_samples = members.iter().map(|m| m.demo.sample_count()).min();
        self.members = members;
        self.generation += 1;
        self.sink = None;
        self.prepared = None;
        self.job = None;
        self.outcome = None;
        self.error = None;
        if let Some(m) = min_samples {
            self.order = self.order.clamp(1, m.saturating_sub(1).max(1));
        }
        Ok(())
    }

    /// d of the set (0 when empty).
    pub fn dim_count(&self) -> usize {
        self.members.first().map_or(0, |m| m.demo.dim_count())
    }

    /// The options of eq. 13 for the current controls.
    pub fn options(&self) -> OptimizeOptions {
        let delta = self
            .searched_delta
            .filter(|&(g, n, _)| g == self.generation && n == self.order && self.sink.is_some())
            .map(|(_, _, d)| d);
        OptimizeOptions {
            order: self.order,
            basis: SetBasis::NBernstein { delta },
            // κ needs two dims.
            alpha: if self.dim_count() >= 2 {
                self.alpha
            } else {
                0.0
            },
            beta: self.beta,
            sink: self.sink.clone(),
            max_iterations: self.iterations,
            ..OptimizeOptions::default()
        }
    }

    /// Prepares the problem (clones the set to the common source and sink) if the options
    /// changed.
    pub fn prepare(&mut self) -> Result<&Prepared, String> {
        if self.members.is_empty() {
            return Err("the set is empty: add demonstrations first".into());
        }
        let key = ProblemKey {
            generation: self.generation,
            options: self.options(),
        };
        if self.prepared.as_ref().is_none_or(|p| p.key != key) {
            let start = crate::derived::now_secs();
            let demos: Vec<Demonstration> = self.members.iter().map(|m| m.demo.clone()).collect();
            let problem = SetProblem::new(&demos, &key.options).map_err(|e| e.to_string())?;
            let vt = problem
                .basis()
                .columns(problem.grid())
                .map_err(|e| e.to_string())?
                .transpose();
            let clones_decoded = problem.clones().iter().map(|c| &c.points * &vt).collect();
            if problem.delta_searched()
                && let Some(delta) = problem.basis().kind().delta()
            {
                self.searched_delta = Some((self.generation, self.order, delta));
            }
            self.prepared = Some(Prepared {
                options: key.options.clone(),
                key,
                problem,
                clones_decoded,
                prepare_ms: (crate::derived::now_secs() - start) * 1000.0,
            });
        }
        self.prepared
            .as_ref()
            .ok_or_else(|| "the set could not be prepared".to_string())
    }

    /// Clones to the common sink and starts the optimisation: its first slice at once (a short
    /// run ends here); the host runs the rest a slice at a time ([`Job::run_slice`]).
    pub fn start_optimize(&mut self) -> Result<(), String> {
        self.outcome = None;
        self.job = None;
        let slicing = self.slicing;
        let problem = &self.prepare()?.problem;
        let mut job = Job::new(problem, slicing)?;
        if job.run_slice(problem)? {
            self.outcome = job.outcome(false);
        } else {
            self.job = Some(job);
        }
        Ok(())
    }

    /// Stops the run, keeping the best points so far.
    pub fn cancel(&mut self) {
        if let Some(job) = self.job.take() {
            self.outcome = job.outcome(true);
        }
    }

    /// Whether a run is in progress.
    pub fn is_running(&self) -> bool {
        self.job.is_some()
    }

    /// The optimised trajectory as an editor document: the demonstration is τ̄ (the mean of
    /// the cloned demonstrations on the common grid, over the members' mean duration), the
    /// points are the optimum, δ fixed to the set's.
    pub fn optimized_document(&self, view_dims: [usize; 2]) -> Result<Document, String> {
        let (Some(out), Some(prep)) = (&self.outcome, &self.prepared) else {
            return Err("optimise the set first".into());
        };
        let problem = &prep.problem;
        let target = problem.target();
        let duration = self
            .members
            .iter()
            .map(|m| m.demo.duration_secs())
            .sum::<Real>()
            / self.members.len().max(1) as Real;
        let dims = self.members[0].demo.dims().to_vec();
        let demo = DemoData {
            name: format!("optimised set ({} demos)", self.members.len()),
            t: problem.grid().iter().map(|&u| u * duration).collect(),
            positions: from_matrix(&target),
            dims,
            orientation: None,
        };
        let d = demo.dims.len();
        let (family, delta) = match problem.basis().kind().delta() {
            Some(delta) => (Family::NBernstein, delta),
            None => (Family::Bernstein, 100.0),
        };
        Ok(Document {
            view_dims: if view_dims.iter().all(|&v| v < d) {
                view_dims
            } else {
                default_view_dims(d)
            },
            demo: demo.into(),
            family,
            order: problem.basis().order(),
            delta,
            delta_auto: false,
            endpoints: Endpoints::Pinned,
            // The optimum is a set of points, not a fit; refitting it is the free fit's job.
            fit: vap_core::near::Fit::Free,
            reach: vap_core::near::DEFAULT_REACH,
            points: Some(from_matrix(out.optimized.encoding.points())),
            clone: None,
            timing: crate::document::TimingMode::Uniform,
            period: None,
        })
    }
}

/// The members in a file, labelled by the table's label column where it has one, else by
/// the file name ([`label_of`]).
fn read_members(name: &str, bytes: &[u8]) -> Result<Vec<SetMember>, String> {
    let (loaded, label) =
        vap_io::load_labelled(name, bytes, &Default::default()).map_err(|e| e.to_string())?;
    let label = label.unwrap_or_else(|| label_of(name));
    match loaded {
        Loaded::Demos(demos) => Ok(demos
            .into_iter()
            .map(|demo| SetMember {
                file: name.to_string(),
                label: label.clone(),
                demo,
            })
            .collect()),
        Loaded::Document(_) => Err(format!(
            "{name}: a VAP document, not a demonstration; a set is made of demonstrations"
        )),
    }
}

/// A small bundled set: five variants of the sharp-turn example (different tremor seeds and
/// stroke sizes) and four of the reach, labelled by kind.
pub fn example_set() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for (kind, count) in [("sharp-turn", 5), ("reach", 4)] {
        let Some(base) = vap_core::synth::example(kind) else {
            continue;
        };
        for k in 0..count {
            let mut spec = base.clone();
            spec.seed = 100 + k as u64;
            let scale = 1.0 + 0.05 * k as Real;
            for s in &mut spec.submovements {
                for v in &mut s.displacement {
                    *v *= scale;
                }
            }
            if let Ok(demo) = vap_core::synth::synthesize(&spec) {
                let name = format!("{kind}-{}.csv", k + 1);
                out.push((name, demo_csv(&demo).into_bytes()));
            }
        }
    }
    out
}

fn demo_csv(demo: &Demonstration) -> String {
    let mut s = format!("t,{}\n", demo.dims().join(","));
    let f = demo.positions();
    for (j, t) in demo.times_secs().iter().enumerate() {
        s.push_str(&t.to_string());
        for c in 0..f.nrows() {
            s.push(',');
            s.push_str(&f[(c, j)].to_string());
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::Editor;

    /// The bundled example set, at a small order and budget (fast in a debug build).
    fn example(iterations: usize) -> SetState {
        let mut set = SetState::default();
        set.load_files(&example_set()).unwrap();
        set.order = 10;
        set.iterations = iterations;
        set
    }

    /// Runs the set's optimisation to its end, `per_slice` iterations at a time (`None`: one
    /// slice), and returns the outcome and the slices it took.
    fn run(set: &mut SetState, per_slice: Option<usize>) -> (Outcome, usize) {
        set.slicing = Slicing {
            slice_ms: f64::INFINITY,
            iterations_per_slice: per_slice,
        };
        set.start_optimize().unwrap();
        let mut slices = 1;
        while let Some(job) = set.job.as_mut() {
            let problem = &set.prepared.as_ref().unwrap().problem;
            slices += 1;
            if job.run_slice(problem).unwrap() {
                set.outcome = job.outcome(false);
                set.job = None;
            }
        }
        (set.outcome.clone().expect("an outcome"), slices)
    }

    #[test]
    fn a_run_cut_into_slices_takes_exactly_the_steps_of_one_run() {
        let direct = {
            let set = example(12);
            let demos: Vec<Demonstration> = set.members.iter().map(|m| m.demo.clone()).collect();
            vap_core::optimize::optimize(&demos, &set.options()).unwrap()
        };
        for per_slice in [None, Some(1), Some(3), Some(5)] {
            let mut set = example(12);
            let (out, slices) = run(&mut set, per_slice);
            assert_eq!(
                out.optimized.encoding.points(),
                direct.encoding.points(),
                "{per_slice:?}"
            );
            assert_eq!(out.iterations, direct.iterations, "{per_slice:?}");
            assert_eq!(out.optimized.energy, direct.energy, "{per_slice:?}");
            if let Some(k) = per_slice {
                assert!(slices >= direct.iterations / k, "{slices} slices of {k}");
            }
        }
    }

    #[test]
    fn the_optimised_set_opens_in_the_editor_with_its_points() {
        let mut set = example(8);
        assert_eq!(
            set.optimized_document([0, 1]).unwrap_err(),
            "optimise the set first"
        );
        let (out, _) = run(&mut set, None);
        let doc = set.optimized_document([0, 1]).unwrap();
        assert_eq!(doc.demo.name, "optimised set (9 demos)");
        let (editor, error) = Editor::new(doc);
        assert!(error.is_none(), "{error:?}");
        let derived = editor.derived().as_ref().expect("fitted");
        assert_eq!(&derived.points, out.optimized.encoding.points());
    }

    #[test]
    fn a_file_of_other_dims_is_refused_and_the_set_stays_as_it_was() {
        let mut set = example(8);
        let before: Vec<String> = set.members.iter().map(|m| m.file.clone()).collect();
        let generation = set.generation;
        let err = set
            .add_file("wrist.csv", b"t,x,y,z\n0,0,0,0\n1,1,1,1\n2,2,2,1\n")
            .unwrap_err();
        assert_eq!(
            err,
            "wrist.csv: dims (x, y, z) differ from sharp-turn-1.csv's (x, y); a set needs the same dims"
        );
        let after: Vec<String> = set.members.iter().map(|m| m.file.clone()).collect();
        assert_eq!((after, set.generation), (before, generation));
        // The same file twice would weigh twice in the mean.
        let (name, bytes) = example_set().remove(0);
        assert_eq!(
            set.add_file(&name, &bytes).unwrap_err(),
            "sharp-turn-1.csv is already in the set"
        );
    }
}
