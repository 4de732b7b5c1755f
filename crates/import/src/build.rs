//! From the intermediate mechanism to the parts and joints of a model: which links are
//! wheels, what every joint becomes (motor, locked, passive, rigid, loop-closing), the rigid
//! groups of links that make the parts, the spanning tree from the root and the loops.

use crate::error::ImportError;
use crate::glob::matches_any;
use crate::mechanism::{Drive, Freedom, Mechanism, Shape, unit};
use crate::{ImportSettings, JointRole};
use nalgebra::{Point3, Vector3};
use petgraph::graph::{NodeIndex, UnGraph};
use std::collections::{BTreeMap, HashMap, VecDeque};

/// A wheel found in the description.
#[derive(Debug, Clone)]
pub struct Wheel {
    /// The wheel's link.
    pub link: String,
    /// Its radius, m.
    pub radius: f64,
    /// Where the radius comes from.
    pub radius_source: String,
    /// The wheel centre (world frame).
    pub center: Point3<f64>,
    /// The axle direction (world frame, unit).
    pub axis: Vector3<f64>,
    /// The joint it turns on.
    pub joint: Option<String>,
}

/// The parts, joints and wheels of the model to write, in the description's world frame.
#[derive(Debug)]
pub struct Assembly {
    /// Each link's group (part) index.
    pub group_of: HashMap<String, usize>,
    /// The groups: their links, in file order; group 0 is the root.
    pub groups: Vec<Vec<String>>,
    /// The role of every joint, by index into the mechanism's joints.
    pub roles: Vec<JointRole>,
    /// Why each joint got its role.
    pub reasons: Vec<String>,
    /// True for joints that close a loop (not in the spanning tree).
    pub chords: Vec<bool>,
    /// The wheels.
    pub wheels: Vec<Wheel>,
    /// Links left out (not connected to the root), with the reason.
    pub dropped: Vec<String>,
}

fn hinge_axis(f: &Freedom) -> Option<Vector3<f64>> {
    match f {
        Freedom::Hinges(a) if a.len() == 1 => Some(a[0]),
        _ => None,
    }
}

/// The wheels: named by `--wheels`, else links with cylinder (or sphere) collision geometry on
/// a hinge about the cylinder's axis, else links named `*wheel*` on a hinge.
pub fn wheels(m: &Mechanism, settings: &ImportSettings) -> Result<Vec<Wheel>, ImportError> {
    let joint_of: HashMap<&str, usize> = m
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| !j.closes_loop)
        .map(|(i, j)| (j.child.as_str(), i))
        .collect();
    let hinge_of = |link: &str| {
        joint_of
            .get(link)
            .and_then(|&i| hinge_axis(&m.joints[i].freedom).map(|a| (i, a)))
    };
    let mut out = Vec::new();
    let footprint = m
        .links
        .iter()
        .find(|l| l.name.to_ascii_lowercase().contains("footprint"))
        .map(|l| l.pose.translation.vector);
    for l in &m.links {
        let named = !settings.wheels.is_empty() && matches_any(&settings.wheels, &l.name);
        if !settings.wheels.is_empty() && !named {
            continue;
        }
        let hinge = hinge_of(&l.name);
        let shape = l.shapes.iter().find_map(|s| match s {
            Shape::Cylinder {
                radius,
                axis,
                center,
            } if *radius >= 0.01 && hinge.is_none_or(|(_, a)| a.cross(axis).norm() < 0.05) => {
                Some((*radius, *center, Some(*axis)))
            }
            Shape::Sphere { radius, center } if *radius >= 0.01 && hinge.is_some() => {
                Some((*radius, *center, None))
            }
            _ => None,
        });
        let by_name = l.name.to_ascii_lowercase().contains("wheel") && hinge.is_some();
        if !(named
            || (hinge.is_some() && shape.is_some())
            || (settings.wheels.is_empty() && by_name && shape.is_none()))
        {
            continue;
        }
        let axis = hinge
            .map(|h| h.1)
            .or(shape.and_then(|s| s.2))
            .unwrap_or(Vector3::y());
        let center = shape
            .map(|s| s.1)
            .or(hinge.map(|(i, _)| m.joints[i].origin))
            .unwrap_or(Point3::from(l.pose.translation.vector));
        let (radius, source) = match (settings.radius, shape) {
            (Some(r), _) => (r, "--radius".to_string()),
            (None, Some(s)) => (s.0, "collision geometry".to_string()),
            (None, None) => match footprint {
                Some(f) if center.z - f.z > 0.005 => {
                    (center.z - f.z, "height above base_footprint".to_string())
                }
                _ => {
                    return Err(ImportError::mechanism(
                        format!(
                            "wheel `{}` has no cylinder or sphere to take its radius from",
                            l.name
                        ),
                        "give the radius with --radius R",
                    ));
                }
            },
        };
        out.push(Wheel {
            link: l.name.clone(),
            radius,
            radius_source: source,
            center,
            axis,
            joint: hinge.map(|(i, _)| m.joints[i].name.clone()),
        });
    }
    // A link named as a wheel that carries another one (a steering bracket holding the wheel)
    // is not the wheel.
    let carriers: Vec<String> = out
        .iter()
        .filter_map(|w| {
            joint_of
                .get(w.link.as_str())
                .map(|&i| m.joints[i].parent.clone())
        })
        .collect();
    out.retain(|w| !carriers.contains(&w.link));
    if out.is_empty() {
        return Err(ImportError::mechanism(
            "no wheels found: no link has a cylinder collision shape on a hinge, and none is named *wheel*",
            "name the wheel links with --wheels LINK,... (globs such as `*_wheel_link`)",
        ));
    }
    Ok(out)
}

/// The axes of fixed joints that `--passive` frees and that the file gives no axis (exporters
/// write `0 0 0` for a fixed joint): the common spin axis of the wheels the joint carries, as
/// a rocker pivot turns, with a note each; a joint that carries no wheels, or wheels on
/// different axes, keeps none (and is refused by [`roles`]).
pub fn passive_axes(m: &mut Mechanism, found: &[Wheel], settings: &ImportSettings) -> Vec<String> {
    let mut notes = Vec::new();
    for k in 0..m.joints.len() {
        let j = &m.joints[k];
        if !(matches!(j.freedom, Freedom::Fixed)
            && j.axis.is_none()
            && matches_any(&settings.passive, &j.name))
        {
            continue;
        }
        // The links below the joint (its child and what hangs from it).
        let mut below = vec![j.child.clone()];
        let mut i = 0;
        while i < below.len() {
            let link = below[i].clone();
            for c in m
                .joints
                .iter()
                .filter(|c| c.parent == link && !c.closes_loop)
            {
                if !below.contains(&c.child) {
                    below.push(c.child.clone());
                }
            }
            i += 1;
        }
        let axes: Vec<Vector3<f64>> = found
            .iter()
            .filter(|w| below.contains(&w.link))
            .map(|w| w.axis)
            .collect();
        let Some(&first) = axes.first() else { continue };
        if axes.iter().all(|a| a.cross(&first).norm() < 1e-3) {
            notes.push(format!(
                "`{}` freed by --passive turns about the spin axis of the {} wheel(s) it carries, [{:.3}, {:.3}, {:.3}] (the file gives it no axis)",
                j.name,
                axes.len(),
                first.x,
                first.y,
                first.z
            ));
            m.joints[k].axis = Some(first);
        }
    }
    notes
}

/// The role of each joint and why.
pub fn roles(
    m: &Mechanism,
    wheels: &[Wheel],
    settings: &ImportSettings,
) -> Result<(Vec<JointRole>, Vec<String>), ImportError> {
    for (what, globs) in [("--passive", &settings.passive), ("--lock", &settings.lock)] {
        for g in globs.iter() {
            if !m.joints.iter().any(|j| crate::glob::matches(g, &j.name)) {
                return Err(ImportError::mechanism(
                    format!("{what} `{g}` matches no joint of the description"),
                    format!(
                        "the joints are: {}",
                        m.joints
                            .iter()
                            .map(|j| j.name.as_str())
                            .take(40)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
    }
    let wheel_joints: Vec<&str> = wheels.iter().filter_map(|w| w.joint.as_deref()).collect();
    let mut roles = Vec::new();
    let mut reasons = Vec::new();
    for j in &m.joints {
        let (role, why) = if matches_any(&settings.lock, &j.name) {
            (JointRole::Locked, "locked by --lock".to_string())
        } else if matches_any(&settings.passive, &j.name) {
            if matches!(j.freedom, Freedom::Fixed) && j.axis.is_none() {
                return Err(ImportError::at(
                    j.place.clone(),
                    format!(
                        "--passive frees joint `{}`, which is fixed and gives no axis",
                        j.name
                    ),
                    "give the joint an <axis> in the file (it carries no wheels whose spin axis it could take)",
                ));
            }
            (JointRole::Passive, "passive by --passive".to_string())
        } else if matches!(j.freedom, Freedom::Fixed) {
            (
                if j.closes_loop {
                    JointRole::Passive
                } else {
                    JointRole::Rigid
                },
                "fixed in the file".to_string(),
            )
        } else if matches!(j.freedom, Freedom::Free) {
            (
                JointRole::Rigid,
                "a floating joint between two links, taken as fixed".to_string(),
            )
        } else if wheel_joints.contains(&j.name.as_str()) {
            (
                JointRole::Motor,
                "turns a wheel: driven, the file's effort limit as the torque limit".to_string(),
            )
        } else if let Some(d) = &j.drive {
            let how = match d {
                Drive::Position => "position-controlled",
                Drive::Velocity => "velocity- or effort-controlled",
                Drive::Actuated => "actuated",
            };
            (
                JointRole::Locked,
                format!("{how} in the file: held at the state's angle by its servo"),
            )
        } else {
            (
                JointRole::Passive,
                "nothing actuates it: passive".to_string(),
            )
        };
        roles.push(role);
        reasons.push(why);
    }
    Ok((roles, reasons))
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// True where a joint merges its two links into one part: a rigid joint, and a locked one
/// that cannot be written held at the state's angle (on a loop, or not one hinge or slide).
pub(crate) fn joins_rigidly(j: &crate::mechanism::Joint, role: JointRole) -> bool {
    match role {
        JointRole::Rigid => true,
        JointRole::Locked => !held(j),
        _ => false,
    }
}

/// True for a locked joint written as a fixed joint held at the state's angle (a servo): one
/// hinge or slide, on no loop.
pub(crate) fn held(j: &crate::mechanism::Joint) -> bool {
    !j.closes_loop
        && match &j.freedom {
            Freedom::Hinges(h) => h.len() == 1,
            Freedom::Slide(_) => true,
            _ => false,
        }
}

/// Groups links joined rigidly (fixed and locked joints), finds the root group and the
/// spanning tree from it; joints not on the tree close loops. `wheels` are the mechanism's
/// ([`wheels`]).
pub fn assemble(
    m: &Mechanism,
    wheels: Vec<Wheel>,
    settings: &ImportSettings,
) -> Result<Assembly, ImportError> {
    let (roles, reasons) = roles(m, &wheels, settings)?;
    let index: HashMap<&str, usize> = m
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let mut parent: Vec<usize> = (0..m.links.len()).collect();
    for (j, role) in m.joints.iter().zip(&roles) {
        if joins_rigidly(j, *role)
            && let (Some(&a), Some(&b)) =
                (index.get(j.parent.as_str()), index.get(j.child.as_str()))
        {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            parent[rb] = ra;
        }
    }
    // The root: the named link, else the first link no tree joint has as its child.
    let children: Vec<&str> = m
        .joints
        .iter()
        .filter(|j| !j.closes_loop)
        .map(|j| j.child.as_str())
        .collect();
    let root_link = match &settings.root {
        Some(r) => *index.get(r.as_str()).ok_or_else(|| {
            ImportError::mechanism(
                format!("--root `{r}` is not a link of the description"),
                "name one of its links",
            )
        })?,
        None => m
            .links
            .iter()
            .position(|l| !children.contains(&l.name.as_str()))
            .unwrap_or(0),
    };
    let root = find(&mut parent, root_link);
    let mut group_index: BTreeMap<usize, usize> = BTreeMap::new();
    group_index.insert(root, 0);
    for i in 0..m.links.len() {
        let r = find(&mut parent, i);
        let n = group_index.len();
        group_index.entry(r).or_insert(n);
    }
    let mut graph: UnGraph<usize, usize> = UnGraph::new_undirected();
    let nodes: Vec<NodeIndex> = (0..group_index.len()).map(|g| graph.add_node(g)).collect();
    let group_of_link = |i: usize, parent: &mut [usize]| group_index[&find(parent, i)];
    let mut order: Vec<usize> = (0..m.joints.len()).collect();
    order.sort_by_key(|&i| m.joints[i].closes_loop);
    for &ji in &order {
        let j = &m.joints[ji];
        if joins_rigidly(j, roles[ji]) {
            continue;
        }
        if let (Some(&a), Some(&b)) = (index.get(j.parent.as_str()), index.get(j.child.as_str())) {
            let (ga, gb) = (group_of_link(a, &mut parent), group_of_link(b, &mut parent));
            graph.add_edge(nodes[ga], nodes[gb], ji);
        }
    }
    // Breadth-first from the root: the first edge reaching a group is its tree joint.
    let mut chords = vec![false; m.joints.len()];
    let mut seen = vec![false; nodes.len()];
    let mut tree_edge = vec![false; m.joints.len()];
    seen[0] = true;
    // Twice: first along the file's own tree, then through the loop-closing joints for what
    // only they reach, so that the joints the file closes its loops with stay the chords.
    for with_loops in [false, true] {
        let mut queue: VecDeque<NodeIndex> =
            nodes.iter().copied().filter(|n| seen[graph[*n]]).collect();
        while let Some(n) = queue.pop_front() {
            let mut edges: Vec<(usize, NodeIndex)> = graph
                .edges(n)
                .map(|e| {
                    let (s, t) = (
                        petgraph::visit::EdgeRef::source(&e),
                        petgraph::visit::EdgeRef::target(&e),
                    );
                    (*e.weight(), if s == n { t } else { s })
                })
                .filter(|(ji, _)| with_loops || !m.joints[*ji].closes_loop)
                .collect();
            edges.sort_by_key(|&(ji, _)| (m.joints[ji].closes_loop, ji));
            for (ji, other) in edges {
                let g = graph[other];
                if !seen[g] {
                    seen[g] = true;
                    tree_edge[ji] = true;
                    queue.push_back(other);
                }
            }
        }
    }
    for (ji, role) in roles.iter().enumerate() {
        chords[ji] = !joins_rigidly(&m.joints[ji], *role) && !tree_edge[ji];
    }
    let mut groups = vec![Vec::new(); nodes.len()];
    let mut group_of = HashMap::new();
    let mut dropped = Vec::new();
    for (i, l) in m.links.iter().enumerate() {
        let g = group_of_link(i, &mut parent);
        if seen[g] {
            groups[g].push(l.name.clone());
            group_of.insert(l.name.clone(), g);
        } else {
            dropped.push(l.name.clone());
        }
    }
    // Renumber the reachable groups densely, the root first.
    let mut renumber = vec![usize::MAX; groups.len()];
    let mut dense = Vec::new();
    for (g, links) in groups.into_iter().enumerate() {
        if !links.is_empty() {
            renumber[g] = dense.len();
            dense.push(links);
        }
    }
    for g in group_of.values_mut() {
        *g = renumber[*g];
    }
    for (ji, j) in m.joints.iter().enumerate() {
        let connected = group_of.contains_key(&j.parent) && group_of.contains_key(&j.child);
        if !connected {
            chords[ji] = false;
        }
    }
    let wheels = wheels
        .into_iter()
        .filter(|w| group_of.contains_key(&w.link))
        .collect();
    Ok(Assembly {
        group_of,
        groups: dense,
        roles,
        reasons,
        chords,
        wheels,
        dropped,
    })
}

/// The direction of the axis `a` with a non-negative component along `y` (and then `x`, `z`).
pub fn leftward(a: Vector3<f64>) -> Vector3<f64> {
    let key = if a.y.abs() > 1e-9 {
        a.y
    } else if a.x.abs() > 1e-9 {
        a.x
    } else {
        a.z
    };
    if key < 0.0 { -a } else { a }
}

/// A unit vector perpendicular to `a`.
pub fn perpendicular(a: Vector3<f64>) -> Vector3<f64> {
    let trial = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::z()
    };
    unit(trial - a * a.dot(&trial)).unwrap_or(Vector3::x())
}
