//! Sessions, the autosave and the export, as work the writer thread runs.

use super::*;

impl AppState {
    /// The session as it stands.
    pub fn session(&self) -> Option<SessionFile> {
        let loaded = self.loaded.as_ref()?;
        let mut s = SessionFile::new(loaded.input.clone(), self.options.clone());
        s.edits = self.history.applied().to_vec();
        s.undone = self.history.undone().to_vec();
        s.room = self.active_room;
        s.other_rooms = self
            .parked
            .iter()
            .map(|(room, history)| RoomEdits {
                room: *room,
                edits: history.applied().to_vec(),
                undone: history.undone().to_vec(),
            })
            .collect();
        Some(s)
    }

    /// Saves the session to `path`.
    pub fn save_session(&self, path: &Path) -> Result<(), String> {
        let session = self.session().ok_or("nothing to save: no input is open")?;
        write_session(path, &session).map_err(|e| e.to_string())
    }

    /// Saves the session to its own path (after every edit).
    pub fn autosave(&self) -> Result<(), String> {
        self.save_session(&self.session_path)
    }

    /// Every room's views and layout as edited, in the run's order, for a capture of
    /// several rooms (empty for one): the active room's as shown, the others' with their
    /// kept edit lists replayed.
    pub(super) fn room_layouts(&self) -> Result<Vec<(Vec<usize>, Layout)>, String> {
        let (Some(base), Some(result)) = (&self.base_output, &self.result) else {
            return Ok(Vec::new());
        };
        if base.room_count() < 2 {
            return Ok(Vec::new());
        }
        (0..base.room_count())
            .map(|r| {
                if r == self.active_room {
                    return Ok((result.output.room_views.clone(), result.layout.clone()));
                }
                let output = base.with_first_room(r).map_err(|e| e.to_string())?;
                let layout = match self.parked.get(&r) {
                    Some(h) if !h.applied().is_empty() => {
                        edited_run(&output, h.applied(), &mut None)
                            .map_err(|e| format!("room {}: {e}", r + 1))?
                            .1
                    }
                    _ => output.layout.clone(),
                };
                Ok((output.room_views.clone(), layout))
            })
            .collect()
    }

    /// Exports the corrected layout into `export_dir`: `layout.json`, `layout.obj`,
    /// `layout.glb`, `cloud.ply`, `floorplan.svg`, `floorplan.dxf`, `colmap/` and
    /// `transforms.json`, all or none.
    pub fn export(&self) -> Result<PathBuf, String> {
        self.export_work()?()
    }

    /// The export as work that owns its data, to run on another thread: it writes what the
    /// layout is now, whatever is edited meanwhile.
    pub fn export_work(
        &self,
    ) -> Result<impl FnOnce() -> Result<PathBuf, String> + Send + 'static, String> {
        let result = self
            .result
            .as_ref()
            .ok_or("nothing to export: run the pipeline first")?;
        let loaded = self
            .loaded
            .as_ref()
            .ok_or("nothing to export: no input is open")?;
        let (dir, layout, room, output, edits) = (
            self.export_dir.clone(),
            result.layout.clone(),
            loaded.room.clone(),
            result.output.clone(),
            self.history.applied().to_vec(),
        );
        let rooms = self.room_layouts().map_err(|e| format!("export: {e}"))?;
        let shown = self.active_room;
        Ok(move || {
            let listed: Vec<(&[usize], &Layout)> =
                rooms.iter().map(|(v, l)| (v.as_slice(), l)).collect();
            let rooms = (!listed.is_empty()).then_some((listed.as_slice(), shown));
            crate::io::export::write_layout(&dir, &layout, &room, &output.scene, &edits, rooms)
                .map_err(|e| format!("export: {e}"))?;
            Ok(dir)
        })
    }
}
