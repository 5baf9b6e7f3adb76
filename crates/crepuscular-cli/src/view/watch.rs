//! Watching the scene file: its modification time and length, polled every half second (no
//! file-notification dependency; a scene file is small and polling is one `stat`).
//!
//! No paper: command-line plumbing.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// How often the file is looked at.
pub const POLL_EVERY: Duration = Duration::from_millis(500);

pub struct Watcher {
    path: PathBuf,
    seen: Option<(SystemTime, u64)>,
    /// The file was missing when last looked at (reported once, until it comes back).
    gone: bool,
    polled: Instant,
}

/// What a look at the file found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seen {
    /// As before (or still missing).
    Same,
    /// Changed, or back after it was missing: reload it.
    Changed,
    /// It has just disappeared (deleted, or moved away): the viewer says so.
    Gone,
}

fn stamp(path: &Path) -> Option<(SystemTime, u64)> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.modified().ok()?, m.len()))
}

impl Watcher {
    /// Watches `path` from its current state on.
    pub fn new(path: &Path) -> Self {
        Self { path: path.to_path_buf(), seen: stamp(path), gone: false, polled: Instant::now() }
    }

    /// What changed since the file was last seen (at most one `stat` per [`POLL_EVERY`]).
    /// A file that disappears is [`Seen::Gone`] once, not a change (editors replace files by
    /// renaming): its reappearance is a change.
    pub fn poll(&mut self) -> Seen {
        if self.polled.elapsed() < POLL_EVERY {
            return Seen::Same;
        }
        self.polled = Instant::now();
        self.check()
    }

    /// [`Watcher::poll`] without the rate limit.
    pub fn check(&mut self) -> Seen {
        match stamp(&self.path) {
            Some(now) if Some(now) != self.seen || self.gone => {
                self.seen = Some(now);
                self.gone = false;
                Seen::Changed
            }
            Some(_) => Seen::Same,
            None if !self.gone => {
                self.gone = true;
                Seen::Gone
            }
            None => Seen::Same,
        }
    }

    /// The file watched.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rewritten_file_is_seen_once() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.toml");
        std::fs::write(&p, "a").unwrap();
        let mut w = Watcher::new(&p);
        assert_eq!(w.check(), Seen::Same);
        // A longer file differs even where the clock's resolution hides the new time.
        std::fs::write(&p, "abc").unwrap();
        assert_eq!(w.check(), Seen::Changed);
        assert_eq!(w.check(), Seen::Same);
        std::fs::remove_file(&p).unwrap();
        assert_eq!(w.check(), Seen::Gone, "a missing file is reported");
        assert_eq!(w.check(), Seen::Same, "once");
        std::fs::write(&p, "abcd").unwrap();
        assert_eq!(w.check(), Seen::Changed);
        assert_eq!(w.poll(), Seen::Same, "rate-limited right after a check");
        // Moved away and back unchanged: back is a change (the report is taken back).
        let aside = dir.path().join("aside.toml");
        std::fs::rename(&p, &aside).unwrap();
        assert_eq!(w.check(), Seen::Gone);
        std::fs::rename(&aside, &p).unwrap();
        assert_eq!(w.check(), Seen::Changed);
    }
}
