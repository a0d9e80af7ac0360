//! The editor document ⇄ a share link (`vap_io::share`, format `#v1.`).
//!
//! A bundled example travels by name; any other demonstration by its samples (a drawn one, on
//! its recording grid, in about one byte per number). The settings, the edited points and the
//! clone travel exactly. Opening a link is one `LoadDocument` command: the document it shows
//! becomes the current one (and is autosaved), and Undo brings back what was there before.

use vap_io::IoError;
use vap_io::share::{self, SharedBasis, SharedClone, SharedDocument, SharedSource};

use crate::document::{CloneState, DemoData, Document, Family};
use crate::gallery;

/// The link fragment (without `#`) for `doc`, or a message saying why there is none.
pub fn fragment_of(doc: &Document) -> Result<String, String> {
    if doc.family.is_closed() {
        return Err(
            "share links hold open encodings; use Export JSON to share a periodic one as a file"
                .to_owned(),
        );
    }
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
    SharedDocument {
        source,
        // `fragment_of` refuses the periodic family before it gets here.
        basis: match doc.family {
            Family::NBernstein | Family::Periodic => SharedBasis::NBernstein,
            Family::Bernstein => SharedBasis::Bernstein,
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
                orientation: None,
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
    };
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
