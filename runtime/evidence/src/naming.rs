//! How evidence names individuals: display names of entities, and which entity and frame a
//! state individual belongs to (from the adapter's `has_state` / `at_frame` facts).

use drkl_scene::adapter::facts::{Arg, SceneFacts, SceneNames};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Naming {
    display: BTreeMap<String, String>,
    /// State → (entity, frame).
    states: BTreeMap<String, (String, String)>,
    pub current_frame: String,
}

impl Naming {
    pub fn from_facts(facts: &SceneFacts) -> Self {
        let mut entity_of = BTreeMap::new();
        let mut frame_of = BTreeMap::new();
        for f in &facts.facts {
            if let [Arg::Ind(a), Arg::Ind(b)] = &f.args[..] {
                match f.pred {
                    "has_state" => {
                        entity_of.insert(b.clone(), a.clone());
                    }
                    "at_frame" => {
                        frame_of.insert(a.clone(), b.clone());
                    }
                    _ => {}
                }
            }
        }
        let states = entity_of
            .into_iter()
            .filter_map(|(s, e)| frame_of.get(&s).map(|f| (s, (e, f.clone()))))
            .collect();
        Naming {
            display: facts.display.clone(),
            states,
            current_frame: facts.current_frame.clone(),
        }
    }

    /// From the names an adapter sink collected (`EngineFacts`), the same as
    /// [`Naming::from_facts`] gives for the facts of that scene.
    pub fn from_names(names: SceneNames) -> Self {
        Naming {
            display: names.display,
            states: names.states,
            current_frame: names.current_frame,
        }
    }

    /// The entity and frame of a state individual.
    pub fn state(&self, ind: &str) -> Option<(&str, &str)> {
        self.states.get(ind).map(|(e, f)| (e.as_str(), f.as_str()))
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
