//! One sph per run folder: `RUN/sph.lock` holds the process id of the run writing into it, made
//! with create-new (atomic), removed when the run ends (completed, interrupted or blown up). A
//! second sph on the same folder is refused while the first lives, so two runs never mix their
//! snapshots, tables and checkpoint. A lock left by a killed run (its process gone) is stale:
//! the next run says so and takes it.

use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::{Path, PathBuf};

pub struct RunLock {
    path: PathBuf,
}

/// Whether process `pid` is alive (Linux's /proc; elsewhere every pid counts as alive, so a
/// stale lock there is removed by hand).
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

impl RunLock {
    pub fn take(dir: &Path) -> Result<RunLock> {
        let path = dir.join("sph.lock");
        loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    writeln!(f, "{}", std::process::id())
                        .and_then(|()| f.sync_all())
                        .with_context(|| format!("writing {}", path.display()))?;
                    return Ok(RunLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    match text.trim().parse::<u32>() {
                        Ok(pid) if alive(pid) => bail!(
                            "{}: another sph (process {pid}) is writing into {}; wait for it to end or stop it (two runs would mix their files), or remove the lock if that process is not an sph",
                            path.display(),
                            dir.display()
                        ),
                        _ => {
                            eprintln!(
                                "sph: {} was left by a run that is gone ({:?}): taking it",
                                path.display(),
                                text.trim()
                            );
                            std::fs::remove_file(&path).with_context(|| {
                                format!("removing the stale lock {}", path.display())
                            })?;
                        }
                    }
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("creating {}", path.display()));
                }
            }
        }
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}
