//! A traverse report as JSON, streamed position by position: each position goes through its
//! own small JSON tree (whose keys come sorted, as they always have), so the output is byte
//! for byte what one tree of the whole report gives, without holding that tree. For 1,000
//! Shrimp stations the tree of the whole report was 40% of the run (its allocations, page
//! faults and frees).

use quasistatic::placement::TraverseReport;
use serde::Serialize;
use serde::ser::{Error as _, SerializeMap, SerializeSeq, Serializer};

/// The report, its keys in the sorted order of a JSON tree.
pub(super) struct ReportJson<'a>(pub(super) &'a TraverseReport);

impl Serialize for ReportJson<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let r = self.0;
        let mut map = s.serialize_map(Some(4))?;
        map.serialize_entry("model", &r.model)?;
        map.serialize_entry("positions", &Each(&r.positions))?;
        map.serialize_entry("summary", &Sorted(&r.summary))?;
        map.serialize_entry("terrain", &r.terrain)?;
        map.end()
    }
}

/// A sequence whose elements are written one by one, each [`Sorted`].
struct Each<'a, T>(&'a [T]);

impl<T: Serialize> Serialize for Each<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for item in self.0 {
            seq.serialize_element(&Sorted(item))?;
        }
        seq.end()
    }
}

/// A value written through its JSON tree, so that its keys (and its fields') come sorted.
struct Sorted<'a, T>(&'a T);

impl<T: Serialize> Serialize for Sorted<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serde_json::to_value(self.0)
            .map_err(S::Error::custom)?
            .serialize(s)
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::ReportJson;
    use quasistatic::Pipeline;
    use quasistatic::placement::{NamedChain, Path};
    use quasistatic::terrain::Terrain;

    /// The streamed report is byte for byte the report's JSON tree, on one line and indented:
    /// a field added to the report without its key here fails this test.
    #[test]
    fn streamed_report_is_the_json_tree_of_the_report() {
        let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
        let p = Pipeline::load(format!("{models}/shrimp.ron")).expect("loads");
        let step = Terrain::parse_arg("step:at=0.5,height=0.1", std::path::Path::new("."))
            .expect("terrain");
        let path = Path::new(0.2, 0.4, 0.05).expect("a path");
        let report = p
            .traverse(&step, &path, &[NamedChain::exact()], &Default::default())
            .expect("traverses");
        assert!(
            report.positions.iter().any(|p| p.climb.is_some()),
            "a corner"
        );
        let tree = serde_json::to_value(&report).expect("a tree");
        assert_eq!(
            serde_json::to_string(&ReportJson(&report)).expect("streams"),
            serde_json::to_string(&tree).expect("prints")
        );
        assert_eq!(
            serde_json::to_string_pretty(&ReportJson(&report)).expect("streams"),
            serde_json::to_string_pretty(&tree).expect("prints")
        );
    }
}
