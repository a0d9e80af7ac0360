//! Memory is bounded per process, not per file: sixteen `/dev/zero` arguments read on sixteen
//! threads are all refused, and `vap` never holds much more than one of them at once.
//!
//! This file holds one test so that the peak memory of the children it waited for
//! (getrusage(RUSAGE_CHILDREN)) is that of the one `vap` it runs.

#![cfg(target_os = "linux")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

/// The largest resident set of any child waited for, in bytes.
fn children_peak_rss() -> u64 {
    // SAFETY: getrusage only writes the struct it is given, which is zeroed and ours.
    #[allow(unsafe_code)]
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        assert_eq!(libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage), 0);
        usage
    };
    // Linux gives ru_maxrss in KiB.
    u64::try_from(usage.ru_maxrss).unwrap() * 1024
}

#[test]
fn sixteen_dev_zero_arguments_are_refused_within_one_budget() {
    if !std::path::Path::new("/dev/zero").exists() {
        return;
    }
    let files = vec!["/dev/zero"; 16];
    let out = Command::new(env!("CARGO_BIN_EXE_vap"))
        .arg("encode")
        .args(&files)
        // As on a machine of sixteen cores, whatever this one has.
        .env("RAYON_NUM_THREADS", "16")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(out.stdout.is_empty());
    let limit = 256 * 1024 * 1024;
    let want = format!(
        "vap: /dev/zero: too large: {} bytes, over the limit of {limit} bytes",
        limit + 1
    );
    assert_eq!(err.lines().count(), 16, "{err}");
    assert!(err.lines().all(|l| l == want), "{err}");
    let peak = children_peak_rss();
    assert!(
        peak < 1 << 30,
        "vap held {} MiB at its peak, over 1 GiB",
        peak >> 20
    );
    eprintln!("peak resident memory: {} MiB", peak >> 20);
}
