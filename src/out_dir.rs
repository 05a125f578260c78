//! A run's output folder that never loses an earlier result: everything is
//! written into a staging folder beside `--out` (`.NAME.partial-PID`) and
//! renamed into place only when the run succeeds. A failed or interrupted run
//! leaves the earlier results as they were (a killed run leaves its staging
//! folder, which names the process, and the next run into the same `--out`
//! removes it once that process is gone, saying so on stderr); a folder that
//! already holds results is replaced only with `--overwrite`, and refused
//! before any work without it.

use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::exit::{bad_input, internal};

/// The output folder of one run (see the module docs).
#[derive(Debug)]
pub struct OutDir {
    target: PathBuf,
    /// The folder `--out` is in.
    parent: PathBuf,
    /// `--out`'s folder name.
    name: String,
    staging: PathBuf,
    old: PathBuf,
    committed: bool,
}

impl OutDir {
    /// Checks `target` (`--out`) before any work: a folder that holds
    /// anything needs `overwrite`; a file, or a path without a folder name,
    /// is refused. Nothing is created yet.
    pub fn check(target: &Path, overwrite: bool) -> Result<Self> {
        let shown = target.display();
        if target.exists() {
            if !target.is_dir() {
                return Err(bad_input(format!(
                    "--out {shown}: exists and is not a folder"
                )));
            }
            let non_empty = std::fs::read_dir(target)
                .map_err(|e| bad_input(format!("--out {shown}: cannot read the folder: {e}")))?
                .next()
                .is_some();
            if non_empty && !overwrite {
                return Err(bad_input(format!(
                    "--out {shown}: the folder already holds results; give --overwrite to replace them \
                     (they are replaced only once the new run has succeeded), or another --out"
                )));
            }
        }
        let name = target
            .file_name()
            .ok_or_else(|| {
                bad_input(format!(
                    "--out {shown}: give a folder name (e.g. out/run1), not `{shown}`"
                ))
            })?
            .to_string_lossy()
            .into_owned();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let pid = std::process::id();
        Ok(Self {
            target: target.to_path_buf(),
            staging: parent.join(format!(".{name}.partial-{pid}")),
            old: parent.join(format!(".{name}.old-{pid}")),
            parent,
            name,
            committed: false,
        })
    }

    /// Creates the (empty) staging folder, after removing the staging folders
    /// of this `--out` that killed runs left (see [`Self::remove_stale`]);
    /// failure is bad input naming `--out`.
    pub fn create(&self) -> Result<()> {
        for (dir, pid) in self.remove_stale() {
            eprintln!(
                "psps: removed {}, the staging folder of an earlier run into {} (process {pid}, no longer running)",
                dir.display(),
                self.target.display()
            );
        }
        let cannot = |e: std::io::Error| {
            bad_input(format!(
                "--out {}: cannot create the folder: {e}",
                self.target.display()
            ))
        };
        if self.staging.exists() {
            // left by a killed process that had our pid
            std::fs::remove_dir_all(&self.staging).map_err(cannot)?;
        }
        std::fs::create_dir_all(&self.staging).map_err(cannot)
    }

    /// Removes the staging folders `.NAME.partial-PID` beside `--out` (this
    /// `--out`'s only) whose process is no longer running, and returns them
    /// with their PIDs. A folder whose process may still run (or where that
    /// cannot be told: no `/proc`) is left alone, as is one that cannot be
    /// removed.
    pub fn remove_stale(&self) -> Vec<(PathBuf, u32)> {
        let prefix = format!(".{}.partial-", self.name);
        let own = std::process::id();
        let Ok(entries) = std::fs::read_dir(&self.parent) else {
            return Vec::new();
        };
        let mut removed = Vec::new();
        for e in entries.flatten() {
            let file_name = e.file_name();
            let Some(pid) = file_name
                .to_str()
                .and_then(|n| n.strip_prefix(&prefix))
                .and_then(|p| p.parse::<u32>().ok())
            else {
                continue;
            };
            let path = e.path();
            if pid != own
                && process_gone(pid)
                && path.is_dir()
                && std::fs::remove_dir_all(&path).is_ok()
            {
                removed.push((path, pid));
            }
        }
        removed.sort();
        removed
    }

    /// Where the run writes while it runs (the staging folder).
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Where the results end up (`--out`).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Renames the staging folder into place, replacing what `--out` held.
    pub fn commit(mut self) -> Result<()> {
        let had_old = self.target.exists();
        if had_old {
            std::fs::rename(&self.target, &self.old).map_err(|e| {
                internal(
                    format!(
                        "moving the earlier results in {} aside",
                        self.target.display()
                    ),
                    e,
                )
            })?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = std::fs::rename(&self.old, &self.target);
            }
            return Err(internal(
                format!(
                    "moving the results from {} to {}",
                    self.staging.display(),
                    self.target.display()
                ),
                e,
            ));
        }
        self.committed = true;
        if had_old {
            if let Err(e) = std::fs::remove_dir_all(&self.old) {
                eprintln!(
                    "warning: could not remove the replaced results in {}: {e}",
                    self.old.display()
                );
            }
        }
        Ok(())
    }
}

/// Whether no process `pid` is running (Linux: no `/proc/PID`). `false`
/// where that cannot be told (no `/proc/self`), so nothing is removed there.
fn process_gone(pid: u32) -> bool {
    let proc = Path::new("/proc");
    proc.join("self").exists() && !proc.join(pid.to_string()).exists()
}

impl Drop for OutDir {
    /// A run that did not commit leaves nothing of its own behind.
    fn drop(&mut self) {
        if !self.committed && self.staging.exists() {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_are_replaced_only_on_commit() {
        let dir = std::env::temp_dir().join(format!("psps-outdir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let target = dir.join("run");
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join("summary.json"), "old").unwrap();
        let e = OutDir::check(&target, false).unwrap_err().to_string();
        assert!(e.contains("--overwrite"), "{e}");
        // a run that fails: dropped without commit
        {
            let o = OutDir::check(&target, true).unwrap();
            o.create().unwrap();
            std::fs::write(o.path().join("summary.json"), "new").unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(target.join("summary.json")).unwrap(),
            "old"
        );
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "no staging folder left"
        );
        // a run that succeeds
        let o = OutDir::check(&target, true).unwrap();
        o.create().unwrap();
        std::fs::write(o.path().join("summary.json"), "new").unwrap();
        o.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(target.join("summary.json")).unwrap(),
            "new"
        );
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "nothing beside it"
        );
        let file = dir.join("f");
        std::fs::write(&file, "").unwrap();
        assert!(OutDir::check(&file, true).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    /// A PID that ran and is gone: a child process that has exited (and was
    /// waited for).
    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    #[cfg(unix)]
    #[test]
    fn staging_folders_of_killed_runs_into_the_same_out_are_removed() {
        let dir = std::env::temp_dir().join(format!("psps-outdir-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let dead = dead_pid();
        let alive = std::os::unix::process::parent_id();
        let stale = dir.join(format!(".run.partial-{dead}"));
        let running = dir.join(format!(".run.partial-{alive}"));
        let other = dir.join(format!(".other.partial-{dead}"));
        for d in [&stale, &running, &other] {
            std::fs::create_dir_all(d).unwrap();
            std::fs::write(d.join("summary.json"), "partial").unwrap();
        }
        let o = OutDir::check(&dir.join("run"), false).unwrap();
        if Path::new("/proc/self").exists() {
            assert_eq!(o.remove_stale(), vec![(stale.clone(), dead)]);
            assert!(!stale.exists(), "the killed run's staging folder is gone");
        } else {
            assert!(o.remove_stale().is_empty(), "nothing removed without /proc");
        }
        assert!(running.exists(), "a running process's staging folder stays");
        assert!(other.exists(), "another --out's staging folder stays");
        o.create().unwrap();
        assert!(o.path().is_dir());
        drop(o);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
