//! Everything that can go wrong with a records file, each message naming the file or the trainee.

use std::path::{Path, PathBuf};

use rusqlite::ErrorCode;

use super::SCHEMA_VERSION;

/// Everything that can go wrong with a records file; each message names the file or the trainee.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordsError {
    /// The file is not there (readers never create one).
    #[error(
        "no records file at {}: no run has been stored there yet; record a run in the app, or give --records FILE",
        path.display()
    )]
    Missing {
        /// The file asked for.
        path: PathBuf,
    },
    /// The file is not an SQLite database, or it is damaged.
    #[error("{} is not a records database or it is damaged ({msg}); give another --records FILE, or move this one away", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// SQLite's words.
        msg: String,
    },
    /// The file was written by a newer program.
    #[error("{} has records schema version {found}, newer than this program's {SCHEMA_VERSION}; update hydroplan", path.display())]
    NewerSchema {
        /// The file.
        path: PathBuf,
        /// Its `user_version`.
        found: i64,
    },
    /// No trainee of that name.
    #[error("no trainee named '{name}' in {}; its trainees are: {}", path.display(), if known.is_empty() { "none yet".to_string() } else { known.join(", ") })]
    UnknownTrainee {
        /// The name asked for.
        name: String,
        /// The file.
        path: PathBuf,
        /// The trainees it has.
        known: Vec<String>,
    },
    /// A trainee needs a name.
    #[error("a trainee's name cannot be empty; give one")]
    EmptyName,
    /// No session of that id.
    #[error("no session {id} in {}; start one first", path.display())]
    UnknownSession {
        /// The session id asked for.
        id: i64,
        /// The file.
        path: PathBuf,
    },
    /// A run's start time is not an RFC 3339 time.
    #[error("the run's start time '{value}' is not an RFC 3339 time such as 2026-03-01T09:30:00Z")]
    BadTime {
        /// The text given.
        value: String,
    },
    /// A number of a run to store is NaN or infinite (it would be stored as null).
    #[error("the run's {what} is not a finite number; score the run again")]
    NotFinite {
        /// Which number.
        what: &'static str,
    },
    /// A stored run's knots or score card does not parse.
    #[error("{}: run {run} has an unreadable {what}: {msg}", path.display())]
    BadRow {
        /// The file.
        path: PathBuf,
        /// The run's id.
        run: i64,
        /// `knots` or `score card`.
        what: &'static str,
        /// The parser's words.
        msg: String,
    },
    /// The records' folder cannot be made.
    #[error("cannot make the records folder {}: {source}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Any other failure of SQLite or of the file system.
    #[error("records {}: {source}", path.display())]
    Sqlite {
        /// The file.
        path: PathBuf,
        /// SQLite's error.
        source: rusqlite::Error,
    },
}

/// Result of the records functions.
pub type Result<T> = std::result::Result<T, RecordsError>;

/// An SQLite error on `path`: a file that is not a database, or a damaged one, is
/// [`RecordsError::Corrupt`].
pub(super) fn error(path: &Path, e: rusqlite::Error) -> RecordsError {
    if let rusqlite::Error::SqliteFailure(f, msg) = &e
        && matches!(f.code, ErrorCode::NotADatabase | ErrorCode::DatabaseCorrupt)
    {
        return RecordsError::Corrupt {
            path: path.to_path_buf(),
            msg: msg.clone().unwrap_or_else(|| f.to_string()),
        };
    }
    RecordsError::Sqlite {
        path: path.to_path_buf(),
        source: e,
    }
}
