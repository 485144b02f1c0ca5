//! The undo/redo history: the ordered list of edits and a cursor. The edited layout is
//! always the base run with the first `cursor` edits replayed, so undo and redo are exact
//! and unlimited, and a session file only needs the list.

use crate::model::Edit;

/// The ordered edit list with an undo cursor: `edits[..cursor]` are applied, the rest
/// can be redone until a new edit replaces them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    edits: Vec<Edit>,
    cursor: usize,
}

impl History {
    /// A history holding `applied` followed by `undone` (redo-able) edits.
    pub fn new(applied: Vec<Edit>, undone: Vec<Edit>) -> Self {
        let cursor = applied.len();
        let mut edits = applied;
        edits.extend(undone);
        History { edits, cursor }
    }

    /// The edits in effect, in order.
    pub fn applied(&self) -> &[Edit] {
        &self.edits[..self.cursor]
    }

    /// The edits undone and not yet replaced (next to redo first).
    pub fn undone(&self) -> &[Edit] {
        &self.edits[self.cursor..]
    }

    /// Records a new edit after the applied ones; the undone ones are dropped.
    pub fn push(&mut self, edit: Edit) {
        self.edits.truncate(self.cursor);
        self.edits.push(edit);
        self.cursor += 1;
    }

    /// Undoes the last applied edit; returns it, or `None` when there is none.
    pub fn undo(&mut self) -> Option<&Edit> {
        if self.cursor == 0 {
            return None;
        }
        self.cursor -= 1;
        self.edits.get(self.cursor)
    }

    /// Redoes the next undone edit; returns it, or `None` when there is none.
    pub fn redo(&mut self) -> Option<&Edit> {
        if self.cursor == self.edits.len() {
            return None;
        }
        self.cursor += 1;
        self.edits.get(self.cursor - 1)
    }

    /// Whether anything can be undone.
    pub fn can_undo(&self) -> bool {
        self.cursor > 0
    }

    /// Whether anything can be redone.
    pub fn can_redo(&self) -> bool {
        self.cursor < self.edits.len()
    }
}
