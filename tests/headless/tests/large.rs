//! Files that arrive later (dropped, picked) and files too large for the editor: each is
//! announced in the status bar with a Cancel button, read off the frame (natively on a thread),
//! opened without any input event, and reaches the document only when it reads without error.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failures are the output

mod common;

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use egui::Vec2;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use vap_app::VapApp;

const SIZE: Vec2 = Vec2::new(1280.0, 820.0);

/// Steps frames (no input events: `step` sends none) until `done`, for at most 20 s.
fn step_until(h: &mut Harness<'_, VapApp>, done: impl Fn(&VapApp) -> bool) -> usize {
    let start = Instant::now();
    let mut frames = 0;
    while !done(h.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "not done after {frames} frames: {:?}",
            h.state().status
        );
        h.step();
        frames += 1;
        std::thread::sleep(Duration::from_millis(2));
    }
    frames
}

fn table(rows: usize) -> Vec<u8> {
    let mut text = String::from("t,x,y\n");
    for j in 0..rows {
        let s = j as f64 / rows as f64;
        let _ = writeln!(text, "{s},{},{}", 3.0 * s, (6.0 * s).sin());
    }
    text.into_bytes()
}

#[test]
fn a_file_that_arrives_is_announced_then_opened_without_input_events() {
    let mut h = common::harness_sized(VapApp::with_document(None), SIZE);
    h.state().file_sender().send("walk.csv".into(), table(300));
    h.step();
    // The first frame shows it, with its size and a way out.
    assert_eq!(h.state().opening.len(), 1);
    h.get_by_label_contains("Opening walk.csv (");
    h.get_by_label("Cancel");
    let frames = step_until(&mut h, |app| app.opening.is_empty());
    assert!(
        frames >= 1,
        "read at a later frame than the one announcing it"
    );
    let app = h.state();
    assert_eq!(app.doc().demo.name, "walk");
    assert_eq!(app.doc().demo.t.len(), 300);
    assert_eq!(app.status.as_ref().unwrap().text, "Opened walk.csv.");
}

#[test]
fn a_file_too_large_for_the_editor_leaves_the_document_and_says_why() {
    let mut h = common::harness_sized(VapApp::with_document(None), SIZE);
    let before = h.state().doc().clone();
    // 250 000 valid rows: vap reads them, the editor (200 000 at most) refuses them from
    // their count.
    h.state()
        .file_sender()
        .send("tall.csv".into(), table(250_000));
    h.step();
    assert_eq!(h.state().opening.len(), 1);
    step_until(&mut h, |app| app.opening.is_empty());
    let app = h.state();
    assert_eq!(*app.doc(), before, "the document is unchanged");
    let status = app.status.clone().unwrap();
    assert!(status.is_error);
    assert_eq!(
        status.text,
        "tall.csv: too large: data rows over the limit of 200000: 250000 (the editor's limit: \
         resample the data, or use the vap command line, which reads more)"
    );
    h.step();
    h.get_by_label(&format!("Error: {}", status.text));
    // The synchronous path (the page's loadText) says the same.
    let e = h
        .state_mut()
        .open_bytes("tall.csv", &table(250_000))
        .unwrap_err();
    assert_eq!(e, status.text);
    assert_eq!(*h.state().doc(), before);
}

#[test]
fn cancel_drops_the_files_unopened() {
    let mut h = common::harness_sized(VapApp::with_document(None), SIZE);
    let before = h.state().doc().clone();
    let sink = h.state().file_sender();
    // A file that takes a while to read (199 999 rows, within the editor's bounds), and one
    // behind it.
    sink.send("first.csv".into(), table(199_999));
    sink.send("second.csv".into(), table(60));
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    h.step();
    assert!(h.state().opening.is_empty());
    // Whatever the reading thread still finishes goes nowhere.
    for _ in 0..50 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    let app = h.state();
    assert_eq!(*app.doc(), before);
    assert_eq!(
        app.status.as_ref().unwrap().text,
        "Did not open first.csv and 1 more."
    );
}

#[test]
fn files_in_line_open_one_after_the_other() {
    let mut h = common::harness_sized(VapApp::with_document(None), SIZE);
    let sink = h.state().file_sender();
    sink.send("bad.csv".into(), b"t,x\n0,1\n1,oops\n".to_vec());
    sink.send("good.csv".into(), table(40));
    h.step();
    assert_eq!(h.state().opening.len(), 2);
    step_until(&mut h, |app| app.opening.is_empty());
    let app = h.state();
    assert_eq!(app.doc().demo.name, "good");
    // One undo step: the refused file made none.
    assert_eq!(app.history_len().0, 1);
}

/// A dropped file on disk that counts how often its contents are read.
#[derive(Debug)]
struct OnDisk {
    path: std::path::PathBuf,
    reads: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

impl egui::DroppedFile for OnDisk {
    fn path(&self) -> &std::path::Path {
        &self.path
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        self.reads.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        std::fs::read(&self.path).map_err(|e| e.to_string())
    }
}

#[test]
fn a_dropped_file_over_the_editor_s_size_is_refused_unread() {
    let dir = std::env::temp_dir().join(format!("vap-large-drop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A sparse file: 1 GiB by its size, no disk used.
    let path = dir.join("huge.csv");
    std::fs::File::create(&path)
        .unwrap()
        .set_len(1 << 30)
        .unwrap();
    let mut h = common::harness_sized(VapApp::with_document(None), SIZE);
    let before = h.state().doc().clone();
    let reads = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(OnDisk {
            path: path.clone(),
            reads: reads.clone(),
        }));
    h.step();
    step_until(&mut h, |app| app.opening.is_empty());
    h.step();
    let app = h.state();
    assert_eq!(
        reads.load(std::sync::atomic::Ordering::SeqCst),
        0,
        "never read"
    );
    assert_eq!(*app.doc(), before, "the document is unchanged");
    let status = app.status.clone().unwrap();
    assert!(status.is_error);
    assert!(
        status.text.contains("huge.csv: too large for the editor")
            && status.text.ends_with(": 1073741824 bytes"),
        "{}",
        status.text
    );
    // A small file dropped the same way opens.
    let small = dir.join("walk.csv");
    std::fs::write(&small, table(120)).unwrap();
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(OnDisk {
            path: small,
            reads: reads.clone(),
        }));
    h.step();
    step_until(&mut h, |app| {
        app.opening.is_empty() && app.doc().demo.t.len() == 120
    });
    assert_eq!(reads.load(std::sync::atomic::Ordering::SeqCst), 1);
    let _ = std::fs::remove_dir_all(&dir);
}
