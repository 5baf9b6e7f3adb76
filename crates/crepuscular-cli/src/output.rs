//! Output directories and what a run promises about them (README, "Output directories").
//!
//! `render` and `bench` write into an [`OutputDir`]: the run holds an exclusive lock on it
//! (`.crepuscular.lock`, `flock`-style, released when the process ends however it ends, so a
//! lock left by a killed run is simply taken over), removes the outputs of its own kind left by
//! an earlier run (only names matching its patterns, and their temporary files), and, when it
//! fails before it wrote anything worth keeping, removes what it wrote and the directories it
//! created. `export` builds its directory beside the target under a temporary name and renames
//! it into place only when complete ([`Staging`]).
//!
//! No paper: command-line plumbing.

use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use crate::console::shown_path;

/// The lock file inside a locked output directory.
pub const LOCK_FILE: &str = ".crepuscular.lock";

/// Which file names a kind of run writes (and so may remove as stale).
pub type Owns = fn(&str) -> bool;

/// `PREFIX` + digits + one of `exts`, e.g. `frame_0042.png`.
pub fn numbered(name: &str, prefix: &str, exts: &[&str]) -> bool {
    let Some(rest) = name.strip_prefix(prefix) else { return false };
    exts.iter().any(|ext| {
        rest.strip_suffix(ext).is_some_and(|digits| !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// The temporary name `crepuscular::image::write_atomic` gives an owned file: `.NAME.tmpPID`.
pub fn is_stale_tmp(name: &str, owns: Owns) -> bool {
    let Some(rest) = name.strip_prefix('.') else { return false };
    let Some((base, pid)) = rest.rsplit_once(".tmp") else { return false };
    !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) && owns(base)
}

/// Creates `path` and its missing parents; returns those it created, deepest first.
fn create_dirs(path: &Path) -> anyhow::Result<Vec<PathBuf>> {
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => return Ok(Vec::new()),
        Ok(_) => bail!("{} exists and is not a directory", shown_path(path)),
        Err(_) => {}
    }
    let missing: Vec<PathBuf> = path
        .ancestors()
        .take_while(|a| !a.as_os_str().is_empty() && fs::symlink_metadata(a).is_err())
        .map(Path::to_path_buf)
        .collect();
    fs::create_dir_all(path).with_context(|| format!("creating {}", shown_path(path)))?;
    Ok(missing)
}

/// Removes the (empty) directories in `created`, deepest first; leaves any that are not empty.
fn remove_created(created: &[PathBuf]) {
    for d in created {
        if fs::remove_dir(d).is_err() {
            break;
        }
    }
}

/// Removes the files in `dir` that `owns` names, and their temporary files; returns how many.
fn remove_owned(dir: &Path, owns: Owns) -> anyhow::Result<usize> {
    let mut removed = 0;
    let entries = fs::read_dir(dir).with_context(|| format!("reading {}", shown_path(dir)))?;
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", shown_path(dir)))?;
        let Some(name) = entry.file_name().to_str().map(str::to_owned) else { continue };
        // Directories are never removed, whatever their name.
        let is_dir = entry.file_type().map(|t| t.is_dir()).unwrap_or(true);
        if !is_dir && (owns(&name) || is_stale_tmp(&name, owns)) {
            let path = entry.path();
            fs::remove_file(&path).with_context(|| format!("removing stale output {}", shown_path(&path)))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// An exclusive lock on a directory: `.crepuscular.lock` holding the holder's pid, locked with
/// [`File::try_lock`]. The operating system releases the lock when the holder exits, killed or
/// not, so a lock file left behind by a dead run is not locked and the next run takes it over.
struct Lock {
    file: File,
    path: PathBuf,
}

impl Lock {
    fn acquire(dir: &Path) -> anyhow::Result<Option<Lock>> {
        let path = dir.join(LOCK_FILE);
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .with_context(|| format!("creating the lock file {}", shown_path(&path)))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut pid = String::new();
                    let _ = file.read_to_string(&mut pid);
                    let holder = match pid.trim().parse::<u32>() {
                        Ok(pid) => format!("pid {pid}"),
                        Err(_) => "pid not yet written".to_string(),
                    };
                    bail!(
                        "output directory {} is in use by another crepuscular run ({holder}; lock file {}): \
                         wait for it to finish or choose another --out",
                        shown_path(dir),
                        LOCK_FILE
                    );
                }
                Err(TryLockError::Error(e)) if e.kind() == std::io::ErrorKind::Unsupported => {
                    note!("note: {} cannot be locked here ({e}); runs into it are not kept apart", shown_path(dir));
                    return Ok(None);
                }
                Err(TryLockError::Error(e)) => {
                    return Err(e).with_context(|| format!("locking {}", shown_path(&path)));
                }
            }
            // The previous holder unlinks the file before unlocking it: if that happened
            // between our open and our lock, we hold a lock on a file nobody else will see.
            if !still_linked(&file, &path) {
                continue;
            }
            let written = file.set_len(0).and_then(|()| writeln!(file, "{}", std::process::id()));
            written.with_context(|| format!("writing {}", shown_path(&path)))?;
            return Ok(Some(Lock { file, path }));
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Unlink first, then unlock (when `file` closes): see `still_linked`.
        let _ = fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(unix)]
fn still_linked(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn still_linked(_file: &File, path: &Path) -> bool {
    path.exists()
}

/// A locked output directory of `render` or `bench`.
pub struct OutputDir {
    path: PathBuf,
    owns: Owns,
    /// Directories this run created, deepest first.
    created: Vec<PathBuf>,
    /// Whether [`OutputDir::clean`] ran: from then on every owned file is this run's.
    cleaned: bool,
    /// Whether something worth keeping was written (the first frame, the first bench cell).
    keep: bool,
    lock: Option<Lock>,
}

impl OutputDir {
    /// Creates `path` if needed and locks it. Nothing else is touched yet.
    pub fn open(path: &Path, owns: Owns) -> anyhow::Result<Self> {
        let created = create_dirs(path)?;
        let lock = match Lock::acquire(path) {
            Ok(lock) => lock,
            Err(e) => {
                remove_created(&created);
                return Err(e);
            }
        };
        Ok(Self { path: path.to_path_buf(), owns, created, cleaned: false, keep: false, lock })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Removes the outputs of this kind an earlier run left (and their temporary files).
    pub fn clean(&mut self) -> anyhow::Result<()> {
        self.cleaned = true;
        let n = remove_owned(&self.path, self.owns)?;
        if n > 0 {
            note!("removed {n} files of an earlier run from {}", shown_path(&self.path));
        }
        Ok(())
    }

    /// Something worth keeping has been written: a later failure leaves the directory as it is.
    pub fn keep(&mut self) {
        self.keep = true;
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.cleaned && !self.keep {
            let _ = remove_owned(&self.path, self.owns);
        }
        drop(self.lock.take());
        if !self.keep {
            remove_created(&self.created);
        }
    }
}

/// An `export` being written: a fresh directory beside the target, renamed into place by
/// [`Staging::commit`]; dropped uncommitted, it is removed and the target is untouched.
pub struct Staging {
    tmp: PathBuf,
    target: PathBuf,
    owns: Owns,
    created: Vec<PathBuf>,
    committed: bool,
}

impl Staging {
    /// Checks `target` (absent, or a directory holding nothing but files `owns` names: an
    /// earlier export) and creates the temporary directory beside it.
    pub fn new(target: &Path, owns: Owns) -> anyhow::Result<Self> {
        let target = match fs::metadata(target) {
            Ok(m) if !m.is_dir() => bail!("--out {} exists and is not a directory", shown_path(target)),
            Ok(_) => {
                let foreign = fs::read_dir(target)
                    .with_context(|| format!("reading {}", shown_path(target)))?
                    .filter_map(Result::ok)
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .find(|n| !(owns(n) || is_stale_tmp(n, owns)));
                if let Some(name) = foreign {
                    bail!(
                        "--out {} holds `{}`, which export did not write: export replaces the whole directory, so \
                         give a new or empty directory (or an earlier export's)",
                        shown_path(target),
                        crate::console::shown(&name)
                    );
                }
                fs::canonicalize(target).with_context(|| format!("resolving {}", shown_path(target)))?
            }
            Err(_) => target.to_path_buf(),
        };
        let Some(name) = target.file_name().map(|n| n.to_string_lossy().into_owned()) else {
            bail!("--out {} does not name a directory", shown_path(&target));
        };
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let created = create_dirs(&parent)?;
        let tmp = parent.join(format!(".{name}.tmp{}", std::process::id()));
        let _ = fs::remove_dir_all(&tmp); // a dead run's with our pid (the pid was reused)
        if let Err(e) = fs::create_dir(&tmp) {
            remove_created(&created);
            return Err(e).with_context(|| format!("creating {}", shown_path(&tmp)));
        }
        Ok(Self { tmp, target, owns, created, committed: false })
    }

    /// Where to write the files.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Moves the finished directory into place, replacing an earlier export there.
    pub fn commit(mut self) -> anyhow::Result<()> {
        let shown_target = shown_path(&self.target);
        if fs::symlink_metadata(&self.target).is_ok() {
            let name = self.target.file_name().unwrap_or_default().to_string_lossy().into_owned();
            let old = self.target.with_file_name(format!(".{name}.old{}", std::process::id()));
            let _ = fs::remove_dir_all(&old);
            fs::rename(&self.target, &old).with_context(|| format!("moving the earlier {shown_target} aside"))?;
            if let Err(e) = fs::rename(&self.tmp, &self.target) {
                let _ = fs::rename(&old, &self.target);
                return Err(e).with_context(|| format!("renaming the export into {shown_target}"));
            }
            self.committed = true;
            if remove_owned(&old, self.owns).is_err() || fs::remove_dir(&old).is_err() {
                note!("note: could not remove the earlier export, moved to {}", shown_path(&old));
            }
        } else {
            fs::rename(&self.tmp, &self.target).with_context(|| format!("renaming the export into {shown_target}"))?;
            self.committed = true;
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.tmp);
            remove_created(&self.created);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(name: &str) -> bool {
        name == "stats.json" || numbered(name, "frame_", &[".png", ".pfm"])
    }

    #[test]
    fn patterns_match_only_their_own_names() {
        assert!(numbered("frame_0042.png", "frame_", &[".png"]));
        assert!(!numbered("frame_.png", "frame_", &[".png"]));
        assert!(!numbered("frame_00x2.png", "frame_", &[".png"]));
        assert!(!numbered("frame_0042.png.bak", "frame_", &[".png"]));
        assert!(is_stale_tmp(".frame_0001.png.tmp4242", frames));
        assert!(is_stale_tmp(".stats.json.tmp1", frames));
        assert!(!is_stale_tmp(".notes.txt.tmp1", frames));
        assert!(!is_stale_tmp(".stats.json.tmp", frames));
        assert!(!is_stale_tmp("stats.json.tmp12", frames));
    }
}
