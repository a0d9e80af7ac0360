//! The editor document ⇄ a share link (`vap_io::share`, format `#v1.`).
//!
//! A bundled example travels by name; any other demonstration by its samples (a drawn one, on
//! its recording grid, in about one byte per number) and, for a pose, its orientation. The
//! settings (the periodic family and its cycle, the attention timing included), the edited
//! points and the clone travel exactly. Opening a link is one `LoadDocument` command: the
//! document it shows becomes the current one (and is autosaved), and Undo brings back what was
//! there before.

use vap_io::IoError;
use vap_io::share::{self, SharedBasis, SharedClone, SharedDocument, SharedSource};

use crate::document::{CloneState, DemoData, Document, Family, TimingMode};
use crate::gallery;

/// The link fragment (without `#`) for `doc`, or a message saying why there is none.
pub fn fragment_of(doc: &Document) -> Result<String, String> {
    share::encode(&shared_of(doc)).map_err(|e| match e {
        IoError::TooLarge {
            limit,
            got: Some(got),
            ..
        } => format!(
            "this document is too large for a link: it would be {got} bytes long, and links \
             hold at most {limit}. Use Export JSON to share it as a file"
        ),
        other => other.to_string(),
    })
}

/// The compact form of `doc`.
pub fn shared_of(doc: &Document) -> SharedDocument {
    let source = match gallery::example_of(&doc.demo) {
        Some(name) => SharedSource::Example {
            name: name.to_string(),
            dim_count: doc.dim_count(),
        },
        None => SharedSource::Samples {
            name: doc.demo.name.clone(),
            dims: doc.demo.dims.clone(),
            t: doc.demo.t.clone(),
            positions: doc.demo.positions.clone(),
        },
    };
    let orientation = match &source {
        SharedSource::Samples { dims, .. } => doc
            .demo
            .orientation
            .as_ref()
            .and_then(|b| b.orientation(dims).ok()),
        SharedSource::Example { .. } => None,
    };
    SharedDocument {
        source,
        basis: match doc.family {
            Family::NBernstein => SharedBasis::NBernstein,
            Family::Bernstein => SharedBasis::Bernstein,
            Family::Periodic => SharedBasis::Periodic,
        },
        order: doc.order,
        delta: doc.delta,
        delta_auto: doc.delta_auto,
        endpoints: doc.endpoints,
        fit: doc.fit,
        reach: doc.reach,
        view_dims: doc.view_dims,
        points: doc.points.clone(),
        clone: doc.clone.as_ref().map(|c| SharedClone {
            method: c.method,
            original_sink: c.original_sink.clone(),
            loss: c.loss,
        }),
        warped: doc.timing == TimingMode::Warped,
        period: doc.period,
        orientation,
    }
}

/// The document a link shows: a whole URL or its fragment. Fails with a message for a broken
/// link, an unknown example, or settings the editor does not offer.
pub fn document_of_link(link: &str) -> Result<Document, String> {
    let shared = share::decode(link).map_err(|e| e.to_string())?;
    document_of(&shared)
}

/// The editor document for a decoded link.
pub fn document_of(shared: &SharedDocument) -> Result<Document, String> {
    let demo = match &shared.source {
        SharedSource::Example { name, dim_count } => {
            let demo = gallery::demo(name).ok_or_else(|| {
                format!("share link: this link shows the example {name:?}, which this VAP Studio does not have")
            })?;
            if demo.dims.len() != *dim_count {
                return Err(format!(
                    "share link: the example {name:?} has {} dims here, the link expects {dim_count}",
                    demo.dims.len()
                ));
            }
            demo
        }
        SharedSource::Samples {
            name,
            dims,
            t,
            positions,
        } => {
            // A link may carry more than the editor opens (vap_io::share's own bounds are
            // looser): refused from its counts, before its samples are copied.
            let name_bytes = name.len() + dims.iter().map(String::len).sum::<usize>();
            crate::limits::check_size("share link", t.len(), dims.len(), name_bytes)?;
            DemoData {
                name: name.clone(),
                dims: dims.clone(),
                t: t.clone(),
                positions: positions.clone(),
                orientation: shared
                    .orientation
                    .as_ref()
                    .and_then(|o| vap_io::document::OrientationBlock::of(o, dims)),
            }
        }
    };
    demo.to_demo().map_err(|e| format!("share link: {e}"))?;
    let mut doc = Document::new(demo);
    if shared.order > doc.max_order() {
        return Err(format!(
            "share link: order {} is more than the editor offers for this demonstration ({})",
            shared.order,
            doc.max_order()
        ));
    }
    if shared.view_dims.iter().any(|&v| v >= doc.dim_count()) {
        return Err(format!(
            "share link: no dims {:?} in a {}-dimensional demonstration",
            shared.view_dims,
            doc.dim_count()
        ));
    }
    doc.family = match shared.basis {
        SharedBasis::NBernstein => Family::NBernstein,
        SharedBasis::Bernstein => Family::Bernstein,
        SharedBasis::Periodic => Family::Periodic,
    };
    if doc.family.is_closed() && shared.order < 2 {
        return Err(format!(
            "share link: a periodic basis needs at least 3 points, the link has {}",
            shared.order + 1
        ));
    }
    doc.order = shared.order;
    doc.delta = shared.delta;
    doc.delta_auto = shared.delta_auto;
    doc.endpoints = shared.endpoints;
    doc.fit = shared.fit;
    doc.reach = shared.reach;
    doc.view_dims = shared.view_dims;
    doc.points = shared.points.clone();
    doc.clone = shared.clone.as_ref().map(|c| CloneState {
        method: c.method,
        original_sink: c.original_sink.clone(),
        loss: c.loss,
    });
    doc.timing = if shared.warped {
        TimingMode::Warped
    } else {
        TimingMode::Uniform
    };
    doc.period = shared.period;
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_example_goes_by_name() {
        let doc = Document::new(gallery::demo("passage").unwrap());
        let link = fragment_of(&doc).unwrap();
        assert!(link.len() < 40, "{link}");
        assert_eq!(document_of_link(&link).unwrap(), doc);
    }

    #[test]
    fn a_periodic_document_a_warped_timing_and_a_pose_travel() {
        // The gallery's periodic example at its estimated cycle, with a dragged point.
        let mut doc = Document::new(gallery::demo("suture-loops").unwrap());
        doc.family = Family::Periodic;
        doc.order = 14;
        doc.period = Some(2.0);
        let mut points: Vec<Vec<f64>> = (0..=14).map(|k| vec![k as f64, -0.5 * k as f64]).collect();
        points[3][1] = 1.0 / 3.0;
        doc.points = Some(points);
        let link = fragment_of(&doc).unwrap();
        assert_eq!(document_of_link(&link).unwrap(), doc);
        // An open document under the warped timing.
        let mut warped = Document::new(gallery::demo("passage").unwrap());
        warped.timing = TimingMode::Warped;
        assert_eq!(
            document_of_link(&fragment_of(&warped).unwrap()).unwrap(),
            warped
        );
        // A pose's samples keep their orientation (the 3-D view's frames).
        let reference = vap_core::rotation::exp(&nalgebra::Vector3::new(0.2, 0.4, -1.0));
        let pose = DemoData {
            name: "Suturing_B001".into(),
            dims: ["x", "y", "z", "qw", "qx", "qy", "qz"]
                .map(String::from)
                .to_vec(),
            t: (0..40).map(|j| f64::from(j) / 30.0).collect(),
            positions: (0..40)
                .map(|j| {
                    let a = 0.01 * f64::from(j);
                    vec![a, a * a, -a, a.cos(), a.sin(), 0.0, 0.0]
                })
                .collect(),
            orientation: vap_io::document::OrientationBlock::of(
                &vap_core::rotation::Orientation {
                    first_dim: 3,
                    reference,
                    chart: vap_core::rotation::Chart::Quaternion,
                },
                &["x", "y", "z", "qw", "qx", "qy", "qz"].map(String::from),
            ),
        };
        let doc = Document::new(pose);
        let back = document_of_link(&fragment_of(&doc).unwrap()).unwrap();
        assert_eq!(back, doc);
        assert!(back.demo.orientation.is_some());
        // A periodic link of fewer than three points is refused.
        let mut shared = shared_of(&Document::new(gallery::demo("suture-loops").unwrap()));
        shared.basis = SharedBasis::Periodic;
        shared.order = 1;
        let e = document_of(&shared).unwrap_err();
        assert!(e.contains("at least 3 points"), "{e}");
    }

    #[test]
    fn unknown_examples_and_impossible_orders_are_refused() {
        let mut shared = shared_of(&Document::new(gallery::demo("reach").unwrap()));
        shared.order = 999;
        let e = document_of(&shared).unwrap_err();
        assert!(e.contains("order 999"), "{e}");
        shared.order = 5;
        shared.source = SharedSource::Example {
            name: "juggling".into(),
            dim_count: 2,
        };
        let e = document_of(&shared).unwrap_err();
        assert!(e.contains("juggling"), "{e}");
        shared.source = SharedSource::Example {
            name: "reach".into(),
            dim_count: 3,
        };
        assert!(document_of(&shared).is_err());
    }
}
