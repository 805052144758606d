//! How evidence names individuals: display names of entities, and which entity and frame a
//! state individual belongs to, as the adapter recorded them when it asserted `has_state` /
//! `at_frame`.

use drkl_scene::adapter::facts::{SceneFacts, SceneNames};
use rustc_hash::FxHashMap;
use std::sync::Arc;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Naming {
    display: FxHashMap<String, String>,
    /// State → (entity, frame), the adapter's shared names.
    states: FxHashMap<Arc<str>, (Arc<str>, Arc<str>)>,
    pub current_frame: String,
}

impl Naming {
    /// The names of a scene's facts.
    pub fn from_facts(facts: &SceneFacts) -> Self {
        Self::from_names(facts.names.clone())
    }

    /// From the names an adapter sink collected (`SceneFacts::names`, `EngineFacts::finish`).
    pub fn from_names(names: SceneNames) -> Self {
        Naming {
            display: names.display,
            states: names.states,
            current_frame: names.current_frame,
        }
    }

    /// The entity and frame of a state individual.
    pub fn state(&self, ind: &str) -> Option<(&str, &str)> {
        self.states.get(ind).map(|(e, f)| (&**e, &**f))
    }

    /// Every state with its entity and frame, as shared names, for output that repeats them
    /// (an event per state and event class); in no particular order.
    pub fn states(&self) -> impl Iterator<Item = (&Arc<str>, &Arc<str>, &Arc<str>)> {
        self.states.iter().map(|(s, (e, f))| (s, e, f))
    }

    /// The display name of an individual: the adapter's (`car 7`), else its name with spaces
    /// (`occ_1` → `occ 1`).
    pub fn display(&self, ind: &str) -> String {
        if let Some(d) = self.display.get(ind) {
            return d.clone();
        }
        if let Some((e, _)) = self.state(ind) {
            return self.display(e);
        }
        let name = ind.replace('_', " ");
        match name.split_once(' ') {
            Some(("occ", n)) => format!("occluded region {n}"),
            Some(("conflict", n)) => format!("path conflict {n}"),
            Some(("cw", n)) => format!("crosswalk {n}"),
            Some(("lane", n)) => format!("lane {n}"),
            _ => name,
        }
    }
}
