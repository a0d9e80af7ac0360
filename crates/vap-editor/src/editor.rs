//! The editor: the document, its fit and its history, changed only by [`Editor::apply`].
//!
//! A command is applied to a copy of the document, the copy is fitted, and only when both
//! succeed does it become the document: a command the document or the core refuses leaves the
//! editor exactly as it was and returns the error. Commands are intents (`DragPoint { index,
//! to }`); what they start from — the points when a drag began, the fitted points — the editor
//! keeps itself.

use crate::derived::Derived;
use crate::document::{Command, Document, DragBase};

/// Most undo steps kept.
pub const MAX_UNDO: usize = 500;

/// Why a command was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EditorError {
    /// The command does not fit the document (an order beyond the samples, a point of the
    /// wrong dimension, a negative δ …).
    #[error("{0}")]
    Invalid(String),
    /// The core could not encode the document the command would make.
    #[error("{0}")]
    Fit(String),
    /// A drag with nothing fitted to drag.
    #[error("there is no encoding to drag a point of")]
    NothingToDrag,
}

/// The document, its fit and its undo history.
#[derive(Debug)]
pub struct Editor {
    doc: Document,
    derived: Option<Derived>,
    undo: Vec<Document>,
    redo: Vec<Document>,
    /// The last undoable command, for joining a gesture's commands into one step.
    last_command: Option<Command>,
    /// A gesture (drag, slider) is going on: commands that coalesce join its undo step.
    gesture_open: bool,
    /// What the current drag started from, and which point it drags.
    drag: Option<(usize, DragBase)>,
}

impl Editor {
    /// An editor on `doc`, fitted; if the core cannot fit it, the error and no fit (the views
    /// show the samples and the message).
    pub fn new(doc: Document) -> (Self, Option<EditorError>) {
        let mut editor = Self {
            doc,
            derived: None,
            undo: Vec::new(),
            redo: Vec::new(),
            last_command: None,
            gesture_open: false,
            drag: None,
        };
        let error = editor.refit().err();
        (editor, error)
    }

    /// An editor on `doc` whose undo history is `undo` (oldest first), as autosave restores it.
    pub fn with_history(doc: Document, undo: Vec<Document>) -> (Self, Option<EditorError>) {
        let (mut editor, error) = Self::new(doc);
        editor.undo = undo;
        if editor.undo.len() > MAX_UNDO {
            let extra = editor.undo.len() - MAX_UNDO;
            editor.undo.drain(..extra);
        }
        (editor, error)
    }

    /// The undo steps, oldest first.
    pub fn undo_steps(&self) -> &[Document] {
        &self.undo
    }

    /// The document.
    pub fn doc(&self) -> &Document {
        &self.doc
    }

    /// The fit of the document (none only when the core could not fit it).
    pub fn derived(&self) -> &Option<Derived> {
        &self.derived
    }

    /// Applies `command`. With `continuing`, a command that coalesces with the previous one
    /// (the same slider, the same point dragged) joins its undo step and, for a drag, starts
    /// from the same points.
    pub fn apply(&mut self, command: Command, continuing: bool) -> Result<(), EditorError> {
        let joins = continuing
            && self.gesture_open
            && self
                .last_command
                .as_ref()
                .is_some_and(|prev| command.coalesces_with(prev));
        let drag = match &command {
            Command::DragPoint { index, .. } => Some((*index, self.drag_base(*index, joins)?)),
            _ => None,
        };
        let mut next = self.doc.clone();
        next.apply_drag(command.clone(), drag.as_ref().map(|(_, base)| base))
            .map_err(EditorError::Invalid)?;
        // Fit first: a document the core cannot encode is refused as a whole (the cache is
        // left as it was).
        let found = Derived::update(&mut self.derived, &next).map_err(EditorError::Fit)?;
        if let (Some(delta), true) = (found, next.delta_auto) {
            next.delta = delta;
        }
        if drag.is_some() {
            self.drag = drag;
        }
        if next == self.doc {
            return Ok(());
        }
        let before = std::mem::replace(&mut self.doc, next);
        if !joins {
            self.undo.push(before);
            if self.undo.len() > MAX_UNDO {
                self.undo.remove(0);
            }
        }
        self.redo.clear();
        self.last_command = Some(command);
        self.gesture_open = true;
        Ok(())
    }

    /// The points a drag of point `index` starts from: the current gesture's when it goes on,
    /// else the points shown now.
    fn drag_base(&self, index: usize, joins: bool) -> Result<DragBase, EditorError> {
        if joins
            && let Some((i, base)) = &self.drag
            && *i == index
        {
            return Ok(base.clone());
        }
        let d = self.derived.as_ref().ok_or(EditorError::NothingToDrag)?;
        Ok(DragBase {
            base: d.points_rows(),
            fitted: d.fitted_rows(),
        })
    }

    /// Ends the current gesture: the next command starts a new undo step.
    pub fn end_gesture(&mut self) {
        self.gesture_open = false;
        self.drag = None;
    }

    /// Undoes the last step; false when there is none.
    pub fn undo(&mut self) -> Result<bool, EditorError> {
        let Some(prev) = self.undo.pop() else {
            return Ok(false);
        };
        self.redo.push(std::mem::replace(&mut self.doc, prev));
        self.after_history_move()?;
        Ok(true)
    }

    /// Redoes the last undone step; false when there is none.
    pub fn redo(&mut self) -> Result<bool, EditorError> {
        let Some(next) = self.redo.pop() else {
            return Ok(false);
        };
        self.undo.push(std::mem::replace(&mut self.doc, next));
        self.after_history_move()?;
        Ok(true)
    }

    /// How many steps can be undone / redone.
    pub fn history_len(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
    }

    fn after_history_move(&mut self) -> Result<(), EditorError> {
        self.end_gesture();
        self.last_command = None;
        self.refit()
    }

    /// Fits the document (after undo, redo or a restore), recording an automatic δ.
    fn refit(&mut self) -> Result<(), EditorError> {
        let found = Derived::update(&mut self.derived, &self.doc).map_err(EditorError::Fit)?;
        if let (Some(delta), true) = (found, self.doc.delta_auto) {
            self.doc.delta = delta;
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::float_cmp)] // tests: exact copies are the point
mod tests {
    use super::*;
    use crate::document::Family;
    use proptest::prelude::*;
    use vap_core::near::Fit;

    fn editor() -> Editor {
        let (e, error) = Editor::new(Document::new(crate::gallery::demo("passage").unwrap()));
        assert_eq!(error, None);
        e
    }

    fn points(e: &Editor) -> Vec<Vec<f64>> {
        e.derived().as_ref().unwrap().points_rows()
    }

    #[test]
    fn a_drag_is_one_undo_step_from_where_it_began() {
        let mut e = editor();
        let start = points(&e);
        let n = e.doc().order;
        // Three frames of a sink drag, then a VAP drag.
        for (k, dx) in [1.0, 2.0, 3.0].into_iter().enumerate() {
            let mut to = start[n].clone();
            to[0] += dx;
            e.apply(Command::DragPoint { index: n, to }, k > 0).unwrap();
        }
        assert_eq!(e.history_len(), (1, 0), "one step for the whole drag");
        let cloned = points(&e);
        assert!((cloned[n][0] - start[n][0] - 3.0).abs() < 1e-9);
        assert_eq!(cloned[0], start[0], "the source stays");
        // The clone is of the points the drag began from: the same as one jump by 3.
        let mut once = editor();
        let mut to = start[n].clone();
        to[0] += 3.0;
        once.apply(Command::DragPoint { index: n, to }, false)
            .unwrap();
        assert_eq!(points(&once), cloned);
        e.end_gesture();
        let mut to = cloned[2].clone();
        to[1] -= 4.0;
        e.apply(
            Command::DragPoint {
                index: 2,
                to: to.clone(),
            },
            false,
        )
        .unwrap();
        let moved = points(&e);
        assert_eq!(moved[2], to);
        assert!((0..=n).filter(|&i| i != 2).all(|i| moved[i] == cloned[i]));
        assert_eq!(e.history_len(), (2, 0));
        assert!(e.undo().unwrap() && e.undo().unwrap());
        assert_eq!(points(&e), start);
        assert!(e.doc().points.is_none() && e.doc().clone.is_none());
        assert!(!e.undo().unwrap(), "nothing more to undo");
        assert!(e.redo().unwrap());
        assert_eq!(points(&e), cloned);
    }

    #[test]
    fn a_refused_command_leaves_the_editor_as_it_was() {
        let mut e = editor();
        let mut to = points(&e)[3].clone();
        to[0] += 1.0;
        e.apply(Command::DragPoint { index: 3, to }, false).unwrap();
        let (doc, shown, history) = (e.doc().clone(), points(&e), e.history_len());
        let n = doc.order;
        for bad in [
            Command::SetOrder(0),
            Command::SetDelta(-1.0),
            Command::SetReach(f64::NAN),
            Command::SetViewDims([0, 7]),
            Command::DragPoint {
                index: n + 1,
                to: vec![0.0, 0.0],
            },
            Command::DragPoint {
                index: 2,
                to: vec![f64::INFINITY, 0.0],
            },
            Command::DragPoint {
                index: 2,
                to: vec![0.0],
            },
        ] {
            let err = e.apply(bad.clone(), true).unwrap_err();
            assert!(matches!(err, EditorError::Invalid(_)), "{bad:?}: {err:?}");
            assert_eq!(e.doc(), &doc, "{bad:?}");
            assert_eq!(points(&e), shown, "{bad:?}");
            assert_eq!(e.history_len(), history, "{bad:?}");
        }
    }

    #[test]
    fn the_automatic_delta_is_recorded_by_the_editor() {
        let mut e = editor();
        e.apply(Command::SetDelta(3.0), false).unwrap();
        assert!(!e.doc().delta_auto);
        e.apply(Command::SetDeltaAuto, false).unwrap();
        let d = e.derived().as_ref().unwrap();
        assert_eq!(Some(e.doc().delta), d.auto_delta);
        assert_eq!(d.basis.kind().delta(), Some(e.doc().delta));
    }

    fn command() -> impl Strategy<Value = Command> {
        prop_oneof![
            (0usize..40).prop_map(Command::SetOrder),
            (-1.0..1e4f64).prop_map(Command::SetDelta),
            Just(Command::SetDeltaAuto),
            prop_oneof![Just(Family::NBernstein), Just(Family::Bernstein)]
                .prop_map(Command::SetFamily),
            prop_oneof![Just(Fit::Near), Just(Fit::Free)].prop_map(Command::SetFit),
            (-0.1..0.6f64).prop_map(Command::SetReach),
            (0usize..14, -50.0..200.0f64, -50.0..60.0f64).prop_map(|(index, x, y)| {
                Command::DragPoint {
                    index,
                    to: vec![x, y],
                }
            }),
            Just(Command::ResetEdits),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

        /// Whatever the commands, each either applies or changes nothing, and the fit always
        /// matches the document.
        #[test]
        fn every_command_applies_whole_or_not_at_all(
            commands in proptest::collection::vec((command(), any::<bool>()), 1..12)
        ) {
            let mut e = editor();
            for (c, continuing) in commands {
                let before = (e.doc().clone(), points(&e), e.history_len());
                match e.apply(c.clone(), continuing) {
                    Ok(()) => {}
                    Err(err) => {
                        prop_assert_eq!(e.doc(), &before.0, "{:?}: {}", c, err);
                        prop_assert_eq!(points(&e), before.1.clone());
                        prop_assert_eq!(e.history_len(), before.2);
                    }
                }
                let d = e.derived().as_ref().unwrap();
                prop_assert_eq!(d.points.ncols(), e.doc().order + 1);
                if let Some(p) = &e.doc().points {
                    prop_assert_eq!(&d.points_rows(), p);
                }
            }
        }
    }
}
