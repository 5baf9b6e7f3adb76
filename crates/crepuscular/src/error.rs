//! Library errors: one enum, each variant with a message a user can act on.

use std::path::PathBuf;

/// Everything the library can fail with.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input file (scene or mesh) is unreadable or malformed. `location` is a line number
    /// (`"line 12"`), a field path (`"object[2].transform.scale"`) or a byte offset, whatever
    /// pins the problem down best.
    #[error("{}{}: {message}", path.display(), location.as_ref().map(|l| format!(" ({l})")).unwrap_or_default())]
    Input {
        /// The file at fault.
        path: PathBuf,
        /// Where in the file, when known.
        location: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A scene name that is neither a built-in scene nor a file.
    #[error("unknown scene `{0}`: not a built-in scene (see `crepuscular scenes`) and no such file")]
    UnknownScene(String),
    /// No wgpu adapter could be created.
    #[error(
        "no GPU adapter found ({0}).\n  crepuscular needs a Vulkan, Metal or DX12 adapter. On a machine without a GPU \
         install Mesa's software Vulkan driver (lavapipe):\n    Debian/Ubuntu: sudo apt-get install mesa-vulkan-drivers\n    Fedora: sudo dnf install mesa-vulkan-drivers"
    )]
    NoAdapter(String),
    /// The adapter lacks something we need, or the device could not be created.
    #[error("GPU device: {0}")]
    Device(String),
    /// A render option out of its range (a scatter scale that is not 1, 2 or 4, a reused
    /// frame number of 0, a march step out of range, …).
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// The image does not fit the adapter's limits (found before any GPU object is made).
    #[error("{0}")]
    ImageTooBig(String),
    /// The world does not fit the adapter's limits or a memory budget (what was asked, what
    /// fits, and what to change); nothing was added.
    #[error("{0}")]
    OverBudget(String),
    /// A wgpu validation or out-of-memory error caught by an error scope.
    #[error("GPU error in {scope}: {message}")]
    Gpu {
        /// The pass or operation that failed.
        scope: String,
        /// wgpu's message.
        message: String,
    },
    /// Writing an output failed.
    ///
    /// The I/O error is part of the message and deliberately not a [`std::error::Error::source`]
    /// (the field is not named `source`): a report that prints the chain, like anyhow's `{:#}`,
    /// would otherwise print it twice ("writing x: Permission denied: Permission denied").
    /// No variant has a source; each message is complete.
    #[error("writing {}: {error}", path.display())]
    Output {
        /// The file being written.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
}

impl Error {
    /// Shorthand for an [`Error::Input`].
    pub fn input(path: impl Into<PathBuf>, location: Option<String>, message: impl Into<String>) -> Self {
        Error::Input { path: path.into(), location, message: message.into() }
    }
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cause_is_printed_once_through_the_chain() {
        let os = std::io::Error::from(std::io::ErrorKind::PermissionDenied);
        let os_text = os.to_string();
        let errors = [
            Error::Output { path: "out/frame.png".into(), error: os },
            Error::input("m.obj", None, format!("cannot read the mesh file: {os_text}")),
        ];
        for e in errors {
            // anyhow's `{:#}` prints the message and then every `source()`: the OS error must
            // appear exactly once (it appeared twice while `Output` had a `source` field).
            let chain = format!("{:#}", anyhow::Error::new(e));
            assert_eq!(chain.matches(&os_text).count(), 1, "{chain}");
        }
    }
}
