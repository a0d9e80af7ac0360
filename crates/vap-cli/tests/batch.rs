//! Batches of `encode`, `dmp`, `curvature` and `features`: directories, `-`, `--files-from`,
//! `--jsonl` and `--keep-going`, on the bundled examples (assets/examples) and scratch files.
//!
//! A `--jsonl` line must be what the command prints for that file alone with `--json` (plus
//! "file" and "demo"), in input order, however many files and threads. The batches here stay
//! below the size from which `encode` and `features` share the δ grid between files (which
//! agrees with the search alone only to rounding), except where the basis has no δ.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use serde_json::Value;

use common::{assert_fails, assert_usage_error, stderr, stdout, tmp, vap, vap_json, write};

/// A bundled example trajectory (`t,x,y`; loop-3d also has z).
fn example(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/examples")
        .join(format!("{name}.csv"));
    assert!(path.is_file(), "{} missing", path.display());
    path.to_str().unwrap().to_owned()
}

/// The 2-D examples, deliberately not in sorted order.
fn planar() -> Vec<String> {
    ["tremor", "reach", "sharp-turn", "passage"]
        .into_iter()
        .map(example)
        .collect()
}

/// Runs `vap args…` with `input` on its standard input and `envs` set.
fn vap_with(args: &[&str], input: &[u8], envs: &[(&str, &str)]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vap"))
        .args(args)
        .envs(envs.iter().copied())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_vec();
    // Written from another thread, so a large input cannot stall against a full stdout.
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&input);
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    out
}

/// The lines of a successful `--jsonl` run, each parsed.
fn lines_ok(out: &Output, what: &str) -> Vec<Value> {
    assert!(
        out.status.success(),
        "{what}: {}\n{}",
        out.status,
        stderr(out)
    );
    assert!(stderr(out).is_empty(), "{what}: {}", stderr(out));
    parse_lines(&stdout(out), what)
}

/// Every line of `text` as JSON; the text ends with a line break unless empty.
fn parse_lines(text: &str, what: &str) -> Vec<Value> {
    assert!(text.is_empty() || text.ends_with('\n'), "{what}: {text:?}");
    text.lines()
        .map(|l| {
            serde_json::from_str(l).unwrap_or_else(|e| panic!("{what}: not JSON ({e}): {l:?}"))
        })
        .collect()
}

/// `v` without "file" and "demo", checking they are `file` and 1.
fn without_origin(mut v: Value, file: &str) -> Value {
    let obj = v.as_object_mut().unwrap();
    assert_eq!(obj.remove("file"), Some(Value::from(file)), "{file}");
    assert_eq!(obj.remove("demo"), Some(Value::from(1)), "{file}");
    v
}

/// What `vap <command> FILE <opts> --json` prints for one file, as its `--jsonl` line should
/// read once "file" and "demo" are taken out.
fn alone(command: &str, file: &str, opts: &[&str]) -> Value {
    let mut args = vec![command, file];
    args.extend_from_slice(opts);
    args.push("--json");
    vap_json(&args)
}

/// Runs `vap <command> FILES… <opts> --jsonl` and checks each line against the file alone.
fn check_jsonl(command: &str, files: &[String], opts: &[&str], envs: &[(&str, &str)]) {
    let mut args = vec![command];
    args.extend(files.iter().map(String::as_str));
    args.extend_from_slice(opts);
    args.push("--jsonl");
    let lines = lines_ok(&vap_with(&args, b"", envs), &format!("vap {args:?}"));
    assert_eq!(lines.len(), files.len(), "vap {args:?}: one line per file");
    for (line, file) in lines.into_iter().zip(files) {
        assert_eq!(
            without_origin(line, file),
            alone(command, file, opts),
            "vap {args:?}: the line of {file}"
        );
    }
}

/// The line of `features --jsonl` is the row of `features FILE --json`, with the names.
fn check_features_line(line: &Value, file: &str) {
    let one = alone("features", file, &[]);
    let row = &one["rows"][0];
    assert_eq!(line["file"], file);
    assert_eq!(line["file"], row["file"]);
    assert_eq!(line["demo"], row["demo"]);
    assert_eq!(line["names"], one["names"], "{file}");
    assert_eq!(line["values"], row["values"], "{file}");
}

#[test]
fn jsonl_lines_are_each_files_result_in_input_order() {
    let mut files = planar();
    files.insert(1, example("loop-3d"));
    check_jsonl("encode", &files, &[], &[]);
    check_jsonl(
        "encode",
        &files,
        &["--order", "9", "--basis", "bernstein"],
        &[],
    );
    check_jsonl("dmp", &files, &["--weights", "12"], &[]);
    check_jsonl("curvature", &files, &["--order", "12"], &[]);
    check_jsonl("curvature", &files, &["--order", "12", "--no-series"], &[]);

    // features: every line has the file's row and the column names.
    let files = planar();
    let mut args = vec!["features"];
    args.extend(files.iter().map(String::as_str));
    args.push("--jsonl");
    let lines = lines_ok(&vap(&args), "features --jsonl");
    assert_eq!(lines.len(), files.len());
    for (line, file) in lines.iter().zip(&files) {
        check_features_line(line, file);
    }
    // With --embed the points come at the end, one a line, as the --json array has them.
    args.extend(["--embed", "pca"]);
    let lines = lines_ok(&vap(&args), "features --jsonl --embed");
    let mut json_args = args.clone();
    json_args.retain(|a| *a != "--jsonl");
    json_args.push("--json");
    let array = vap_json(&json_args);
    assert_eq!(Value::from(lines), array);
}

#[test]
fn dmp_gives_a_line_per_file_and_weight_count() {
    let files = planar();
    let out = vap(&["dmp", &files[0], &files[1], "--weights", "5,9", "--jsonl"]);
    let lines = lines_ok(&out, "dmp --weights 5,9 --jsonl");
    let order: Vec<(&str, u64)> = lines
        .iter()
        .map(|l| (l["file"].as_str().unwrap(), l["weights"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        order,
        [
            (files[0].as_str(), 5),
            (files[0].as_str(), 9),
            (files[1].as_str(), 5),
            (files[1].as_str(), 9)
        ]
    );
    let array = vap_json(&["dmp", &files[0], &files[1], "--weights", "5,9", "--json"]);
    assert_eq!(Value::from(lines), array);
}

/// Many more files than the window of files in flight (4 on one thread), one repeated file
/// among them: every line comes, in order, and each is its file's result.
#[test]
fn more_files_than_the_window_all_come_in_order() {
    let files = planar();
    let many: Vec<String> = (0..37)
        .map(|i| files[(i * 3) % files.len()].clone())
        .collect();
    let list: String = many.iter().map(|f| format!("{f}\n")).collect();
    let opts = ["--basis", "bernstein", "--order", "7"];
    let expected: Vec<Value> = files.iter().map(|f| alone("encode", f, &opts)).collect();
    for threads in ["1", "2", "3"] {
        let mut args = vec!["encode", "--files-from", "-", "--jsonl"];
        args.extend_from_slice(&opts);
        let out = vap_with(&args, list.as_bytes(), &[("RAYON_NUM_THREADS", threads)]);
        let lines = lines_ok(&out, &format!("{threads} threads"));
        assert_eq!(lines.len(), many.len(), "{threads} threads");
        for (i, (line, file)) in lines.into_iter().zip(&many).enumerate() {
            let want = &expected[(i * 3) % files.len()];
            assert_eq!(
                &without_origin(line, file),
                want,
                "{threads} threads, line {}",
                i + 1
            );
        }
    }
}

#[test]
fn a_directory_is_searched_recursively_in_sorted_order() {
    let dir = tmp("directory");
    let tree = dir.join("tree");
    for sub in ["a/deep", "c", ".hidden", "empty"] {
        std::fs::create_dir_all(tree.join(sub)).unwrap();
    }
    let [tremor, reach, turn, passage] = <[String; 4]>::try_from(planar()).unwrap();
    let copy = |from: &str, to: &str| -> String {
        let path = tree.join(to);
        std::fs::copy(from, &path).unwrap();
        path.to_str().unwrap().to_owned()
    };
    // Found depth first, each folder's names in byte order ("B" < "a" < "b.csv" < "c").
    let want = [
        copy(&tremor, "B.CSV"),
        copy(&reach, "a/deep/z.csv"),
        copy(&turn, "a/y.csv"),
        copy(&passage, "b.csv"),
        copy(&reach, "c/x.csv"),
    ];
    // Not trajectory files, or hidden: skipped.
    copy(&reach, ".hidden/h.csv");
    copy(&reach, ".dot.csv");
    write(&tree, "notes.md", "not data\n");
    write(&tree, "c/x.csv.bak", "t,x\n0,abc\n");

    let root = tree.to_str().unwrap();
    let out = vap(&["curvature", root, "--order", "10", "--jsonl", "--no-series"]);
    let lines = lines_ok(&out, "curvature DIR --jsonl");
    let files: Vec<&str> = lines.iter().map(|l| l["file"].as_str().unwrap()).collect();
    assert_eq!(files, want);
    for (line, file) in lines.iter().zip(&want) {
        assert_eq!(
            without_origin(line.clone(), file),
            alone("curvature", file, &["--order", "10", "--no-series"])
        );
    }

    // A directory among files stands in its place; the same tree always gives the same list.
    let mut args = vec!["encode", &tremor];
    args.push(root);
    args.push(&passage);
    args.push("--jsonl");
    let lines = lines_ok(&vap(&args), "encode FILE DIR FILE");
    let files: Vec<&str> = lines.iter().map(|l| l["file"].as_str().unwrap()).collect();
    let mut expected = vec![tremor.as_str()];
    expected.extend(want.iter().map(String::as_str));
    expected.push(&passage);
    assert_eq!(files, expected);

    // A directory with no trajectory file under it is a bad input that says so.
    let empty = tree.join("empty");
    assert_fails(
        &["encode", empty.to_str().unwrap()],
        empty.to_str().unwrap(),
        "no trajectory files under",
    );
}

#[test]
fn a_dash_reads_standard_input() {
    let [tremor, reach, ..] = <[String; 4]>::try_from(planar()).unwrap();
    let text = std::fs::read(&reach).unwrap();
    for (command, opts) in [
        ("encode", &[][..]),
        ("dmp", &["--weights", "10"][..]),
        ("curvature", &["--order", "10"][..]),
    ] {
        let mut args = vec![command, "-"];
        args.extend_from_slice(opts);
        args.push("--json");
        let out = vap_with(&args, &text, &[]);
        assert!(out.status.success(), "vap {args:?}: {}", stderr(&out));
        let from_stdin: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(from_stdin, alone(command, &reach, opts), "vap {args:?}");
    }
    // Among files, standard input is named <stdin> in its place.
    let out = vap_with(&["encode", &tremor, "-", &tremor, "--jsonl"], &text, &[]);
    let lines = lines_ok(&out, "encode FILE - FILE --jsonl");
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[1]["file"], "<stdin>");
    assert_eq!(
        without_origin(lines[1].clone(), "<stdin>"),
        alone("encode", &reach, &[])
    );
    assert_eq!(
        without_origin(lines[2].clone(), &tremor),
        alone("encode", &tremor, &[])
    );
    // Standard input is read once.
    assert_usage_error(&["encode", "-", "-"], "read once");
    assert_usage_error(&["encode", "-", "--files-from", "-"], "read once");
}

#[test]
fn files_from_reads_a_list_from_a_file_or_standard_input() {
    let dir = tmp("files_from");
    let files = planar();
    // Blank and blank-looking lines, a comment and a CRLF line end are skipped or trimmed.
    let list = format!(
        "{}\n\n   \n# a comment\n{}\r\n{}\n{}\n\n",
        files[0], files[1], files[2], files[3]
    );
    let from_stdin = vap_with(
        &["encode", "--files-from", "-", "--jsonl"],
        list.as_bytes(),
        &[],
    );
    let listed = write(&dir, "list.txt", &list);
    let from_file = vap(&["encode", "--files-from", &listed, "--jsonl"]);
    let mut args = vec!["encode"];
    args.extend(files.iter().map(String::as_str));
    args.push("--jsonl");
    let direct = vap(&args);
    let direct_lines = lines_ok(&direct, "encode FILES --jsonl");
    assert_eq!(direct_lines.len(), 4);
    assert_eq!(lines_ok(&from_stdin, "--files-from -"), direct_lines);
    assert_eq!(lines_ok(&from_file, "--files-from LIST"), direct_lines);

    // FILEs come first, then the list's.
    let out = vap_with(
        &[
            "dmp",
            &files[3],
            "--files-from",
            "-",
            "--weights",
            "8",
            "--jsonl",
        ],
        format!("{}\n{}\n", files[0], files[1]).as_bytes(),
        &[],
    );
    let lines = lines_ok(&out, "dmp FILE --files-from -");
    let names: Vec<&str> = lines.iter().map(|l| l["file"].as_str().unwrap()).collect();
    assert_eq!(names, [&files[3], &files[0], &files[1]]);

    // A list naming nothing is refused; a listed file that cannot be read says where it was.
    let empty = write(&dir, "empty.txt", "\n# nothing\n\n");
    assert_fails(
        &["encode", "--files-from", &empty],
        &empty,
        "lists no files",
    );
    let missing = dir.join("missing.csv");
    let missing = missing.to_str().unwrap();
    let list = write(&dir, "bad-list.txt", format!("{}\n{missing}\n", files[0]));
    let out = vap(&["encode", "--files-from", &list, "--jsonl"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.starts_with(&format!("vap: {missing}: cannot read: ")),
        "{err}"
    );
    assert!(
        err.contains(&format!("listed on line 2 of {list}")),
        "{err}"
    );
}

/// A file `vap` refuses, and the one-line message it gives alone (without `vap: `).
fn bad_file(dir: &Path) -> (String, String) {
    let bad = write(dir, "bad.csv", "t,x,y\n0,1,2\n1,abc,3\n2,4,5\n");
    let out = vap(&["encode", &bad]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    let message = err.trim_end().strip_prefix("vap: ").unwrap().to_owned();
    assert!(message.starts_with(&format!("{bad}: line 3")), "{message}");
    (bad, message)
}

#[test]
fn keep_going_puts_an_error_line_in_place_and_exits_1() {
    let dir = tmp("keep_going");
    let (bad, message) = bad_file(&dir);
    let missing: PathBuf = dir.join("missing.csv");
    let missing = missing.to_str().unwrap();
    let files = planar();
    let inputs = [
        files[0].as_str(),
        files[1].as_str(),
        bad.as_str(),
        files[2].as_str(),
        missing,
    ];
    for (command, opts) in [
        ("encode", &[][..]),
        ("dmp", &["--weights", "10"][..]),
        ("curvature", &["--order", "10"][..]),
        ("features", &[][..]),
    ] {
        let mut args = vec![command];
        args.extend_from_slice(&inputs);
        args.extend_from_slice(opts);
        args.extend(["--jsonl", "--keep-going"]);
        let out = vap(&args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "vap {args:?}: {err}");
        assert_eq!(
            err, "vap: --keep-going: 2 of 5 inputs failed\n",
            "vap {args:?}"
        );
        let lines = parse_lines(&stdout(&out), &format!("vap {args:?}"));
        assert_eq!(lines.len(), 5, "vap {args:?}");
        assert_eq!(
            lines[2],
            serde_json::json!({"file": bad, "error": message}),
            "vap {args:?}"
        );
        let mut one = vec![command, missing];
        one.extend_from_slice(opts);
        let missing_alone = stderr(&vap(&one));
        assert_eq!(
            lines[4],
            serde_json::json!({
                "file": missing,
                "error": missing_alone.trim_end().strip_prefix("vap: ").unwrap(),
            }),
            "vap {args:?}"
        );
        for (i, file) in [(0, &files[0]), (1, &files[1]), (3, &files[2])] {
            if command == "features" {
                check_features_line(&lines[i], file);
            } else {
                assert_eq!(
                    without_origin(lines[i].clone(), file),
                    alone(command, file, opts),
                    "vap {args:?}: line {}",
                    i + 1
                );
            }
        }
    }

    // --json --keep-going: the error object in its place in the array.
    let out = vap(&[
        "encode",
        &files[0],
        &bad,
        &files[1],
        "--json",
        "--keep-going",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let array: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(array.as_array().unwrap().len(), 3);
    assert_eq!(array[1], serde_json::json!({"file": bad, "error": message}));
    assert_eq!(array[2]["file"], files[1].as_str());
}

#[test]
fn without_keep_going_a_bad_file_stops_with_its_message() {
    let dir = tmp("stops");
    let (bad, message) = bad_file(&dir);
    let files = planar();
    for command in ["encode", "curvature"] {
        // --jsonl: what came before the bad file is printed, then the command stops there.
        let args = [command, &files[0], &bad, &files[1], &files[2], "--jsonl"];
        let out = vap(&args);
        assert_eq!(out.status.code(), Some(1), "vap {args:?}");
        assert_eq!(stderr(&out), format!("vap: {message}\n"), "vap {args:?}");
        let lines = parse_lines(&stdout(&out), &format!("vap {args:?}"));
        assert_eq!(
            lines.len(),
            1,
            "vap {args:?}: only the file before the bad one"
        );
        assert_eq!(
            without_origin(lines[0].clone(), &files[0]),
            alone(command, &files[0], &[])
        );
        // Without --jsonl nothing is printed but the error.
        assert_fails(
            &[command, &files[0], &bad, &files[1], "--json"],
            &bad,
            "not a number",
        );
    }
    // A bad first file: nothing at all is printed.
    assert_fails(
        &["dmp", &bad, &files[0], "--weights", "6", "--jsonl"],
        &bad,
        "not a number",
    );
}

/// `--jsonl` writes each file's line when it is done: the first lines come while the last
/// input (a FIFO nobody writes to yet) is still being read.
#[cfg(target_os = "linux")]
#[test]
fn jsonl_lines_come_before_the_last_file_is_read() {
    use std::io::BufRead as _;
    use std::os::unix::fs::OpenOptionsExt as _;
    use std::sync::mpsc;
    use std::time::{Duration, Instant};

    let dir = tmp("streams");
    let fifo = dir.join("later.csv");
    let c_path = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo reads the NUL-terminated path it is given, which outlives the call.
    #[allow(unsafe_code)]
    let made = unsafe { libc::mkfifo(c_path.as_ptr(), 0o600) };
    assert_eq!(made, 0, "mkfifo: {}", std::io::Error::last_os_error());
    let files = planar();
    let mut child = Command::new(env!("CARGO_BIN_EXE_vap"))
        .args(["encode", &files[0], &files[1]])
        .arg(&fifo)
        .arg("--jsonl")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    let out = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        for line in std::io::BufReader::new(out).lines() {
            let _ = tx.send(line.unwrap());
        }
    });
    let mut early = Vec::new();
    while early.len() < 2 {
        match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(line) => early.push(line),
            Err(_) => break,
        }
    }
    // Now feed the FIFO, whatever came: opened without blocking (it fails while `vap` has not
    // opened it for reading), so a `vap` that never opens it cannot hang the test.
    let started = Instant::now();
    let mut writer = loop {
        match std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&fifo)
        {
            Ok(f) => break Some(f),
            Err(_) if started.elapsed() < Duration::from_secs(60) => {
                if child.try_wait().unwrap().is_some() {
                    break None;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(_) => break None,
        }
    };
    // The example is smaller than a pipe's buffer: one write does not wait.
    if let Some(w) = writer.as_mut() {
        w.write_all(&std::fs::read(&files[2]).unwrap()).unwrap();
    }
    drop(writer);
    if early.len() < 2 {
        let _ = child.kill();
    }
    let status = child.wait().unwrap();
    reader.join().unwrap();
    assert_eq!(
        early.len(),
        2,
        "the first two lines did not come before the FIFO was written"
    );
    assert!(status.success(), "{status}");
    let rest: Vec<String> = rx.try_iter().collect();
    assert_eq!(rest.len(), 1);
    let last: Value = serde_json::from_str(&rest[0]).unwrap();
    assert_eq!(
        without_origin(last, fifo.to_str().unwrap()),
        alone("encode", &files[2], &[])
    );
}

#[test]
fn help_documents_the_batch_options() {
    for command in ["encode", "dmp", "curvature", "features"] {
        let help = common::vap_ok(&[command, "--help"]);
        for flag in [
            "--files-from <LIST|->",
            "--jsonl",
            "--keep-going",
            "a directory",
        ] {
            assert!(help.contains(flag), "vap {command} --help: no {flag:?}");
        }
    }
    let help = common::vap_ok(&["features", "--help"]);
    assert!(help.contains("never its samples"), "{help}");
}
