//! The skill features of the set's demonstrations (docs/method.md §10, [`vap_core::features`]) embedded
//! in 2-D: PCA by default, t-SNE on request — the CLI's `vap features --embed`, with its default
//! group scaling. Points are coloured by the members' labels (a label column, else the file
//! names); hovering a point names its file.
//!
//! Features cost an automatic-δ encoding each, so they are computed one demonstration at a time
//! under the frame budget.

use egui::Color32;
use egui_plot::{Legend, MarkerShape, Plot, PlotPoint, Points};
use vap_core::Real;
use vap_core::embed::{PcaOptions, Scaling, TsneOptions, pca_2d, tsne_2d};
use vap_core::features::{FeatureOptions, FeatureVector, feature_matrix, features};

use super::common::{AnalysisWindow, FRAME_BUDGET_MS, Shared, label_colour, run_budgeted};
use crate::view::{Intents, Model};

/// The embedding method.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Method {
    /// Principal components (the default: deterministic, instant).
    #[default]
    Pca,
    /// t-SNE (exact, seeded).
    Tsne,
}

/// A computed embedding.
#[derive(Debug, Clone)]
pub struct Embedding {
    /// How it was made.
    pub method: Method,
    /// One point per member, in set order.
    pub coords: Vec<[Real; 2]>,
    /// Wall time, ms.
    pub compute_ms: f64,
}

/// Features and embedding of the set.
#[derive(Debug, Default)]
pub struct SkillsState {
    generation: Option<u64>,
    /// Features of the first members, in set order.
    pub features: Vec<FeatureVector>,
    /// The method asked for.
    pub method: Method,
    /// The embedding, once every member's features are known.
    pub embedding: Option<Embedding>,
    /// The member under the pointer.
    pub hovered: Option<usize>,
    /// Where each member's point was drawn last frame (screen points), for tests.
    pub points_on_screen: Vec<egui::Pos2>,
    /// Why the features or the embedding failed.
    pub error: Option<String>,
}

/// The embedding of these feature vectors (group scaling, as the CLI's default).
pub fn embed(rows: &[FeatureVector], method: Method) -> Result<Vec<[Real; 2]>, String> {
    let data = feature_matrix(rows).map_err(|e| e.to_string())?;
    let scaling = Scaling::Groups(
        rows.first()
            .map_or(&[][..], |r| r.groups())
            .iter()
            .map(|&g| g as usize)
            .collect(),
    );
    let coords = match method {
        Method::Pca => {
            pca_2d(&data, &PcaOptions { scaling })
                .map_err(|e| e.to_string())?
                .coords
        }
        Method::Tsne => {
            tsne_2d(
                &data,
                &TsneOptions {
                    scaling,
                    ..TsneOptions::default()
                },
            )
            .map_err(|e| e.to_string())?
            .coords
        }
    };
    Ok(coords.row_iter().map(|r| [r[0], r[1]]).collect())
}

/// Computes features (a few per frame) and then the embedding; true while work remains.
/// Brings the features and the embedding up to date with the set; true while work remains.
pub fn update_state(st: &mut SkillsState, shared: &Shared<'_>) -> bool {
    let set = &*shared.set;
    if st.generation != Some(set.generation) {
        st.generation = Some(set.generation);
        st.features.clear();
        st.embedding = None;
        st.error = None;
        st.hovered = None;
    }
    if set.members.is_empty() || st.error.is_some() {
        return false;
    }
    if st.features.len() < set.members.len() {
        let opts = FeatureOptions::default();
        let mut failed = None;
        let more = run_budgeted(FRAME_BUDGET_MS, || {
            let k = st.features.len();
            let Some(m) = set.members.get(k) else {
                return false;
            };
            match features(&m.demo, &opts) {
                Ok(fv) => st.features.push(fv),
                Err(e) => {
                    failed = Some(format!("{}: {e}", m.demo.name()));
                    return false;
                }
            }
            st.features.len() < set.members.len()
        });
        if let Some(e) = failed {
            st.error = Some(e);
            return false;
        }
        if more {
            return true;
        }
    }
    if st.embedding.as_ref().is_none_or(|e| e.method != st.method) {
        let start = vap_editor::derived::now_secs();
        match embed(&st.features, st.method) {
            Ok(coords) => {
                st.embedding = Some(Embedding {
                    method: st.method,
                    coords,
                    compute_ms: (vap_editor::derived::now_secs() - start) * 1000.0,
                });
            }
            Err(e) => st.error = Some(e),
        }
    }
    false
}

impl AnalysisWindow for SkillsState {
    fn title(&self) -> &'static str {
        "Skill embedding"
    }

    fn hover(&self) -> &'static str {
        "The set's skill features in 2-D (PCA or t-SNE)"
    }

    fn size(&self) -> [f32; 2] {
        [420.0, 420.0]
    }

    fn update(&mut self, _model: &Model<'_>, shared: &mut Shared<'_>, _out: &mut Intents) -> bool {
        update_state(self, shared)
    }

    fn ui(
        &mut self,
        ui: &mut egui::Ui,
        _model: &Model<'_>,
        shared: &mut Shared<'_>,
        _out: &mut Intents,
    ) {
        contents_ui(self, shared, ui);
    }
}

fn contents_ui(st: &mut SkillsState, shared: &Shared<'_>, ui: &mut egui::Ui) {
    let set = &*shared.set;
    if set.members.is_empty() {
        ui.weak("Load a demonstration set first (Analysis, Demonstration set).");
        return;
    }
    ui.horizontal(|ui| {
        ui.selectable_value(&mut st.method, Method::Pca, "PCA")
            .on_hover_text("Principal components of the features (group-scaled)");
        ui.selectable_value(&mut st.method, Method::Tsne, "t-SNE")
            .on_hover_text("t-SNE of the features (exact, seed 1)");
    });
    if let Some(e) = &st.error {
        ui.label(egui::RichText::new(format!("Error: {e}")).color(Color32::from_rgb(220, 60, 60)));
        return;
    }
    let Some(emb) = &st.embedding else {
        ui.label(format!(
            "computing features… {} of {}",
            st.features.len(),
            set.members.len()
        ));
        return;
    };
    ui.weak(format!(
        "{} points, {} features each; embedded in {:.1} ms",
        emb.coords.len(),
        st.features.first().map_or(0, FeatureVector::len),
        emb.compute_ms
    ));
    let mut labels: Vec<&str> = Vec::new();
    for m in &set.members {
        if !labels.contains(&m.label.as_str()) {
            labels.push(&m.label);
        }
    }
    let names: Vec<String> = set
        .members
        .iter()
        .map(|m| format!("{} ({})", m.demo.name(), m.file))
        .collect();
    let response = crate::plots::readable(Plot::new("skill_embedding"))
        .height(320.0)
        .legend(Legend::default())
        .show(ui, |plot| {
            for (label_index, label) in labels.iter().enumerate() {
                // One series per label (the legend); the hovered member is found below.
                let pts: Vec<[Real; 2]> = set
                    .members
                    .iter()
                    .zip(&emb.coords)
                    .filter(|(m, _)| m.label == *label)
                    .map(|(_, c)| *c)
                    .collect();
                plot.points(
                    Points::new(label.to_string(), pts)
                        .shape(MarkerShape::Circle)
                        .radius(5.0)
                        .color(label_colour(label_index))
                        .allow_hover(false),
                );
            }
            plot.pointer_coordinate()
        });
    crate::plots::record(ui, "skill_embedding", &response);
    // The hovered member, by screen distance (for the readout below and the tests).
    st.points_on_screen = emb
        .coords
        .iter()
        .map(|c| {
            response
                .transform
                .position_from_point(&PlotPoint::new(c[0], c[1]))
        })
        .collect();
    let on_screen = &st.points_on_screen;
    st.hovered = response.response.hover_pos().and_then(|pointer| {
        on_screen
            .iter()
            .enumerate()
            .map(|(k, at)| (k, at.distance(pointer)))
            .filter(|&(_, dist)| dist < 10.0)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    });
    if let Some(k) = st.hovered {
        response.response.clone().on_hover_text(names[k].as_str());
    }
    match st.hovered {
        Some(k) => ui.label(names[k].as_str()),
        None => ui.weak("Hover a point to see its file."),
    };
}
