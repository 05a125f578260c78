//! Running the `psps` binary and reading what it wrote.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// What a run of the binary produced.
#[derive(Debug)]
pub struct Output {
    /// Exit code (-1 if killed by a signal).
    pub code: i32,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// Runs `psps ARGS` in `cwd`.
pub fn psps(cwd: &Path, args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_psps"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the psps binary runs");
    Output {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The bundled 2D demonstration.
pub fn bundled_demo() -> PathBuf {
    repo().join("assets/demos/feeding-2d.csv")
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A JSON file (`summary.json`, `compare.json`), parsed.
pub fn json_file(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The JSON values of a JSON-lines file (e.g. verdicts.jsonl), one per line.
pub fn json_lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A fresh, empty directory under the system temp dir, removed when dropped.
///
/// Our own few lines instead of the `tempfile` crate: as a dev-dependency it switched on features
/// of crates shared with the main build (getrandom, rustix), so `cargo test --release` rebuilt
/// rapier and rerun a second time.
pub struct TempDir(PathBuf);

impl TempDir {
    /// The directory's path.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A fresh temporary directory, unique within and across test processes.
pub fn tmp() -> TempDir {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("psps-test-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    TempDir(dir)
}

/// Asserts exit code 2, no panic, and every needle in stderr.
pub fn assert_bad_input(out: &Output, needles: &[&str]) {
    assert_eq!(
        out.code, 2,
        "expected exit 2 (bad input)\nstdout: {}\nstderr: {}",
        out.stdout, out.stderr
    );
    assert!(!out.stderr.contains("panicked"), "{}", out.stderr);
    for n in needles {
        assert!(
            out.stderr.contains(n),
            "stderr should mention {n:?}:\n{}",
            out.stderr
        );
    }
}

/// Reads a `t,<channels>` CSV into (header names, columns).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols = vec![Vec::new(); names.len()];
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.push(v.parse::<f64>().unwrap());
        }
    }
    (names, cols)
}

/// Finite-difference roughness, written out independently of the psps crate:
/// the sum over channels and interior waypoints of the squared second divided
/// difference `2 ((q[i+1]-q[i])/h[i] - (q[i]-q[i-1])/h[i-1]) / (h[i-1]+h[i])`.
pub fn fd_roughness(cols: &[Vec<f64>]) -> f64 {
    let t = &cols[0];
    cols[1..]
        .iter()
        .map(|q| {
            (1..t.len() - 1)
                .map(|i| {
                    let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
                    let d = 2.0 * ((q[i + 1] - q[i]) / h1 - (q[i] - q[i - 1]) / h0) / (h0 + h1);
                    d * d
                })
                .sum::<f64>()
        })
        .sum()
}

/// The entity paths of a decoded `.rrd` file (it must decode to the end).
#[cfg(feature = "rerun")]
pub fn rrd_entities(path: &Path) -> std::collections::BTreeSet<String> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut out = std::collections::BTreeSet::new();
    for msg in DecoderApp::decode_eager(file).unwrap() {
        if let LogMsg::ArrowMsg(_, arrow_msg) = msg.unwrap() {
            let c = Chunk::from_arrow_msg(&arrow_msg).unwrap();
            out.insert(c.entity_path().to_string());
        }
    }
    out
}

/// Runs `psps ARGS` in `cwd` with `input` on stdin: (exit code, stdout, stderr).
pub fn with_stdin(cwd: &Path, args: &[&str], input: &str) -> (i32, String, String) {
    use std::io::Write;
    use std::process::Stdio;
    let mut c = Command::new(env!("CARGO_BIN_EXE_psps"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    c.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let o = c.wait_with_output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The bundled scene with fewer grains, its paths made absolute.
pub fn reduced_scene(dir: &Path, grains: usize) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo().join("scenes/rice-serving.toml")).unwrap();
    let assets = repo().join("assets");
    let text = text
        .replace("\"../assets/", &format!("\"{}/", assets.display()))
        .replace("fill_mass_g = 658.4", &format!("count = {grains}"));
    assert!(
        text.contains(&format!("count = {grains}")),
        "the scene's particle count line moved"
    );
    let p = dir.join("rice-small.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// `psps run --scene SCENE --teacher human --out OUT EXTRA...` in `cwd` with
/// `answers` piped in; asserts exit 0 and returns (stdout, stderr).
pub fn human_run(
    cwd: &Path,
    scene: &str,
    out: &Path,
    extra: &[&str],
    answers: &str,
) -> (String, String) {
    let mut args = vec![
        "run",
        "--scene",
        scene,
        "--teacher",
        "human",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (code, stdout, stderr) = with_stdin(cwd, &args, answers);
    assert_eq!(code, 0, "stdout: {stdout}\nstderr: {stderr}");
    (stdout, stderr)
}
