//! A traverse report as JSON, streamed: the output is byte for byte what one JSON tree of the
//! whole report gives (its keys sorted, as they always have been), without building that
//! tree. The positions and their strategies are written key by key in sorted order; the small
//! rare parts (a certificate, a verification, a climbing configuration) go through their own
//! small trees. For 1,000 Shrimp stations the tree of the whole report was 40% of the run,
//! and a tree per position still 16%.

use quasistatic::placement::{ContactPose, PositionReport, StrategyReport, TraverseReport};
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

/// The positions, one by one.
struct Each<'a>(&'a [PositionReport]);

impl Serialize for Each<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for item in self.0 {
            seq.serialize_element(&Position(item))?;
        }
        seq.end()
    }
}

/// A position, its keys sorted.
struct Position<'a>(&'a PositionReport);

impl Serialize for Position<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let p = self.0;
        let mut map = s.serialize_map(None)?;
        if let Some(climb) = &p.climb {
            map.serialize_entry("climb", &Sorted(climb))?;
        }
        map.serialize_entry("closure_residual", &p.closure_residual)?;
        map.serialize_entry("contacts", &ByKey(&p.contacts, Contact))?;
        map.serialize_entry("events", &p.events)?;
        map.serialize_entry("joints", &p.joints)?;
        map.serialize_entry("lifted", &p.lifted)?;
        if let Some(message) = &p.message {
            map.serialize_entry("message", message)?;
        }
        // A pose's keys (rotation, translation) are in sorted order already.
        map.serialize_entry("parts", &p.parts)?;
        map.serialize_entry("s", &p.s)?;
        map.serialize_entry("stability", &p.stability.as_ref().map(Sorted))?;
        map.serialize_entry("state", &p.state)?;
        map.serialize_entry("status", &p.status)?;
        map.serialize_entry("strategies", &ByKey(&p.strategies, Strategy))?;
        map.serialize_entry("z", &p.z)?;
        map.end()
    }
}

/// A map whose values are written through `W`.
struct ByKey<'a, V, W>(&'a std::collections::BTreeMap<String, V>, fn(&'a V) -> W);

impl<'a, V, W: Serialize> Serialize for ByKey<'a, V, W> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in self.0 {
            map.serialize_entry(k, &(self.1)(v))?;
        }
        map.end()
    }
}

/// A wheel at a position, its keys sorted.
struct Contact<'a>(&'a ContactPose);

impl Serialize for Contact<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let c = self.0;
        let mut map = s.serialize_map(None)?;
        map.serialize_entry("angle", &c.angle)?;
        if let Some(behind) = &c.behind {
            map.serialize_entry("behind", &Sorted(behind))?;
        }
        map.serialize_entry("centre", &c.centre)?;
        map.serialize_entry("lifted", &c.lifted)?;
        map.serialize_entry("point", &c.point)?;
        map.end()
    }
}

/// A chain's result, its keys sorted.
struct Strategy<'a>(&'a StrategyReport);

impl Serialize for Strategy<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let r = self.0;
        let mut map = s.serialize_map(None)?;
        if let Some(certificate) = &r.certificate {
            map.serialize_entry("certificate", &Sorted(certificate))?;
        }
        if let Some(climb) = &r.climb {
            map.serialize_entry("climb", &Strategy(climb))?;
        }
        map.serialize_entry("laterals", &r.laterals)?;
        map.serialize_entry("load_spread", &r.load_spread)?;
        map.serialize_entry("max_ratio", &r.max_ratio)?;
        map.serialize_entry("measure", &r.measure)?;
        if let Some(message) = &r.message {
            map.serialize_entry("message", message)?;
        }
        map.serialize_entry("normals", &r.normals)?;
        if let Some(reason) = &r.reason {
            map.serialize_entry("reason", reason)?;
        }
        map.serialize_entry("required_mu", &r.required_mu)?;
        map.serialize_entry("rolling", &r.rolling)?;
        map.serialize_entry("status", &r.status)?;
        map.serialize_entry("torques", &r.torques)?;
        map.serialize_entry("tractions", &r.tractions)?;
        if let Some(verification) = &r.verification {
            map.serialize_entry("verification", &Sorted(verification))?;
        }
        if let Some(warning) = &r.warning {
            map.serialize_entry("warning", warning)?;
        }
        map.end()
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

    /// The streamed report is byte for byte the report's JSON tree, on one line and indented,
    /// with every optional key present somewhere: a field added to the report without its key
    /// here fails this test.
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
