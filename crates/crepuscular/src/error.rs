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
    /// A wgpu validation or out-of-memory error caught by an error scope.
    #[error("GPU error in {scope}: {message}")]
    Gpu {
        /// The pass or operation that failed.
        scope: String,
        /// wgpu's message.
        message: String,
    },
    /// Writing an output failed.
    #[error("writing {}: {source}", path.display())]
    Output {
        /// The file being written.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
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
