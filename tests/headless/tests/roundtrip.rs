//! Export → import is bit-exact, as a property: random editor documents — awkward
//! magnitudes (1e9 offsets, 1e-9 scales, −0.0, subnormals), uneven times, both bases, both
//! endpoint rules, near and free fits, edited points and clones — exported as VAP documents and opened again give
//! the same document, and export the same bytes again.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use egui::Vec2;
use egui_kittest::Harness;
use proptest::prelude::*;
use vap_app::VapApp;
use vap_app::document::{CloneState, DemoData, Document, Family};
use vap_core::Endpoints;
use vap_core::clone::CloneMethod;
use vap_core::near::Fit;

fn harness(app: VapApp) -> Harness<'static, VapApp> {
    common::harness_sized(app, Vec2::new(1000.0, 700.0))
}

/// A coordinate of an awkward magnitude.
fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e3..1e3f64,
        (-1.0..1.0f64).prop_map(|v| 1e9 + v),
        (-1.0..1.0f64).prop_map(|v| v * 1e-9),
        Just(-0.0),
        Just(5e-324),
    ]
}

fn document() -> impl Strategy<Value = Document> {
    (
        10usize..40,
        2usize..4,
        1usize..9,
        any::<bool>(),
        any::<bool>(),
        any::<u8>(),
        -3.0..6.0f64,
        any::<bool>(),
        0.0..0.5f64,
    )
        .prop_flat_map(|(m, d, order, nb, pinned, edits, log_delta, near, reach)| {
            let times = proptest::collection::vec(1e-3..1.0f64, m);
            let samples = proptest::collection::vec(proptest::collection::vec(coord(), d), m);
            let points =
                proptest::collection::vec(proptest::collection::vec(coord(), d), order + 1);
            let sink = proptest::collection::vec(coord(), d);
            (times, samples, points, sink, -1.0..1.0f64).prop_map(
                move |(steps, positions, points, sink, loss)| {
                    // Strictly increasing times from positive steps.
                    let mut t = Vec::with_capacity(m);
                    let mut acc = 0.0;
                    for s in steps {
                        t.push(acc);
                        acc += s;
                    }
                    let edited = edits % 3 != 0;
                    let cloned = edited && edits % 3 == 2;
                    Document {
                        demo: DemoData {
                            name: format!("random {m}×{d}"),
                            dims: (0..d).map(|i| format!("q{i}")).collect(),
                            t,
                            positions,
                            orientation: None,
                        }
                        .into(),
                        family: if nb {
                            Family::NBernstein
                        } else {
                            Family::Bernstein
                        },
                        order,
                        delta: 10f64.powf(log_delta),
                        delta_auto: false,
                        endpoints: if pinned {
                            Endpoints::Pinned
                        } else {
                            Endpoints::Paper
                        },
                        fit: if near { Fit::Near } else { Fit::Free },
                        reach,
                        view_dims: [0, 1],
                        points: edited.then_some(points),
                        clone: cloned.then(|| CloneState {
                            method: if loss > 0.0 {
                                CloneMethod::Cosine
                            } else {
                                CloneMethod::Ramp
                            },
                            original_sink: sink,
                            loss: loss.abs(),
                        }),
                        timing: vap_app::document::TimingMode::Uniform,
                        period: None,
                    }
                },
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn export_then_import_is_bit_exact(doc in document()) {
        let h = harness(VapApp::with_document(Some(doc.clone())));
        prop_assert_eq!(h.state().doc(), &doc, "the app keeps the document it was given");
        let json = h.state().export_json().unwrap();
        let mut other = harness(VapApp::with_document(None));
        other.state_mut().open_bytes("export.json", json.as_bytes()).unwrap();
        other.run();
        prop_assert_eq!(other.state().doc(), &doc, "import restores the exact document");
        prop_assert_eq!(other.state().export_json().unwrap(), json, "and exports the same bytes");
    }
}
