//! The equations as they are printed: each part's equations along the body frame's axes or
//! along its own, with moments about its centre of mass or about its pivot, whichever reads
//! shortest.
//!
//! Every view is an invertible combination of the same part's rows: moments about a point `P`
//! are the moments about the centre of mass `c` plus `(c - P) x` the force rows, and the part's
//! own axes are the body frame's turned by the part's rotation `R` (rows multiplied by `R^T`).
//! Along its own axes, a joint carried by the part has a constant direction and a constant
//! lever arm, as the paper writes them. A joint that closes a loop is placed, for the part
//! that does not carry it, where that part's own kinematics puts it: the same point at every
//! closed state (the closure is solved to 1e-10 before any reduction), written without the
//! angles of the rest of the loop. The solver keeps the body-frame rows about the centre of
//! mass; the views only print.

use super::{Equations, print};
use quasistatic_model::expr::Simplifier;
use quasistatic_model::expr::{Func, Node};
use quasistatic_model::kinematics::{Mat3, add3, cross, mat_vec};
use quasistatic_model::model::Vec3;
use quasistatic_model::{Body, ExprId, ExprPool, Model, PartId};

/// The axes a part's printed equations are written along.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartFrame {
    /// The body (root part) frame's axes, as the solver writes them.
    Body,
    /// The part's own axes: the body frame turned by the part's rotation from its nominal pose.
    Own,
}

/// The point a part's printed moment equations are taken about.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MomentPoint {
    /// Its centre of mass, as the solver writes them.
    CentreOfMass,
    /// The origin of the joint that connects it to its parent in the spanning tree (for the
    /// root part, its frame's origin): that joint's forces drop out of the moments.
    Pivot(String),
}

/// One printed equation: `sum(coefficient * unknown) + constant = 0`, in its part's view.
#[derive(Debug, Clone)]
pub struct DisplayEquation {
    /// The part.
    pub part: PartId,
    /// Component 0..6 (Fx Fy Fz Mx My Mz) along the part's printed axes.
    pub component: usize,
    /// Terms (unknown index, coefficient), in the unknowns' order.
    pub terms: Vec<(usize, ExprId)>,
    /// Known term.
    pub constant: ExprId,
}

/// The printed form of the equations.
#[derive(Debug, Clone)]
pub struct Display {
    /// The expressions of the coefficients (the equations' pool and the views' rows).
    pub pool: ExprPool,
    /// The equations, part by part.
    pub equations: Vec<DisplayEquation>,
    /// Per part: the axes its equations are written along.
    pub frames: Vec<PartFrame>,
    /// Per part: the point its moments are taken about.
    pub points: Vec<MomentPoint>,
}

/// The geometry the views need, taken from the model's kinematics when the equations are
/// built: the parts' rotations and centres of mass, their pivots, and the joint origins as the
/// solver uses them and, for loop-closing joints, as the other part places them.
#[derive(Debug, Clone, Default)]
pub(crate) struct Views {
    rotation: Vec<Mat3>,
    com: Vec<Vec3>,
    pivot: Vec<(String, Vec3)>,
    /// Per joint, its origin as the equations use it.
    origin: Vec<Vec3>,
    /// (part, joint, origin): a loop-closing joint placed by the part that does not carry it.
    local: Vec<(usize, usize, Vec3)>,
    /// Per joint: the part that carries its axes, and its short label.
    carrier: Vec<Option<usize>>,
    label: Vec<String>,
}

impl Views {
    pub(crate) fn new(model: &Model, pool: &mut ExprPool) -> Views {
        let kin = &model.kinematics();
        let zero = pool.zero();
        let pivot = (0..model.parts().len())
            .map(|p| match model.tree().parent_joint[p] {
                Some(j) => (model.joints()[j.0].name.clone(), kin.joint_origin[j.0]),
                None => ("its frame's origin".to_string(), [zero; 3]),
            })
            .collect();
        let mut local = Vec::new();
        for &j in &model.tree().chords {
            let joint = &model.joints()[j.0];
            for body in [joint.parent, joint.child] {
                if let Body::Part(p) = body
                    && Some(p) != joint.carrier()
                    && joint.contact.is_none()
                {
                    let ro = mat_vec(pool, &kin.part_rotation[p.0], joint.origin);
                    local.push((p.0, j.0, add3(pool, ro, kin.part_translation[p.0])));
                }
            }
        }
        let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
        Views {
            rotation: kin.part_rotation.clone(),
            com: kin.com.clone(),
            pivot,
            origin: kin.joint_origin.clone(),
            local,
            carrier: model
                .joints()
                .iter()
                .map(|j| j.carrier().map(|p| p.0))
                .collect(),
            label: quasistatic_model::expr::short_labels(&names),
        }
    }
}

/// One candidate view of a part.
struct View {
    frame: PartFrame,
    point: MomentPoint,
    rows: Vec<DisplayEquation>,
}

impl Equations {
    /// The equations as they are printed: each part in the view (axes, moment point) whose
    /// longest line is shortest, the solver's own (body axes, centre of mass) on a tie.
    pub fn display(&self) -> Display {
        let mut pool = self.pool.clone();
        let mut simplifier = Simplifier::new();
        let (mut equations, mut frames, mut points) = (Vec::new(), Vec::new(), Vec::new());
        for p in 0..self.blocks.len() {
            let views = self.views_of(&mut pool, &mut simplifier, p);
            let longest = |v: &View| {
                v.rows
                    .iter()
                    .map(|e| print::line(self, &pool, e, print::Names::Short).len())
                    .max()
                    .unwrap_or(0)
            };
            let mut best = 0;
            for (i, v) in views.iter().enumerate() {
                if longest(v) < longest(&views[best]) {
                    best = i;
                }
            }
            let Some(view) = views.into_iter().nth(best) else {
                continue;
            };
            frames.push(view.frame);
            points.push(view.point);
            equations.extend(view.rows);
        }
        Display {
            pool,
            equations,
            frames,
            points,
        }
    }

    /// The views of part `p`, the solver's own first.
    fn views_of(&self, pool: &mut ExprPool, simplifier: &mut Simplifier, p: usize) -> Vec<View> {
        let block = &self.blocks[p];
        let views = &self.views;
        let mut out = vec![View {
            frame: PartFrame::Body,
            point: MomentPoint::CentreOfMass,
            rows: self.rows(pool, p, &block.entries, block.constant),
        }];
        let identity = is_identity(pool, &views.rotation[p]);
        let (pivot_name, pivot) = views.pivot[p].clone();
        let com = views.com[p];
        for (frame, about_pivot) in [
            (PartFrame::Own, false),
            (PartFrame::Body, true),
            (PartFrame::Own, true),
        ] {
            if frame == PartFrame::Own && identity {
                continue;
            }
            self.name_joint_angles(pool, simplifier, p, frame);
            let point = if about_pivot { pivot } else { com };
            let mut entries = Vec::with_capacity(block.entries.len());
            for (col, w) in &block.entries {
                let joint = self.unknowns[*col].joint_id;
                // The joint's origin as this part places it, when it closes a loop.
                let shift = views
                    .local
                    .iter()
                    .find(|(q, j, _)| *q == p && *j == joint)
                    .map(|(_, _, o)| sub(pool, *o, views.origin[joint]));
                let mut w = moved(pool, w, com, point, shift);
                if frame == PartFrame::Own {
                    w = turned(pool, &views.rotation[p], &w);
                }
                entries.push((*col, w.map(|x| simplifier.simplify(pool, x))));
            }
            let mut constant = moved(pool, &block.constant, com, point, None);
            if frame == PartFrame::Own {
                constant = turned(pool, &views.rotation[p], &constant);
            }
            let constant = constant.map(|x| simplifier.simplify(pool, x));
            out.push(View {
                frame,
                point: if about_pivot {
                    MomentPoint::Pivot(pivot_name.clone())
                } else {
                    MomentPoint::CentreOfMass
                },
                rows: self.rows(pool, p, &entries, constant),
            });
        }
        out
    }

    /// Names the angle of each joint's frame seen along the axes of part `p` when it sums
    /// three angles or more (`q_flpin = fork - fork_lower - fork_coupler`): the rotation from
    /// the part to the joint's carrier, about one axis, is printed as that one angle.
    fn name_joint_angles(
        &self,
        pool: &mut ExprPool,
        simplifier: &mut Simplifier,
        p: usize,
        frame: PartFrame,
    ) {
        let views = &self.views;
        for (col, _) in &self.blocks[p].entries {
            let joint = self.unknowns[*col].joint_id;
            let Some(q) = views.carrier[joint].filter(|&q| q != p) else {
                continue;
            };
            let relative = match frame {
                PartFrame::Body => views.rotation[q],
                PartFrame::Own => {
                    let rt = [0, 1, 2].map(|i| [0, 1, 2].map(|k| views.rotation[p][k][i]));
                    quasistatic_model::kinematics::mat_mul(pool, &rt, &views.rotation[q])
                }
            };
            for row in relative {
                for x in row {
                    let x = simplifier.simplify(pool, x);
                    let angle = match pool.node(x) {
                        Node::Call(Func::Sin | Func::Cos, a) => a,
                        Node::Neg(n) => match pool.node(n) {
                            Node::Call(Func::Sin | Func::Cos, a) => a,
                            _ => continue,
                        },
                        _ => continue,
                    };
                    if terms(pool, angle) >= 3 && !pool.is_named(angle) {
                        pool.set_alias(angle, &format!("q_{}", views.label[joint]));
                    }
                }
            }
        }
    }

    fn rows(
        &self,
        pool: &ExprPool,
        part: usize,
        entries: &[(usize, [ExprId; 6])],
        constant: [ExprId; 6],
    ) -> Vec<DisplayEquation> {
        self.space
            .active_rows()
            .iter()
            .map(|&k| {
                let mut terms: Vec<(usize, ExprId)> = entries
                    .iter()
                    .filter(|(_, w)| pool.as_const(w[k]) != Some(0.0))
                    .map(|(c, w)| (*c, w[k]))
                    .collect();
                terms.sort_by_key(|t| t.0);
                DisplayEquation {
                    part: PartId(part),
                    component: k,
                    terms,
                    constant: constant[k],
                }
            })
            .collect()
    }
}

/// The number of terms of a sum.
fn terms(pool: &ExprPool, id: ExprId) -> usize {
    let mut n = 0;
    let mut stack = vec![id];
    while let Some(e) = stack.pop() {
        match pool.node(e) {
            Node::Add(a, b) => stack.extend([a, b]),
            _ => n += 1,
        }
    }
    n
}

fn sub(pool: &mut ExprPool, a: Vec3, b: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| pool.sub(a[i], b[i]))
}

fn is_identity(pool: &ExprPool, r: &Mat3) -> bool {
    (0..3).all(|i| (0..3).all(|j| pool.as_const(r[i][j]) == Some(if i == j { 1.0 } else { 0.0 })))
}

/// A wrench (force, moment about the centre of mass `c`) with its moment taken about `point`
/// instead: `m + (c - point) x f`, plus `shift x f` when the force's point of application is
/// moved by `shift`.
fn moved(
    pool: &mut ExprPool,
    w: &[ExprId; 6],
    c: Vec3,
    point: Vec3,
    shift: Option<Vec3>,
) -> [ExprId; 6] {
    let f = [w[0], w[1], w[2]];
    let mut arm = sub(pool, c, point);
    if let Some(s) = shift {
        arm = add3(pool, arm, s);
    }
    let extra = cross(pool, arm, f);
    let m = [0, 1, 2].map(|i| pool.add(w[3 + i], extra[i]));
    [f[0], f[1], f[2], m[0], m[1], m[2]]
}

/// A wrench along the body frame's axes, written along the axes of a part turned by `r`:
/// `r^T f`, `r^T m`.
fn turned(pool: &mut ExprPool, r: &Mat3, w: &[ExprId; 6]) -> [ExprId; 6] {
    let mut out = *w;
    for half in [0, 3] {
        for i in 0..3 {
            let terms: Vec<ExprId> = (0..3).map(|k| pool.mul(r[k][i], w[half + k])).collect();
            out[half + i] = pool.sum(&terms);
        }
    }
    out
}
