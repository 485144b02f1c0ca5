//! Edits and the selection: every edit applied through the history and re-derived from
//! the base run ([`crate::pipeline::edited_run`]), with what it did said in the status bar.

use super::*;

impl AppState {
    /// Re-derives clusters and layout from the base run and the history's applied edits.
    pub(super) fn rebuild(&mut self) -> Result<(), String> {
        let Some(result) = &mut self.result else {
            return Err("nothing to edit: run the pipeline first".into());
        };
        let mut kind_edited = result.kind_edited.clone();
        let (clusters, layout) =
            edited_run(&result.output, self.history.applied(), &mut kind_edited)
                .map_err(|e| e.to_string())?;
        result.clusters = clusters;
        result.layout = layout;
        result.kind_edited = kind_edited;
        // Selected clusters that no longer exist are dropped.
        let ids: BTreeSet<usize> = result.clusters.segments.iter().map(|s| s.cluster).collect();
        self.selection.clusters.retain(|c| ids.contains(c));
        if let Some(s) = self.selection.segment
            && !result.clusters.segments.iter().any(|x| x.region == s)
        {
            self.selection.segment = None;
        }
        if let Some(w) = self.selection.wall
            && !layout_walls(&result.layout).iter().any(|(r, _)| *r == w)
        {
            self.selection.wall = None;
        }
        if let Some(id) = self.selection.opening
            && !result.layout.openings.iter().any(|o| o.opening.id == id)
        {
            self.selection.opening = None;
        }
        self.bump_data();
        Ok(())
    }

    /// The layout `edit` would give after the applied edits, without recording it (the
    /// bird's-eye's preview while a handle is dragged); the error says why it would be
    /// refused.
    pub fn preview(&self, edit: &Edit) -> Result<Layout, String> {
        let result = self
            .result
            .as_ref()
            .ok_or("nothing to edit: run the pipeline first")?;
        let mut edits = self.history.applied().to_vec();
        edits.push(edit.clone());
        let mut kind_edited = result.kind_edited.clone();
        edited_run(&result.output, &edits, &mut kind_edited)
            .map(|(_, layout)| layout)
            .map_err(|e| e.to_string())
    }

    /// The id the next wall drawn by hand gets: one past every drawn id in the history.
    pub fn next_drawn_id(&self) -> usize {
        self.history
            .applied()
            .iter()
            .filter_map(|e| match e {
                Edit::AddWall { id, .. } => Some(id + 1),
                _ => None,
            })
            .max()
            .unwrap_or(0)
    }

    /// Selects a wall of the layout (and, for a detected one, its cluster and a segment
    /// of it); `None` clears the selection.
    pub fn select_wall(&mut self, wall: Option<WallRef>) {
        self.selection = Selection::default();
        if let Some(WallRef::Region(region)) = wall {
            self.select_segment(region, false);
        }
        self.selection.wall = wall;
        self.style_generation += 1;
    }

    /// The id the next opening drawn by hand gets: one past every opening id in the
    /// history.
    pub fn next_opening_id(&self) -> usize {
        crate::edit::opening_draw::next_opening_id(self.history.applied())
    }

    /// Selects an opening of the layout by its id (`None` clears the selection).
    pub fn select_opening(&mut self, id: Option<usize>) {
        self.selection = Selection::default();
        self.selection.opening = id;
        self.style_generation += 1;
    }

    /// The selected opening as the layout places it.
    pub fn selected_opening(&self) -> Result<crate::model::Opening, String> {
        let id = self
            .selection
            .opening
            .ok_or("select an opening first (openings tool O, click it)")?;
        self.result
            .as_ref()
            .and_then(|r| r.layout.openings.iter().find(|o| o.opening.id == id))
            .map(|o| o.opening)
            .ok_or_else(|| format!("opening {id} is not in the layout"))
    }

    /// F: flips the selected door's swing to the next of its four.
    pub fn flip_selected_swing(&mut self) -> Result<(), String> {
        let opening = self.selected_opening()?;
        if opening.swing.is_none() {
            return Err(format!(
                "{} has no swing to flip: only a door has (K changes its kind)",
                opening.describe()
            ));
        }
        self.edit(Edit::FlipSwing { id: opening.id })
    }

    /// K: makes the selected opening the next kind (door, window, plain opening), its
    /// heights kept.
    pub fn next_kind_of_selected_opening(&mut self) -> Result<(), String> {
        use crate::model::OpeningKind;
        let opening = self.selected_opening()?;
        let i = OpeningKind::ALL
            .iter()
            .position(|k| *k == opening.kind)
            .unwrap_or(0);
        let kind = OpeningKind::ALL[(i + 1) % OpeningKind::ALL.len()];
        self.edit(Edit::SetOpeningKind {
            id: opening.id,
            kind,
        })
    }

    /// Delete: removes the selected opening, else the selected wall of the layout, or
    /// else marks the selected segment as not a wall.
    pub fn delete_selected(&mut self) -> Result<(), String> {
        if let Some(id) = self.selection.opening {
            self.edit(Edit::DeleteOpening { id })?;
            self.selection.opening = None;
            return Ok(());
        }
        match self.selection.wall {
            Some(wall) => {
                self.edit(Edit::DeleteWall { wall })?;
                self.selection = Selection::default();
                self.style_generation += 1;
                Ok(())
            }
            None => self.not_wall_selected(),
        }
    }

    /// The kind of a view region as the layout takes it: the last kind edit of it, else
    /// f1's class.
    pub fn region_kind(&self, region: RegionRef) -> Option<RegionKind> {
        let edited = self.history.applied().iter().rev().find_map(|e| match e {
            Edit::SetKind { region: r, kind } if *r == region => Some(*kind),
            _ => None,
        });
        if edited.is_some() {
            return edited;
        }
        let detections = self
            .result
            .as_ref()
            .map(|r| &r.output.detections)
            .or(self.partial.detections.as_deref())?;
        let kind = detections
            .get(region.view)?
            .regions
            .iter()
            .find(|r| r.id == region.region)?
            .kind;
        Some(match kind {
            PlaneKind::Wall => RegionKind::Wall,
            PlaneKind::Floor => RegionKind::Floor,
            PlaneKind::Ceiling => RegionKind::Ceiling,
        })
    }

    /// Applies a new edit (and re-assembles at once); on failure nothing changes. A kind
    /// edit that gives a region the kind it has already is refused (no edit without effect).
    pub fn edit(&mut self, edit: Edit) -> Result<(), String> {
        if let Edit::SetKind { region, kind } = edit
            && self.region_kind(region) == Some(kind)
        {
            return Err(format!(
                "view {} region {} is {} already",
                region.view,
                region.region,
                kind.name()
            ));
        }
        let mut description = edit.describe();
        let opening_id = match &edit {
            Edit::AddOpening { opening } => Some(opening.id),
            Edit::MoveOpening { id, .. }
            | Edit::SetOpeningHeights { id, .. }
            | Edit::SetOpeningKind { id, .. }
            | Edit::FlipSwing { id } => Some(*id),
            _ => None,
        };
        let added = matches!(edit, Edit::AddOpening { .. });
        let before = self.history.clone();
        let layout_before = self.result.as_ref().map(|r| r.layout.clone());
        self.history.push(edit);
        if let Err(e) = self.rebuild() {
            self.history = before;
            return Err(e);
        }
        if let Some(id) = opening_id {
            if let Some(size) = self.opening_size(id) {
                description = format!("{description} ({size})");
            }
            if added {
                self.select_opening(Some(id));
            }
        }
        self.report_with_consequences(description, layout_before);
        Ok(())
    }

    /// Opening `id`'s width and height as the layout has it, in metres once the scale is
    /// known (`0.90 m wide, 2.05 m high`), else in run units.
    pub fn opening_size(&self, id: usize) -> Option<String> {
        let layout = &self.result.as_ref()?.layout;
        let opening = layout.openings.iter().find(|o| o.opening.id == id)?.opening;
        let length = |v: f64| match layout.metres_per_unit {
            Some(m) => format!("{:.2} m", v * m),
            None => format!("{v:.2} u"),
        };
        Some(format!(
            "{} wide, {} high",
            length(opening.width()),
            length(opening.height())
        ))
    }

    /// Reports `what` followed by what it did to the layout since `before`
    /// ([`crate::model::describe_change`]: walls removed or added, gaps, area), as a
    /// warning when it lost something, so that no edit changes the room silently.
    pub(super) fn report_with_consequences(&mut self, what: String, before: Option<Layout>) {
        let change = match (before, &self.result) {
            (Some(before), Some(result)) => crate::model::describe_change(&before, &result.layout),
            _ => Default::default(),
        };
        if change.said.is_empty() {
            self.report_status(what);
        } else if change.warns {
            self.report_warning(format!("{what}: {}", change.said.join("; ")));
        } else {
            self.report_status(format!("{what}: {}", change.said.join("; ")));
        }
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) -> Result<(), String> {
        let Some(edit) = self.history.undo().map(Edit::describe) else {
            return Err("nothing to undo".into());
        };
        let layout_before = self.result.as_ref().map(|r| r.layout.clone());
        self.rebuild()?;
        self.report_with_consequences(format!("undid: {edit}"), layout_before);
        Ok(())
    }

    /// Redoes the next undone edit.
    pub fn redo(&mut self) -> Result<(), String> {
        let Some(edit) = self.history.redo().map(Edit::describe) else {
            return Err("nothing to redo".into());
        };
        let layout_before = self.result.as_ref().map(|r| r.layout.clone());
        self.rebuild()?;
        self.report_with_consequences(format!("redid: {edit}"), layout_before);
        Ok(())
    }

    /// A segment of each selected cluster.
    pub(super) fn representatives(&self) -> Vec<RegionRef> {
        let Some(result) = &self.result else {
            return Vec::new();
        };
        self.selection
            .clusters
            .iter()
            .filter_map(|c| result.clusters.segments.iter().find(|s| s.cluster == *c))
            .map(|s| s.region)
            .collect()
    }

    /// Merges the selected clusters.
    pub fn merge_selected(&mut self) -> Result<(), String> {
        let regions = self.representatives();
        if regions.len() < 2 {
            return Err("select at least two wall clusters to merge (Ctrl+click)".into());
        }
        self.edit(Edit::Merge { regions })?;
        if let Some(result) = &self.result {
            let merged: BTreeSet<usize> = self
                .selection
                .clusters
                .iter()
                .filter(|c| result.clusters.segments.iter().any(|s| s.cluster == **c))
                .copied()
                .collect();
            self.selection.clusters = merged;
        }
        Ok(())
    }

    pub(super) fn selected_segment(&self, what: &str) -> Result<RegionRef, String> {
        self.selection
            .segment
            .ok_or_else(|| format!("select a wall segment to {what} (click it)"))
    }

    /// Splits the selected segment out into a cluster of its own.
    pub fn split_selected(&mut self) -> Result<(), String> {
        let region = self.selected_segment("split out")?;
        self.edit(Edit::Split { region })?;
        self.select_segment(region, false);
        Ok(())
    }

    /// Moves the selected segment into cluster `to`.
    pub fn move_selected_to(&mut self, to: usize) -> Result<(), String> {
        let region = self.selected_segment("move")?;
        let target = self
            .result
            .as_ref()
            .and_then(|r| r.clusters.segments.iter().find(|s| s.cluster == to))
            .map(|s| s.region)
            .ok_or_else(|| format!("there is no wall cluster {to}"))?;
        self.edit(Edit::Move { region, to: target })?;
        self.select_segment(region, false);
        Ok(())
    }

    /// Marks the selected segment's region as not a wall.
    pub fn not_wall_selected(&mut self) -> Result<(), String> {
        let region = self.selected_segment("mark as not a wall")?;
        self.edit(Edit::NotWall { region })?;
        self.selection.segment = None;
        Ok(())
    }

    /// Selects a segment and its cluster; with `toggle`, adds or removes the cluster
    /// from the selection instead of replacing it.
    pub fn select_segment(&mut self, region: RegionRef, toggle: bool) {
        let cluster = self.result.as_ref().and_then(|r| {
            r.clusters
                .segments
                .iter()
                .find(|s| s.region == region)
                .map(|s| s.cluster)
        });
        self.select_cluster(cluster, toggle);
        self.selection.segment = cluster.map(|_| region);
    }

    /// Selects a cluster (`None` clears the selection unless toggling).
    pub fn select_cluster(&mut self, cluster: Option<usize>, toggle: bool) {
        match (cluster, toggle) {
            (Some(c), true) => {
                if !self.selection.clusters.remove(&c) {
                    self.selection.clusters.insert(c);
                }
            }
            (Some(c), false) => {
                self.selection.clusters = BTreeSet::from([c]);
            }
            (None, true) => {}
            (None, false) => self.selection = Selection::default(),
        }
        self.style_generation += 1;
    }

    /// Replaces the selection with the clusters of these segments.
    pub fn select_segments(&mut self, regions: &[RegionRef], add: bool) {
        let Some(result) = &self.result else { return };
        let clusters: BTreeSet<usize> = result
            .clusters
            .segments
            .iter()
            .filter(|s| regions.contains(&s.region))
            .map(|s| s.cluster)
            .collect();
        if add {
            self.selection.clusters.extend(clusters);
        } else {
            self.selection.clusters = clusters;
        }
        self.selection.segment = regions.first().copied();
        self.style_generation += 1;
    }
}
