//! Batches: the inputs of `encode`, `dmp`, `curvature` and `features`, and running a command
//! over them in bounded memory, its results in input order.
//!
//! **Inputs** ([`Batch::new`]). Each positional FILE is a file, a directory or `-`. A directory
//! stands for every file under it whose extension vap-io reads ([`KNOWN_EXTENSIONS`], any case),
//! depth first with the names of each directory in byte order, so a directory always expands to
//! the same list; hidden entries (a name starting with `.`) are skipped and links to directories
//! are not followed (no cycles). `-` is standard input, read once as one file named
//! [`STDIN_NAME`], its format told by content. `--files-from LIST` adds LIST's paths after the
//! FILEs, one a line (`-`: the list is read from standard input): blank lines and lines starting
//! with `#` are skipped, a line is a path as it stands (relative to the working directory), and a
//! directory in it is expanded as above. Only paths are listed up front; a path that does not
//! exist stays in the list and fails when it is read, as any bad file does.
//!
//! **Running** ([`Batch::run`]). Reading an input is one task on a pool of readers, each unit
//! of work on one of its demonstrations a task on rayon's global pool (see [`Work`]). At most
//! [`window`] inputs are between being read and being handed to the sink, which gets them on
//! the calling thread in input order; so memory holds that many inputs' demonstrations and
//! results, whatever their count. Every wait ends: a read may wait for the input budget, which
//! is held by reads (they finish on their own) and by inputs whose units are queued or running
//! on the other pool; a unit waits on nothing; and the calling thread waits only for messages,
//! handling each at once (the last unit's message gives its input's budget back). Were the
//! reads on the units' pool, reads waiting for the budget could take every thread from the
//! units that would give it back.
//!
//! **Output** ([`Printer`]). A command turns each input's result into pieces: JSON texts or
//! readable summaries. With `--jsonl` each piece is a line, written as the input completes; the
//! other outputs are written at the end as before (one object for one input and one result, an
//! array otherwise; summaries one after the other), and nothing at all if an input failed.
//! With `--keep-going` a bad input becomes `{"file", "error"}` in its place (JSON), or its
//! message on stderr (summaries, CSV), and the command ends with status 1.

use std::collections::VecDeque;
use std::io::{Read as _, Write as _};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::{Arc, mpsc};

use clap::Args;
use serde::Serialize;

use crate::error::{CliError, Result};
use crate::input::{self, Held, Job, MAX_INPUT_BYTES, Pick};
use crate::output::json_text;
use crate::progress::Progress;

/// The name standard input goes by, in messages and in the output's `"file"`.
pub const STDIN_NAME: &str = "<stdin>";

/// The extensions a directory is searched for: those vap-io reads by name (`load_any`).
pub const KNOWN_EXTENSIONS: [&str; 5] = ["csv", "tsv", "txt", "mat", "json"];

/// Where the inputs come from and how results are written: the options every batch command has.
#[derive(Debug, Clone, Args)]
pub struct BatchArgs {
    /// Also read the files listed in LIST, one path a line, after the FILEs (`-`: the list is
    /// read from standard input). Blank lines and lines starting with `#` are skipped;
    /// relative paths are from the working directory; a directory is searched as a FILE is.
    #[arg(long, value_name = "LIST|-")]
    pub files_from: Option<PathBuf>,
    /// Print JSON Lines: one object per demonstration, one a line, in input order, each line
    /// written as its file is done (memory does not grow with the number of files). Every
    /// object has "file" and "demo", also for a single file.
    #[arg(long, conflicts_with = "json")]
    pub jsonl: bool,
    /// Go on past a bad file: it gives {"file", "error"} in its place (--json, --jsonl), or its
    /// message on stderr; the other files are done, and the exit status is 1 at the end.
    /// Without it, a bad file stops --jsonl there, and the other outputs are not printed.
    #[arg(long)]
    pub keep_going: bool,
}

/// The after-help of the batch commands, as a literal (for `concat!`).
macro_rules! inputs_help {
    () => {
        "Inputs: each FILE is a file, a directory (every .csv, .tsv, .txt, .mat and .json file \
         under it, recursively, in sorted order; hidden entries skipped) or `-` (standard input, \
         read once, named <stdin>; its format is told by content: a MAT header, a JSON object, \
         JIGSAWS' 76 numbers a line, or a table whose header has a tab, comma or semicolon). \
         --files-from adds the files of a list."
    };
}
pub(crate) use inputs_help;

/// A combination of batch options that cannot work, as a usage message: standard input can be
/// read only once.
pub fn usage_problem(files: &[PathBuf], args: &BatchArgs) -> Option<String> {
    let stdin_files = files.iter().filter(|f| is_dash(f)).count();
    if stdin_files > 1 {
        return Some(format!(
            "`-` (standard input) is given {stdin_files} times: standard input is read once"
        ));
    }
    if stdin_files == 1 && args.files_from.as_deref().is_some_and(is_dash) {
        return Some(
            "`-` and `--files-from -` both read standard input, which is read once".to_owned(),
        );
    }
    None
}

fn is_dash(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// One input of a batch.
#[derive(Debug)]
struct Input {
    source: Source,
}

#[derive(Debug)]
enum Source {
    /// A path, and the line of `--files-from` that named it.
    Path {
        path: PathBuf,
        listed: Option<Listed>,
    },
    Stdin,
    /// Found bad while the inputs were expanded (an empty or unreadable directory).
    Bad {
        path: PathBuf,
        error: CliError,
    },
}

/// Where in the `--files-from` list a path was named.
#[derive(Debug, Clone)]
struct Listed {
    list: Arc<str>,
    line: usize,
}

impl Input {
    fn name(&self) -> String {
        match &self.source {
            Source::Path { path, .. } | Source::Bad { path, .. } => path.display().to_string(),
            Source::Stdin => STDIN_NAME.to_owned(),
        }
    }
}

/// The inputs of one command, and how to read them.
#[derive(Debug)]
pub struct Batch {
    inputs: Vec<Input>,
    hints: vap_io::LoadHints,
    pick: Pick,
    keep_going: bool,
    jsonl: bool,
}

impl Batch {
    /// The inputs named by the FILEs and `--files-from`, expanded (directories searched).
    /// Fails where the list cannot be read or names nothing; a bad file is found only when read.
    pub fn new(
        files: &[PathBuf],
        args: &BatchArgs,
        hints: vap_io::LoadHints,
        pick: Pick,
    ) -> std::result::Result<Self, Vec<CliError>> {
        let mut inputs = Vec::new();
        for file in files {
            if is_dash(file) {
                inputs.push(Input {
                    source: Source::Stdin,
                });
            } else {
                expand(file.clone(), None, &mut inputs);
            }
        }
        if let Some(list) = &args.files_from {
            let before = inputs.len();
            let name = read_list(list, &mut inputs).map_err(|e| vec![e])?;
            if inputs.len() == before && files.is_empty() {
                return Err(vec![CliError::other(
                    name,
                    "lists no files (blank lines and lines starting with # are skipped)",
                )]);
            }
        }
        Ok(Self {
            inputs,
            hints,
            pick,
            keep_going: args.keep_going,
            jsonl: args.jsonl,
        })
    }

    /// The number of inputs (after expansion).
    pub fn len(&self) -> usize {
        self.inputs.len()
    }

    /// How the output is printed: JSON Lines with `--jsonl`; else JSON where `json` (an array
    /// for several inputs, or where `more` says that one input gives several results), else
    /// readable text with `separator` between the pieces.
    pub fn style(&self, json: bool, more: bool, separator: &'static str) -> Style {
        if self.jsonl {
            Style::Jsonl
        } else if json {
            Style::Json {
                array: self.len() > 1 || more,
            }
        } else {
            Style::Human { separator }
        }
    }

    /// Whether `--jsonl` was given.
    pub fn jsonl(&self) -> bool {
        self.jsonl
    }

    /// Reads every input and does `W`'s work on its demonstrations, handing each input's result
    /// to `sink` in input order until the inputs run out or `sink` says [`Flow::Stop`].
    ///
    /// `prepare` makes the work from the demonstrations of the first input that reads well
    /// (none if none does), before any other is read: what depends on the batch as a whole,
    /// such as a shared δ grid or the dims every demonstration must have, comes from the same
    /// input whatever the threads do, so the output does not depend on them. `progress` steps
    /// `steps` times per input.
    pub fn run<W: Work>(
        self,
        prepare: impl FnOnce(&[Job]) -> W,
        progress: &Progress,
        steps: usize,
        mut sink: impl FnMut(&str, Result<W::Out>) -> Flow,
    ) {
        let Self {
            inputs,
            hints,
            pick,
            ..
        } = self;
        let mut rest = inputs.into_iter();
        let mut first = None;
        for input in rest.by_ref() {
            let name = input.name();
            match read(input, &name, &hints, pick) {
                Ok(read) => {
                    first = Some((name, read));
                    break;
                }
                Err(e) => {
                    progress.step_by(steps);
                    if sink(&name, Err(e)) == Flow::Stop {
                        return;
                    }
                }
            }
        }
        let Some((name, first)) = first else {
            prepare(&[]);
            return;
        };
        let work = Arc::new(prepare(&first.jobs));
        let (tx, rx) = mpsc::channel();
        let mut slots: VecDeque<Slot<W>> = VecDeque::new();
        // The index (in input order) of `slots[0]`, and of the next input to read.
        let mut front = 0usize;
        let mut next = 1usize;
        slots.push_back(Slot::new(name));
        if let Some(slot) = slots.back_mut() {
            slot.start(&work, &tx, 0, Ok(first));
        }
        let window = window();
        // Dropped with the batch: its threads end once their reads are done.
        let readers = rayon::ThreadPoolBuilder::new()
            .num_threads(rayon::current_num_threads())
            .thread_name(|i| format!("vap-read-{i}"))
            .build()
            .map_err(|e| e.to_string());
        loop {
            while slots.len() < window {
                let Some(input) = rest.next() else { break };
                let name = input.name();
                let index = next;
                next += 1;
                slots.push_back(Slot::new(name.clone()));
                let pool = match &readers {
                    Ok(pool) => pool,
                    Err(e) => {
                        let error = CliError::other(&name, format!("cannot start a reader: {e}"));
                        if let Some(slot) = slots.back_mut() {
                            slot.state = State::Done(Err(error));
                        }
                        continue;
                    }
                };
                let tx = tx.clone();
                pool.spawn(move || {
                    let result =
                        catch_unwind(AssertUnwindSafe(|| read(input, &name, &hints, pick)))
                            .unwrap_or_else(|_| Err(internal(&name)));
                    // The receiver is gone only when the batch stopped.
                    let _ = tx.send(Message::Read { index, result });
                });
            }
            let mut wrote = false;
            while slots.front().is_some_and(Slot::is_done) {
                let Some(slot) = slots.pop_front() else { break };
                front += 1;
                wrote = true;
                progress.step_by(steps);
                let State::Done(result) = slot.state else {
                    continue;
                };
                if sink(&slot.name, result) == Flow::Stop {
                    return;
                }
            }
            if wrote {
                // Room in the window: read more (or find that none are left) before waiting.
                continue;
            }
            // Nothing was written, so the window was not emptied just now: an empty window
            // here means that every input was read and written.
            if slots.is_empty() {
                return;
            }
            // `tx` is held here, so this waits for a task; every task sends exactly once (a
            // panic included), so the wait ends.
            let Ok(message) = rx.recv() else { return };
            match message {
                Message::Read { index, result } => {
                    if let Some(slot) = slots.get_mut(index.wrapping_sub(front)) {
                        slot.start(&work, &tx, index, result);
                    }
                }
                Message::Unit {
                    index,
                    unit,
                    result,
                } => {
                    if let Some(slot) = slots.get_mut(index.wrapping_sub(front)) {
                        slot.unit_done(&work, unit, result);
                    }
                }
            }
        }
    }
}

/// What the sink says after each input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Go,
    Stop,
}

/// A command's work on the demonstrations of a batch.
///
/// Each demonstration is [`Work::units`] units of work, each a task on the pool; the input's
/// result is made from its units' results by [`Work::finish`] on the calling thread, so the
/// heavy work (and the serialising of large results) belongs in [`Work::unit`].
pub trait Work: Send + Sync + 'static {
    /// What one unit gives.
    type Unit: Send + 'static;
    /// What one input gives.
    type Out;
    /// Units of work per demonstration (e.g. one per number of DMP weights).
    fn units(&self) -> usize {
        1
    }
    /// Refuses a demonstration before any of its input's units start (cheap checks).
    fn check(&self, _job: &Job) -> Result<()> {
        Ok(())
    }
    /// One unit of work on one demonstration.
    fn unit(&self, job: &Job, unit: usize) -> Result<Self::Unit>;
    /// An input's result from its demonstrations and every unit's result, demonstration by
    /// demonstration (each its [`Work::units`] in order).
    fn finish(&self, jobs: &[Arc<Job>], units: Vec<Self::Unit>) -> Result<Self::Out>;
}

/// The most inputs between being read and being written: enough to keep every thread busy
/// while an input slower than the others holds up the writing.
pub fn window() -> usize {
    rayon::current_num_threads().saturating_mul(4).max(4)
}

/// An input that read well: its demonstrations and the memory they hold on the input budget.
struct ReadInput {
    jobs: Vec<Job>,
    held: Held<'static>,
}

enum Message<U> {
    Read {
        index: usize,
        result: Result<ReadInput>,
    },
    Unit {
        index: usize,
        unit: usize,
        result: Result<U>,
    },
}

/// One input in the window.
struct Slot<W: Work> {
    name: String,
    state: State<W>,
}

enum State<W: Work> {
    Reading,
    Running {
        jobs: Vec<Arc<Job>>,
        units: Vec<Option<Result<W::Unit>>>,
        left: usize,
        /// Given back once every unit is done.
        _held: Held<'static>,
    },
    Done(Result<W::Out>),
}

impl<W: Work> Slot<W> {
    fn new(name: String) -> Self {
        Self {
            name,
            state: State::Reading,
        }
    }

    fn is_done(&self) -> bool {
        matches!(self.state, State::Done(_))
    }

    /// Checks the demonstrations read and starts their units.
    fn start(
        &mut self,
        work: &Arc<W>,
        tx: &mpsc::Sender<Message<W::Unit>>,
        index: usize,
        read: Result<ReadInput>,
    ) {
        let ReadInput { jobs, held } = match read {
            Ok(read) => read,
            Err(e) => {
                self.state = State::Done(Err(e));
                return;
            }
        };
        if let Err(e) = jobs.iter().try_for_each(|job| work.check(job)) {
            self.state = State::Done(Err(e));
            return;
        }
        let per_job = work.units();
        let jobs: Vec<Arc<Job>> = jobs.into_iter().map(Arc::new).collect();
        let count = jobs.len() * per_job;
        if count == 0 {
            self.state = State::Done(work.finish(&jobs, Vec::new()));
            return;
        }
        for (j, job) in jobs.iter().enumerate() {
            for u in 0..per_job {
                let (work, job, tx) = (Arc::clone(work), Arc::clone(job), tx.clone());
                rayon::spawn(move || {
                    let result = catch_unwind(AssertUnwindSafe(|| work.unit(&job, u)))
                        .unwrap_or_else(|_| Err(internal(&job.file)));
                    let unit = j * per_job + u;
                    // The receiver is gone only when the batch stopped.
                    let _ = tx.send(Message::Unit {
                        index,
                        unit,
                        result,
                    });
                });
            }
        }
        self.state = State::Running {
            jobs,
            units: (0..count).map(|_| None).collect(),
            left: count,
            _held: held,
        };
    }

    /// Records one unit's result; the last one makes the input's result (the first error, in
    /// order, if any unit failed).
    fn unit_done(&mut self, work: &W, unit: usize, result: Result<W::Unit>) {
        let State::Running {
            jobs, units, left, ..
        } = &mut self.state
        else {
            return;
        };
        let Some(place) = units.get_mut(unit) else {
            return;
        };
        if place.replace(result).is_none() {
            *left -= 1;
        }
        if *left > 0 {
            return;
        }
        let results: Result<Vec<W::Unit>> = std::mem::take(units)
            .into_iter()
            .map(|r| r.unwrap_or_else(|| Err(internal(&self.name))))
            .collect();
        let out = results.and_then(|units| work.finish(jobs, units));
        // Dropping the running state gives the demonstrations' memory back.
        self.state = State::Done(out);
    }
}

/// A task that panicked: a bug, reported as a failure of the file it was working on (the panic
/// message is on stderr already).
fn internal(file: &str) -> CliError {
    CliError::other(file, "internal error: the work on this file panicked")
}

/// Reads one input and picks its demonstrations.
fn read(input: Input, name: &str, hints: &vap_io::LoadHints, pick: Pick) -> Result<ReadInput> {
    let (demos, held) = match input.source {
        Source::Bad { error, .. } => return Err(error),
        Source::Stdin => input::read_demos_held(input::Source::Stdin, name, hints)?,
        Source::Path { path, listed } => {
            input::read_demos_held(input::Source::Path(&path), name, hints).map_err(|e| {
                match (listed, &e) {
                    // A path of the list that cannot be opened: say where it was listed.
                    (Some(l), CliError::File { .. }) => CliError::Listed {
                        error: Box::new(e),
                        list: l.list.to_string(),
                        line: l.line,
                    },
                    _ => e,
                }
            })?
        }
    };
    let jobs = input::select(name, demos, pick)?;
    Ok(ReadInput { jobs, held })
}

/// Adds `path`: itself, or the files under it where it is a directory.
fn expand(path: PathBuf, listed: Option<Listed>, out: &mut Vec<Input>) {
    match std::fs::metadata(&path) {
        Ok(meta) if meta.is_dir() => walk(path, out),
        _ => out.push(Input {
            source: Source::Path { path, listed },
        }),
    }
}

/// An entry of a directory being searched.
enum Found {
    Dir(PathBuf),
    File(PathBuf),
}

/// Adds the files under `dir` with a known extension, depth first, each directory's names in
/// byte order; an unreadable directory is a bad input in its place, and so is `dir` if nothing
/// is found under it.
fn walk(dir: PathBuf, out: &mut Vec<Input>) {
    let before = out.len();
    let mut stack = vec![Found::Dir(dir.clone())];
    while let Some(entry) = stack.pop() {
        match entry {
            Found::File(path) => out.push(Input {
                source: Source::Path { path, listed: None },
            }),
            Found::Dir(path) => match sorted_entries(&path) {
                // Reversed, so that the stack gives them back in order.
                Ok(entries) => stack.extend(entries.into_iter().rev()),
                Err(source) => {
                    let error = CliError::File {
                        file: path.display().to_string(),
                        action: "read the directory",
                        source,
                    };
                    out.push(Input {
                        source: Source::Bad { path, error },
                    });
                }
            },
        }
    }
    if out.len() == before {
        let shown = dir.display().to_string();
        let error = CliError::other(
            &shown,
            format!(
                "no trajectory files under {shown} (a directory is searched recursively for \
                 .{} files)",
                KNOWN_EXTENSIONS.join(", .")
            ),
        );
        out.push(Input {
            source: Source::Bad { path: dir, error },
        });
    }
}

/// The entries of `dir` to search, sorted by name: directories, and files with a known
/// extension. Hidden entries are skipped, and a link to a directory is not followed.
fn sorted_entries(dir: &Path) -> std::io::Result<Vec<Found>> {
    let mut named = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name();
        if name.as_encoded_bytes().first() == Some(&b'.') {
            continue;
        }
        let path = entry.path();
        let kind = entry.file_type()?;
        let is_dir = if kind.is_symlink() {
            if std::fs::metadata(&path).is_ok_and(|m| m.is_dir()) {
                continue;
            }
            false
        } else {
            kind.is_dir()
        };
        if is_dir {
            named.push((name, Found::Dir(path)));
        } else if known_extension(&path) {
            named.push((name, Found::File(path)));
        }
    }
    named.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(named.into_iter().map(|(_, e)| e).collect())
}

/// Whether vap-io reads a file of this name by its extension.
fn known_extension(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| KNOWN_EXTENSIONS.iter().any(|k| e.eq_ignore_ascii_case(k)))
}

/// Reads the `--files-from` list into `out`; returns the name it goes by.
fn read_list(list: &Path, out: &mut Vec<Input>) -> Result<String> {
    let name = if is_dash(list) {
        STDIN_NAME.to_owned()
    } else {
        list.display().to_string()
    };
    let read_err = |source| CliError::File {
        file: name.clone(),
        action: "read",
        source,
    };
    let mut bytes = Vec::new();
    // Bounded as an input file is: the list is read whole (its paths are kept, not the files).
    let read = if is_dash(list) {
        std::io::stdin()
            .lock()
            .take(MAX_INPUT_BYTES + 1)
            .read_to_end(&mut bytes)
    } else {
        let f = std::fs::File::open(list).map_err(read_err)?;
        if f.metadata().is_ok_and(|m| m.is_dir()) {
            return Err(CliError::other(
                &name,
                "is a directory: --files-from takes a file listing paths (give a directory as a \
                 FILE to search it)",
            ));
        }
        f.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes)
    };
    read.map_err(read_err)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(CliError::TooLarge {
            file: name,
            bytes: bytes.len() as u64,
            limit: MAX_INPUT_BYTES,
        });
    }
    let shared: Arc<str> = Arc::from(name.as_str());
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let first = line.iter().find(|b| !b.is_ascii_whitespace());
        if first.is_none_or(|&b| b == b'#') {
            continue;
        }
        let path = path_of(line)
            .ok_or_else(|| CliError::other(&name, format!("line {}: not a UTF-8 path", i + 1)))?;
        let listed = Listed {
            list: Arc::clone(&shared),
            line: i + 1,
        };
        expand(path, Some(listed), out);
    }
    Ok(name)
}

/// A path from the bytes of a list line: any bytes on Unix, UTF-8 elsewhere.
fn path_of(bytes: &[u8]) -> Option<PathBuf> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt as _;
        Some(PathBuf::from(std::ffi::OsStr::from_bytes(bytes)))
    }
    #[cfg(not(unix))]
    {
        std::str::from_utf8(bytes).ok().map(PathBuf::from)
    }
}

// ----- printing -----

/// How a batch's output is printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Readable text, the pieces one after the other with this between them.
    Human { separator: &'static str },
    /// One JSON value at the end: the one piece (one input, one result), or an array.
    Json { array: bool },
    /// JSON Lines, each piece a line as soon as its input is done.
    Jsonl,
}

/// What [`Printer`] kept of one input for the output at the end.
#[derive(Debug)]
pub enum Entry<T> {
    /// A good input's result.
    Good(T),
    /// A bad input (`--keep-going`, JSON): its name and error, for `{"file", "error"}`.
    Bad { file: String, error: CliError },
}

/// `{"file", "error"}`: a bad input in the output of `--keep-going`, its message the one-line
/// message stderr would show.
#[derive(Debug, Serialize)]
pub struct ErrorJson {
    file: String,
    error: String,
}

impl ErrorJson {
    pub fn new(file: &str, error: &CliError) -> Self {
        Self {
            file: file.to_owned(),
            error: error.one_line(),
        }
    }
}

/// The JSON text of a bad input.
pub fn error_json(file: &str, error: &CliError) -> String {
    // Two strings always serialise; the fallback only keeps the type honest.
    json_text(&ErrorJson::new(file, error))
        .unwrap_or_else(|_| String::from("{\"error\":\"internal error\"}"))
}

/// Takes the inputs' results in order and prints them in a [`Style`].
///
/// `T` is what one input gives. With [`Style::Jsonl`] it is turned into lines at once and
/// written; otherwise it is kept for the caller to render at the end ([`Printer::take_entries`]).
#[derive(Debug)]
pub struct Printer<T> {
    style: Style,
    keep_going: bool,
    total: usize,
    entries: Vec<Entry<T>>,
    /// Failures that end the command (without `--keep-going`), in input order.
    errors: Vec<CliError>,
    /// Bad inputs printed in place (`--keep-going`).
    failed: usize,
    /// Standard output, for JSON Lines; `None` once the reader has gone.
    stdout: Option<std::io::BufWriter<std::io::StdoutLock<'static>>>,
}

impl<T> Printer<T> {
    /// A printer for `batch` in `style`.
    pub fn new(style: Style, batch: &Batch) -> Self {
        Self {
            style,
            keep_going: batch.keep_going,
            total: batch.len(),
            entries: Vec::new(),
            errors: Vec::new(),
            failed: 0,
            stdout: (style == Style::Jsonl)
                .then(|| std::io::BufWriter::new(std::io::stdout().lock())),
        }
    }

    /// Takes the next input's result; `lines` makes the JSON lines of a good one (JSON Lines).
    pub fn take(
        &mut self,
        name: &str,
        result: Result<T>,
        lines: impl FnOnce(T) -> Result<Vec<String>>,
    ) -> Flow {
        match (result, self.style) {
            (Ok(out), Style::Jsonl) => match lines(out) {
                Ok(lines) => self.write_lines(&lines),
                Err(e) => self.take_error(name, e),
            },
            (Ok(out), _) => {
                // Once the command has failed nothing is printed: keep nothing more.
                if self.errors.is_empty() {
                    self.entries.push(Entry::Good(out));
                }
                Flow::Go
            }
            (Err(e), _) => self.take_error(name, e),
        }
    }

    fn take_error(&mut self, name: &str, error: CliError) -> Flow {
        if !self.keep_going {
            self.errors.push(error);
            self.entries.clear();
            // JSON Lines already printed the inputs before: stop at the first bad one.
            return if self.style == Style::Jsonl {
                Flow::Stop
            } else {
                Flow::Go
            };
        }
        self.failed += 1;
        match self.style {
            Style::Jsonl => {
                let line = error_json(name, &error);
                self.write_lines(&[line])
            }
            Style::Json { .. } => {
                self.entries.push(Entry::Bad {
                    file: name.to_owned(),
                    error,
                });
                Flow::Go
            }
            Style::Human { .. } => {
                crate::error::report(std::slice::from_ref(&error));
                Flow::Go
            }
        }
    }

    /// Writes JSON lines (they hold no control character raw: [`json_text`]) and flushes them,
    /// so a reader sees each input as it is done. A reader that has gone (`| head`) stops the
    /// batch without an error.
    fn write_lines(&mut self, lines: &[String]) -> Flow {
        let Some(out) = self.stdout.as_mut() else {
            return Flow::Stop;
        };
        let written = lines
            .iter()
            .try_for_each(|l| {
                out.write_all(l.as_bytes())?;
                out.write_all(b"\n")
            })
            .and_then(|()| out.flush());
        match written {
            Ok(()) => Flow::Go,
            Err(e) => {
                self.stdout = None;
                if e.kind() != std::io::ErrorKind::BrokenPipe {
                    self.errors.push(CliError::Stdout(e));
                }
                Flow::Stop
            }
        }
    }

    /// What was kept for the output at the end, in input order.
    pub fn take_entries(&mut self) -> Vec<Entry<T>> {
        std::mem::take(&mut self.entries)
    }

    /// Ends the command: the errors if it failed; else `text` (the output rendered from the
    /// entries, empty for JSON Lines) to print, or, where `--keep-going` passed bad inputs,
    /// `text` printed here and a last error that says how many.
    pub fn finish(self, text: String) -> std::result::Result<String, Vec<CliError>> {
        if !self.errors.is_empty() {
            return Err(self.errors);
        }
        if self.failed == 0 {
            return Ok(text);
        }
        crate::output::write_stdout(&text).map_err(|e| vec![e])?;
        let plural = if self.total == 1 { "" } else { "s" };
        Err(vec![CliError::other(
            "--keep-going",
            format!("{} of {} input{plural} failed", self.failed, self.total),
        )])
    }
}

/// The output at the end of a command whose inputs give pieces of text: the one JSON piece
/// (one input, one result) or an array of them, bad inputs as `{"file", "error"}` in place; or
/// the summaries with `separator` between them.
pub fn render_pieces(style: Style, entries: Vec<Entry<Vec<String>>>) -> String {
    let mut pieces = Vec::new();
    for entry in entries {
        match entry {
            Entry::Good(p) => pieces.extend(p),
            Entry::Bad { file, error } => pieces.push(error_json(&file, &error)),
        }
    }
    match style {
        Style::Human { separator } => pieces.join(separator),
        Style::Json { array } => match pieces.as_slice() {
            [one] if !array => format!("{one}\n"),
            all => format!("[{}]\n", all.join(",")),
        },
        Style::Jsonl => String::new(),
    }
}

/// Runs `work` over `batch` and prints each input's pieces in `style` (the commands whose
/// results are pieces of text: `encode`, `dmp`, `curvature`).
pub fn run_pieces<W: Work<Out = Vec<String>>>(
    batch: Batch,
    style: Style,
    prepare: impl FnOnce(&[Job]) -> W,
    progress: &Progress,
    steps: usize,
) -> std::result::Result<String, Vec<CliError>> {
    let mut printer = Printer::new(style, &batch);
    batch.run(prepare, progress, steps, |name, result| {
        printer.take(name, result, Ok)
    });
    progress.finish();
    let text = render_pieces(style, printer.take_entries());
    printer.finish(text)
}
