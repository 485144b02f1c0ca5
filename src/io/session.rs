//! Session files (`*.roomlayout.json`): the input, the run settings and the ordered edit
//! list (applied and undone), so a reopened session shows exactly what was left.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::limits::{MAX_EDITS, check_count};
use super::{parse_json, read_file, write_atomic};
use crate::model::Edit;
use crate::model::RunOptions;
use crate::{Error, Result};

/// The `format` value of a session file.
pub const SESSION_FORMAT: &str = "roomlayout.session";
/// The `version` written.
pub const SESSION_VERSION: u32 = 1;
/// The file name ending of session files.
pub const SESSION_SUFFIX: &str = ".roomlayout.json";

/// What a session reconstructs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SessionInput {
    /// The built-in demo room.
    Demo,
    /// A photo folder, a Structured3D room or scene, or a `pairs.npz` (absolute path).
    Path {
        /// Where it is.
        path: PathBuf,
    },
    /// Photo files picked or dropped together, one room in this order (absolute paths).
    Photos {
        /// The photos.
        paths: Vec<PathBuf>,
    },
}

/// The whole session file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionFile {
    /// Always [`SESSION_FORMAT`].
    pub format: String,
    /// Format version.
    pub version: u32,
    /// The input.
    pub input: SessionInput,
    /// The run settings.
    pub options: RunOptions,
    /// The edits in effect, in the order they were made.
    pub edits: Vec<Edit>,
    /// Edits undone and not replaced (the redo list, next first).
    #[serde(default)]
    pub undone: Vec<Edit>,
    /// The room `edits` and `undone` belong to, for a capture of several rooms (index
    /// into the run's rooms; 0, and absent, for one room).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub room: usize,
    /// The edits of the capture's other rooms, each with its room (absent for one room).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub other_rooms: Vec<RoomEdits>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The edit list of one room of a capture of several, in a session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoomEdits {
    /// The room (index into the run's rooms).
    pub room: usize,
    /// Its applied edits, in order.
    pub edits: Vec<Edit>,
    /// Its undone edits that can be redone.
    #[serde(default)]
    pub undone: Vec<Edit>,
}

impl SessionFile {
    /// A session of `input` with `options` and no edits.
    pub fn new(input: SessionInput, options: RunOptions) -> Self {
        SessionFile {
            format: SESSION_FORMAT.into(),
            version: SESSION_VERSION,
            input,
            options,
            edits: Vec::new(),
            undone: Vec::new(),
            room: 0,
            other_rooms: Vec::new(),
        }
    }
}

/// Whether `path` names a session file (by its ending).
pub fn is_session_path(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(SESSION_SUFFIX))
}

/// Reads a session file, checking its format name and version.
pub fn read_session(path: &Path) -> Result<SessionFile> {
    parse_session(path, &read_file(path)?)
}

/// Parses the bytes of a session file (the content of the file at `path`, which names it
/// in errors), as [`read_session`] does.
pub fn parse_session(path: &Path, bytes: &[u8]) -> Result<SessionFile> {
    let file: SessionFile = parse_json(path, bytes)?;
    check_count(path, "edits", file.edits.len(), MAX_EDITS)?;
    check_count(path, "undone edits", file.undone.len(), MAX_EDITS)?;
    check_count(path, "other rooms", file.other_rooms.len(), MAX_EDITS)?;
    for other in &file.other_rooms {
        check_count(path, "edits of another room", other.edits.len(), MAX_EDITS)?;
        check_count(
            path,
            "undone edits of another room",
            other.undone.len(),
            MAX_EDITS,
        )?;
    }
    if file.format != SESSION_FORMAT || file.version != SESSION_VERSION {
        return Err(Error::format(
            path,
            format!(
                "expected format `{SESSION_FORMAT}` version {SESSION_VERSION}, found `{}` version {}",
                file.format, file.version
            ),
        ));
    }
    if let SessionInput::Path { path: input } = &file.input
        && input.as_os_str().is_empty()
    {
        return Err(Error::format(path, "the input path is empty"));
    }
    if let SessionInput::Photos { paths } = &file.input {
        super::limits::check_count(path, "photos", paths.len(), super::limits::MAX_VIEWS)?;
        if paths.len() < 2 || paths.iter().any(|p| p.as_os_str().is_empty()) {
            return Err(Error::format(
                path,
                "the input lists fewer than two photos, or an empty path",
            ));
        }
    }
    Ok(file)
}

/// Writes a session file atomically (pretty JSON).
pub fn write_session(path: &Path, session: &SessionFile) -> Result<()> {
    let json = serde_json::to_vec_pretty(session).map_err(|cause| Error::Json {
        path: path.to_path_buf(),
        cause,
    })?;
    write_atomic(path, &json)
}
