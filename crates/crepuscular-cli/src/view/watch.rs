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
    polled: Instant,
}

fn stamp(path: &Path) -> Option<(SystemTime, u64)> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.modified().ok()?, m.len()))
}

impl Watcher {
    /// Watches `path` from its current state on.
    pub fn new(path: &Path) -> Self {
        Self { path: path.to_path_buf(), seen: stamp(path), polled: Instant::now() }
    }

    /// Whether the file changed since it was last seen (at most one `stat` per [`POLL_EVERY`]).
    /// A file that disappears is not a change (editors replace files by renaming): its
    /// reappearance is.
    pub fn poll(&mut self) -> bool {
        if self.polled.elapsed() < POLL_EVERY {
            return false;
        }
        self.polled = Instant::now();
        self.check()
    }

    /// [`Watcher::poll`] without the rate limit.
    pub fn check(&mut self) -> bool {
        match stamp(&self.path) {
            Some(now) if Some(now) != self.seen => {
                self.seen = Some(now);
                true
            }
            _ => false,
        }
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
        assert!(!w.check());
        // A longer file differs even where the clock's resolution hides the new time.
        std::fs::write(&p, "abc").unwrap();
        assert!(w.check());
        assert!(!w.check());
        std::fs::remove_file(&p).unwrap();
        assert!(!w.check(), "a missing file is no change");
        std::fs::write(&p, "abcd").unwrap();
        assert!(w.check());
        assert!(!w.poll(), "rate-limited right after a check");
    }
}
