//! Reading input files into demonstrations.
//!
//! vap-io does the parsing ([`vap_io::load_any`] picks the reader by extension and content);
//! this module reads the bytes of a file or of standard input (refusing inputs over the input
//! limit before reading them all), turns a VAP document back into the samples it holds, and
//! picks the demonstrations asked for. Standard input has no name to choose a reader by, so its
//! format is told by content.

use std::io::Read;
use std::path::Path;
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

use rayon::prelude::*;
use vap_core::Demonstration;

use crate::error::{CliError, Result, collect_all};

/// Largest input file read (the same limit vap-io applies to the bytes it is given).
pub const MAX_INPUT_BYTES: u64 = vap_io::limits::MAX_INPUT_BYTES as u64;

/// The most memory the inputs of one `vap` process may hold at once (1 GiB), all files together:
/// the bytes being read and parsed, and the demonstrations already read. See [`Budget`].
pub const MAX_TOTAL_INPUT_BYTES: u64 = 1 << 30;

/// What the readers of vap-io may build from one file besides its bytes: its numbers (at most
/// `MAX_VALUES` f64), or four times the bytes where that is less (a number takes at least two
/// bytes of text, a digit and a separator, and eight as f64).
const PARSE_ALLOWANCE: u64 = vap_io::limits::MAX_VALUES as u64 * 8;

/// The one memory budget of the inputs of this process: every file read charges it, whichever
/// thread reads it, so no list of arguments holds more than [`MAX_TOTAL_INPUT_BYTES`] of input
/// at once (sixteen `/dev/zero` on sixteen threads would otherwise hold 16 × 256 MiB). A batch
/// ([`crate::batch`]) holds each input's demonstrations only while it works on them; the other
/// commands keep theirs for the run.
static BUDGET: Budget = Budget::new(MAX_TOTAL_INPUT_BYTES);

/// A memory budget shared by threads.
///
/// Two kinds of charge: *held* while a file is read and parsed (its bytes and what the parse
/// builds), given back when the parse is done; and *kept* for the demonstrations read, for the
/// rest of the run. A read waits while the budget is busy with other reads, and fails at once
/// when it could never fit beside what is kept. Each charge is at most the limit, and every wait
/// ends when a held charge is given back, so waits end.
#[derive(Debug)]
pub struct Budget {
    limit: u64,
    state: Mutex<Charges>,
    changed: Condvar,
}

#[derive(Debug, Default)]
struct Charges {
    held: u64,
    kept: u64,
    /// The most ever charged at once, held and kept together.
    peak: u64,
}

/// A held charge on a [`Budget`], given back when dropped.
#[derive(Debug)]
pub struct Held<'a> {
    budget: &'a Budget,
    bytes: u64,
}

impl Held<'_> {
    /// Changes the charge to `bytes` (what was parsed, in place of what parsing might have
    /// needed). Never waits, as [`Budget::keep`] does not: a charge that waited while holding
    /// another could wait for itself. Fails only where `bytes` could never fit beside what is
    /// kept; the charge is then unchanged.
    pub fn resize(&mut self, file: &str, bytes: u64) -> Result<()> {
        let mut c = self.budget.lock();
        if c.kept.saturating_add(bytes) > self.budget.limit {
            return Err(self.budget.over(file, c.kept));
        }
        c.held = c.held.saturating_sub(self.bytes).saturating_add(bytes);
        c.peak = c.peak.max(c.held + c.kept);
        drop(c);
        let shrunk = bytes < self.bytes;
        self.bytes = bytes;
        if shrunk {
            self.budget.changed.notify_all();
        }
        Ok(())
    }
}

impl Drop for Held<'_> {
    fn drop(&mut self) {
        let mut c = self.budget.lock();
        c.held = c.held.saturating_sub(self.bytes);
        drop(c);
        self.budget.changed.notify_all();
    }
}

impl Budget {
    /// A budget of `limit` bytes.
    pub const fn new(limit: u64) -> Self {
        Self {
            limit,
            state: Mutex::new(Charges {
                held: 0,
                kept: 0,
                peak: 0,
            }),
            changed: Condvar::new(),
        }
    }

    /// The charges, even if a thread panicked while holding the lock (they stay consistent:
    /// each update is one statement).
    fn lock(&self) -> MutexGuard<'_, Charges> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Holds `bytes` for reading `file`, waiting while other reads hold too much.
    pub fn hold(&self, file: &str, bytes: u64) -> Result<Held<'_>> {
        let mut c = self.lock();
        loop {
            if c.kept.saturating_add(bytes) > self.limit {
                return Err(self.over(file, c.kept));
            }
            if c.kept.saturating_add(c.held).saturating_add(bytes) <= self.limit {
                c.held += bytes;
                c.peak = c.peak.max(c.held + c.kept);
                return Ok(Held {
                    budget: self,
                    bytes,
                });
            }
            c = self.changed.wait(c).unwrap_or_else(PoisonError::into_inner);
        }
    }

    /// Keeps `bytes` (demonstrations of `file`) for the rest of the run.
    pub fn keep(&self, file: &str, bytes: u64) -> Result<()> {
        let mut c = self.lock();
        let kept = c.kept.saturating_add(bytes);
        if kept > self.limit {
            return Err(self.over(file, c.kept));
        }
        c.kept = kept;
        c.peak = c.peak.max(c.held + c.kept);
        drop(c);
        // Waiting reads may now know that they can never fit.
        self.changed.notify_all();
        Ok(())
    }

    /// The most ever charged at once.
    #[cfg(test)]
    fn peak(&self) -> u64 {
        self.lock().peak
    }

    fn over(&self, file: &str, kept: u64) -> CliError {
        CliError::other(
            file,
            format!(
                "not read: the input files together need more than {} bytes ({} MiB) at once, \
                 and the demonstrations already read hold {kept}: give fewer or smaller files",
                self.limit,
                self.limit >> 20
            ),
        )
    }
}

/// What a demonstration holds in memory: its times and its d × m positions as f64.
fn demo_bytes(demo: &Demonstration) -> u64 {
    let values = demo.sample_count() as u64 * (demo.dim_count() as u64 + 1);
    values.saturating_mul(8)
}

/// Which demonstrations of a file to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pick {
    /// The K-th (1-based).
    One(usize),
    /// Every one.
    All,
}

impl Pick {
    /// From the `--demo K` and `--all-demos` options (clap makes them exclusive).
    pub fn new(demo: Option<usize>, all_demos: bool) -> Self {
        if all_demos {
            Self::All
        } else {
            Self::One(demo.unwrap_or(1))
        }
    }
}

/// One demonstration to work on, with where it came from.
#[derive(Debug, Clone)]
pub struct Job {
    /// The file as the user named it.
    pub file: String,
    /// 1-based index of the demonstration in its file.
    pub demo_index: usize,
    /// The samples.
    pub demo: Demonstration,
}

/// Reads every file (in parallel) and picks the demonstrations. The jobs are in input order
/// (files, then demonstrations); all errors are returned, in input order, if any file failed.
pub fn load_jobs(
    files: &[impl AsRef<Path> + Sync],
    hints: &vap_io::LoadHints,
    pick: Pick,
) -> std::result::Result<Vec<Job>, Vec<CliError>> {
    let loaded: Vec<Result<Vec<Job>>> = files
        .par_iter()
        .map(|path| {
            let file = path.as_ref().display().to_string();
            let demos = read_demos(path.as_ref(), &file, hints)?;
            select(&file, demos, pick)
        })
        .collect();
    collect_all(loaded).map(|per_file| per_file.into_iter().flatten().collect())
}

/// Where an input's bytes come from.
#[derive(Debug, Clone, Copy)]
pub enum Source<'a> {
    /// A file (or a device, a pipe) by path.
    Path(&'a Path),
    /// Standard input; the caller reads it at most once.
    Stdin,
}

/// Every demonstration in one file, charged to the process's input budget for the rest of the
/// run.
pub fn read_demos(
    path: &Path,
    file: &str,
    hints: &vap_io::LoadHints,
) -> Result<Vec<Demonstration>> {
    read_demos_in(&BUDGET, path, file, hints)
}

/// [`read_demos`] charged to `budget`: held while the file is read and parsed, then the
/// demonstrations kept.
fn read_demos_in(
    budget: &Budget,
    path: &Path,
    file: &str,
    hints: &vap_io::LoadHints,
) -> Result<Vec<Demonstration>> {
    let (demos, held) = read_demos_held_in(budget, Source::Path(path), file, hints)?;
    drop(held);
    budget.keep(file, demos.iter().map(demo_bytes).sum())?;
    Ok(demos)
}

/// Every demonstration of one input, and the charge on the process's input budget that their
/// memory holds until the caller drops it (once it is done with them).
pub fn read_demos_held(
    source: Source<'_>,
    file: &str,
    hints: &vap_io::LoadHints,
) -> Result<(Vec<Demonstration>, Held<'static>)> {
    read_demos_held_in(&BUDGET, source, file, hints)
}

/// [`read_demos_held`] charged to `budget`: what reading and parsing may need while they run,
/// then what the demonstrations hold.
fn read_demos_held_in<'b>(
    budget: &'b Budget,
    source: Source<'_>,
    file: &str,
    hints: &vap_io::LoadHints,
) -> Result<(Vec<Demonstration>, Held<'b>)> {
    let (bytes, mut held) = read_bytes(budget, source, file)?;
    let demos = parse(file, &bytes, hints)?;
    drop(bytes);
    held.resize(file, demos.iter().map(demo_bytes).sum())?;
    Ok((demos, held))
}

/// The demonstrations in the bytes of `file`.
fn parse(file: &str, bytes: &[u8], hints: &vap_io::LoadHints) -> Result<Vec<Demonstration>> {
    match vap_io::load_any(file, bytes, hints)? {
        vap_io::Loaded::Demos(demos) => Ok(demos),
        vap_io::Loaded::Document(doc) => {
            // Encode the samples the document was made from when it carries them, else its
            // decoded trajectory.
            let demo = doc.samples().map_err(|e| CliError::core(file, e))?;
            Ok(vec![demo])
        }
    }
}

/// The bytes of an input, refusing one over [`MAX_INPUT_BYTES`] before reading it all, and the
/// charge on `budget` they hold until the caller has parsed them.
fn read_bytes<'b>(
    budget: &'b Budget,
    source: Source<'_>,
    file: &str,
) -> Result<(Vec<u8>, Held<'b>)> {
    let read_err = |source| CliError::File {
        file: file.to_string(),
        action: "read",
        source,
    };
    match source {
        Source::Path(path) => {
            let f = std::fs::File::open(path).map_err(read_err)?;
            let meta = f.metadata().map_err(read_err)?;
            if meta.is_dir() {
                return Err(CliError::other(file, "is a directory, not a file"));
            }
            if meta.len() > MAX_INPUT_BYTES {
                return Err(CliError::TooLarge {
                    file: file.to_string(),
                    bytes: meta.len(),
                    limit: MAX_INPUT_BYTES,
                });
            }
            read_bounded(budget, f, meta.is_file().then_some(meta.len()), file)
        }
        Source::Stdin => read_bounded(budget, std::io::stdin().lock(), None, file),
    }
}

/// The bytes of `reader`, of `len` bytes where known (a regular file), at most
/// [`MAX_INPUT_BYTES`].
///
/// The charge is what the input may need: its size (plus one byte, to see it grow), or the limit
/// for an input of unknown size (a pipe, a device, standard input), and what the parse may build
/// from it ([`PARSE_ALLOWANCE`]). The buffer is allocated once at that size, so reading never
/// doubles it.
fn read_bounded<'b>(
    budget: &'b Budget,
    reader: impl Read,
    len: Option<u64>,
    file: &str,
) -> Result<(Vec<u8>, Held<'b>)> {
    let to_read = len.map_or(MAX_INPUT_BYTES + 1, |n| n + 1);
    let held = budget.hold(
        file,
        to_read + PARSE_ALLOWANCE.min(to_read.saturating_mul(4)),
    )?;
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(usize::try_from(to_read).unwrap_or(usize::MAX))
        .map_err(|e| CliError::other(file, format!("cannot read: {e}")))?;
    // `take` bounds what is read even if the file grows while we read it (or is a pipe).
    reader
        .take(to_read)
        .read_to_end(&mut bytes)
        .map_err(|source| CliError::File {
            file: file.to_string(),
            action: "read",
            source,
        })?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(CliError::TooLarge {
            file: file.to_string(),
            bytes: bytes.len() as u64,
            limit: MAX_INPUT_BYTES,
        });
    }
    if len.is_some_and(|n| bytes.len() as u64 > n) {
        return Err(CliError::other(
            file,
            "grew while being read: read it again once it is complete",
        ));
    }
    Ok((bytes, held))
}

/// The demonstrations asked for, as jobs.
pub fn select(file: &str, demos: Vec<Demonstration>, pick: Pick) -> Result<Vec<Job>> {
    let count = demos.len();
    if count == 0 {
        return Err(CliError::other(file, "holds no demonstrations"));
    }
    let jobs = demos.into_iter().enumerate().map(|(i, demo)| Job {
        file: file.to_string(),
        demo_index: i + 1,
        demo,
    });
    match pick {
        Pick::All => Ok(jobs.collect()),
        Pick::One(k) => {
            let plural = if count == 1 { "" } else { "s" };
            jobs.into_iter().nth(k.saturating_sub(1)).map_or_else(
                || {
                    Err(CliError::other(
                        file,
                        format!(
                            "no demonstration {k}: the file holds {count} demonstration{plural}"
                        ),
                    ))
                },
                |job| Ok(vec![job]),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::mpsc;
    use std::time::Duration;

    use super::*;

    #[test]
    fn a_read_waits_while_others_hold_the_budget() {
        let budget = Budget::new(100);
        let first = budget.hold("a", 60).unwrap();
        let (done, finished) = mpsc::channel();
        std::thread::scope(|s| {
            s.spawn(|| {
                let second = budget.hold("b", 60).unwrap();
                done.send(()).unwrap();
                drop(second);
            });
            // The second read cannot start beside the first…
            assert!(finished.recv_timeout(Duration::from_millis(200)).is_err());
            // …and starts once the first is done.
            drop(first);
            finished.recv_timeout(Duration::from_secs(10)).unwrap();
        });
        assert_eq!(budget.peak(), 60, "never 120 at once");
    }

    #[test]
    fn what_can_never_fit_is_refused_at_once() {
        let budget = Budget::new(100);
        budget.keep("a", 70).unwrap();
        let e = budget.hold("b.csv", 40).unwrap_err();
        assert_eq!(
            e.to_string(),
            "b.csv: not read: the input files together need more than 100 bytes (0 MiB) at \
             once, and the demonstrations already read hold 70: give fewer or smaller files"
        );
        assert!(budget.keep("c.csv", 31).is_err());
        budget.keep("c.csv", 30).unwrap();
        assert!(budget.hold("d.csv", 1).is_err());
    }

    #[test]
    fn parallel_reads_share_one_budget() {
        // Twelve files of 10 kB read on every thread against a budget of four reads: at no time
        // is more charged than the budget, and every file is read.
        let dir = std::env::temp_dir().join(format!("vap-budget-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut body = String::from("t,x\n");
        for j in 0..1000 {
            body.push_str(&format!("{j},{}\n", j % 7));
        }
        let files: Vec<_> = (0..12)
            .map(|i| {
                let path = dir.join(format!("f{i}.csv"));
                std::fs::write(&path, &body).unwrap();
                path
            })
            .collect();
        let one_read = (body.len() as u64 + 1) * 5;
        let budget = Budget::new(4 * one_read + 12 * 16_000);
        let read: Vec<Result<Vec<Demonstration>>> = files
            .par_iter()
            .map(|p| {
                read_demos_in(
                    &budget,
                    p,
                    &p.display().to_string(),
                    &vap_io::LoadHints::default(),
                )
            })
            .collect();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(read.iter().all(Result::is_ok));
        assert!(budget.peak() <= 4 * one_read + 12 * 16_000);
        assert_eq!(budget.lock().held, 0, "every read gave its charge back");
        assert_eq!(budget.lock().kept, 12 * 1000 * 2 * 8);
    }
}
