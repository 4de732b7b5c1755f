//! The pictures of `traverse`: the required friction along the path and the stability margin
//! (`--plot`), side views at chosen stations (`--view`) and the animation (`--animate`), with
//! a front view beside the side view for a 3-D model.

use crate::plot::{Curve, PathSample, ViewPanel, ViewPart, ViewSample, ViewWheel};
use miette::{Result, miette};
use quasistatic::model::Model;
use quasistatic::placement::{PositionReport, Rover, StrategyStatus, TraverseReport};
use quasistatic::terrain::Terrain;

use super::{path_targets, view_targets};

/// Samples of a terrain profile or cross-section.
const PROFILE_SAMPLES: usize = 400;
/// Events whose features are closer than this (m) are drawn as one line.
const SAME_FEATURE: f64 = 1e-4;

/// The terrain's profile between `lo` and `hi` at lateral `y`.
fn profile(terrain: &Terrain, y: f64, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    if !(hi > lo) {
        return Vec::new();
    }
    (0..=PROFILE_SAMPLES)
        .filter_map(|i| {
            let x = lo + (hi - lo) * i as f64 / PROFILE_SAMPLES as f64;
            terrain.height(x, y).ok().map(|z| (x, z))
        })
        .collect()
}

/// Why the curve of chain `name` has no value at position `p`: the chain's reason, message or
/// status,
/// else the position's.
fn reason(p: &PositionReport, name: &str) -> Option<String> {
    match p.strategies.get(name) {
        Some(s) if s.status != StrategyStatus::Solved => Some(
            s.why()
                .map_or_else(|| s.status.as_str().replace('_', " "), String::from),
        ),
        Some(_) => None,
        None => Some(
            p.message
                .clone()
                .unwrap_or_else(|| p.status.to_string().replace('_', " ")),
        ),
    }
}

/// Draws the required friction along the path (PREFIX.svg, PREFIX.png) and the stability
/// margin (PREFIX_stability.svg, .png).
pub(super) fn draw_path(
    r: &TraverseReport,
    terrain: &Terrain,
    y: f64,
    prefix: &std::path::Path,
    force: bool,
) -> Result<()> {
    let curves = r
        .summary
        .required_mu
        .keys()
        .map(|name| {
            let points = r
                .positions
                .iter()
                .map(|p| (p.s, p.strategies.get(name).and_then(|s| s.required_mu)))
                .collect();
            Curve::new(name.clone(), points, |i| reason(&r.positions[i], name))
        })
        .collect();
    let events: Vec<f64> = r
        .positions
        .iter()
        .filter(|p| !p.events.is_empty())
        .map(|p| p.s)
        .collect();
    // Where the wheels meet the features: the foremost point of each wheel that touches at
    // two (the event's wheel), in world x.
    let mut features: Vec<f64> = r
        .positions
        .iter()
        .filter(|p| !p.events.is_empty())
        .flat_map(|p| {
            p.contacts
                .values()
                .filter(|c| c.behind.is_some())
                .filter_map(|c| c.point.first().copied())
        })
        .collect();
    features.sort_by(f64::total_cmp);
    features.dedup_by(|a, b| (*a - *b).abs() < SAME_FEATURE);
    // The profile under every wheel along the path: from the rearmost to the foremost contact.
    let xs = r
        .positions
        .iter()
        .flat_map(|p| p.contacts.values().filter_map(|c| c.point.first().copied()));
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let margins = r
        .positions
        .iter()
        .map(|p| (p.s, p.stability.as_ref().map(|s| s.static_margin)))
        .collect();
    let stability = PathSample {
        title: format!("{} on {}: static stability margin", r.model, r.terrain),
        x_label: "station s (root x) [m]".into(),
        y_label: "static stability margin [m]".into(),
        curves: vec![Curve::new("static margin", margins, |i| {
            let p = &r.positions[i];
            Some(p.message.clone().unwrap_or_else(|| p.status.to_string()))
        })],
        events: events.clone(),
        profile: Vec::new(),
        features: Vec::new(),
    };
    let sample = PathSample {
        title: format!("{} on {}", r.model, r.terrain),
        x_label: "station s (root x) [m]".into(),
        y_label: "required friction max |T_i|/N_i".into(),
        curves,
        events,
        profile: profile(terrain, y, lo, hi),
        features,
    };
    let targets = path_targets(prefix);
    crate::files::write_all(&targets, force, |k, tmp| {
        crate::plot::render_path(if k < 2 { &sample } else { &stability }, tmp)
    })
    .map_err(crate::files::output_error)
}

/// The geometry every view of a model needs: per part its joints, per wheel its part's name
/// and its axle in the part's frame.
pub(super) struct Drawing<'a> {
    rover: Rover,
    /// Per part, the names of the joints that are not contacts and touch it.
    joints: Vec<Vec<&'a str>>,
    /// Per wheel of `rover`, its part's name and its axle (part frame, constant).
    axles: Vec<(String, [f64; 3])>,
    /// The path's heading, rad.
    heading: f64,
    /// The lateral offset of the path (the profile of a planar model is taken there).
    y: f64,
}

impl<'a> Drawing<'a> {
    /// The drawing structure of `model`, for a path at lateral offset `y` and `heading`.
    pub(super) fn new(model: &'a Model, y: f64, heading: f64) -> Result<Drawing<'a>> {
        let rover = Rover::new(model).map_err(quasistatic::Error::from)?;
        let joints = (0..model.parts().len())
            .map(|k| {
                model
                    .joints()
                    .iter()
                    .filter(|j| {
                        j.contact.is_none()
                            && (j.parent.part().map(|x| x.0) == Some(k)
                                || j.child.part().map(|x| x.0) == Some(k))
                    })
                    .map(|j| j.name.as_str())
                    .collect()
            })
            .collect();
        let axles = rover
            .wheels()
            .iter()
            .map(|w| match &model.joints()[w.joint].contact {
                Some(c) => (
                    model.part(c.wheel).name.clone(),
                    c.axis.map(|e| model.constant_value(e)),
                ),
                None => (String::new(), [f64::NAN; 3]),
            })
            .collect();
        Ok(Drawing {
            rover,
            joints,
            axles,
            heading,
            y,
        })
    }

    /// The view of position `p` of report `r` on `terrain`.
    pub(super) fn view(
        &self,
        r: &TraverseReport,
        p: &PositionReport,
        terrain: &Terrain,
    ) -> ViewSample {
        let planar = p.joints.values().any(|j| j.origin.len() == 2);
        let world = |v: &[f64]| -> [f64; 3] {
            match v {
                [x, z] => [*x, 0.0, *z],
                [x, y, z, ..] => [*x, *y, *z],
                _ => [f64::NAN; 3],
            }
        };
        let parts: Vec<Vec<[f64; 3]>> = self
            .joints
            .iter()
            .map(|names| {
                names
                    .iter()
                    .filter_map(|n| p.joints.get(*n).map(|o| world(&o.origin)))
                    .collect::<Vec<_>>()
            })
            .filter(|pts| pts.len() >= 2)
            .collect();
        let mut side = ViewPanel::default();
        let mut front = ViewPanel::default();
        for pts in &parts {
            let mean_y = pts.iter().map(|q| q[1]).sum::<f64>() / pts.len() as f64;
            side.parts.push(ViewPart {
                points: pts.iter().map(|q| (q[0], q[2])).collect(),
                far: !planar && mean_y > 1e-9,
            });
            front.parts.push(ViewPart {
                points: pts.iter().map(|q| (q[1], q[2])).collect(),
                far: false,
            });
        }
        self.wheels(p, &world, &mut side, &mut front, terrain);
        let (lo, hi) = side
            .wheels
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), w| {
                (
                    a.min(w.centre.0 - 3.0 * w.radius),
                    b.max(w.centre.0 + 3.0 * w.radius),
                )
            });
        if planar {
            side.ground = vec![profile(terrain, self.y, lo, hi)];
        } else {
            // The terrain under the near (right, -y) and the far (left) wheels.
            let ys = p.contacts.values().filter_map(|c| c.point.get(1).copied());
            let (right, left) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(y), b.max(y))
            });
            let near = profile(terrain, right, lo, hi);
            let far = profile(terrain, left, lo, hi);
            let differs = near.iter().zip(&far).any(|(a, b)| (a.1 - b.1).abs() > 1e-9);
            side.ground = vec![near];
            if differs {
                side.far_ground = vec![far];
            }
        }
        ViewSample {
            title: format!("{} at s = {:.3} m ({})", r.model, p.s, p.status),
            side,
            front: (!planar).then_some(front),
        }
    }

    /// The wheels and the contact forces of `p` in both panels, and the terrain's
    /// cross-section under each wheel in the front one.
    fn wheels(
        &self,
        p: &PositionReport,
        world: &dyn Fn(&[f64]) -> [f64; 3],
        side: &mut ViewPanel,
        front: &mut ViewPanel,
        terrain: &Terrain,
    ) {
        let strategy = p.strategies.get("exact").or_else(|| {
            p.strategies
                .values()
                .find(|s| s.status == StrategyStatus::Solved)
        });
        let h = [self.heading.cos(), self.heading.sin(), 0.0];
        for (w, (part, axis)) in self.rover.wheels().iter().zip(&self.axles) {
            let Some(c) = p.contacts.get(&w.contact) else {
                continue;
            };
            let centre = world(&c.centre);
            let axle = p
                .parts
                .get(part)
                .map(|pose| rotate(&pose.rotation, axis))
                .filter(|a| norm(a) > 1e-9);
            let radial = unit(sub(centre, world(&c.point)));
            // Without the model's axle: perpendicular to the heading and the contact normal.
            let axle = unit(axle.unwrap_or_else(|| cross(radial, h)));
            side.wheels.push(ViewWheel {
                centre: (centre[0], centre[2]),
                radius: w.radius,
                edge: None,
                lifted: c.lifted,
            });
            front.wheels.push(ViewWheel {
                centre: (centre[1], centre[2]),
                radius: w.radius,
                edge: Some((-axle[2], axle[1])),
                lifted: c.lifted,
            });
            let point = world(&c.point);
            let section: Vec<(f64, f64)> = (0..=24)
                .filter_map(|k| {
                    let y = point[1] + w.radius * (1.5 * f64::from(k) / 12.0 - 1.5);
                    terrain.height(point[0], y).ok().map(|z| (y, z))
                })
                .collect();
            // Seen from ahead, the ground under the rear wheels is behind.
            if point[0] < self.middle(p, world) {
                front.far_ground.push(section);
            } else {
                front.ground.push(section);
            }
            let Some(st) = strategy else { continue };
            let behind = c.behind.as_ref().and_then(|b| {
                b.contact
                    .as_ref()
                    .map(|name| (name.as_str(), world(&b.point)))
            });
            for (name, at) in std::iter::once((w.contact.as_str(), point)).chain(behind) {
                let n = unit(sub(centre, at));
                let mut t = unit(cross(axle, n));
                if dot(t, h) < 0.0 {
                    t = t.map(|v| -v);
                }
                let get = |m: &std::collections::BTreeMap<String, f64>| {
                    m.get(name).copied().unwrap_or(0.0)
                };
                let (nn, tt, ll) = (get(&st.normals), get(&st.tractions), get(&st.laterals));
                let f: [f64; 3] = std::array::from_fn(|i| nn * n[i] + tt * t[i] + ll * axle[i]);
                side.forces.push(((at[0], at[2]), (f[0], f[2])));
                front.forces.push(((at[1], at[2]), (f[1], f[2])));
            }
        }
    }
}

impl Drawing<'_> {
    /// The mean world x of the contact points of `p`.
    fn middle(&self, p: &PositionReport, world: &dyn Fn(&[f64]) -> [f64; 3]) -> f64 {
        let xs: Vec<f64> = p.contacts.values().map(|c| world(&c.point)[0]).collect();
        xs.iter().sum::<f64>() / xs.len().max(1) as f64
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: &[f64; 3]) -> f64 {
    dot(*a, *a).sqrt()
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(&a);
    if n > 0.0 { a.map(|v| v / n) } else { a }
}

/// `rows * v`.
fn rotate(rows: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    rows.map(|r| dot(r, *v))
}

/// Side views at the positions nearest the `views` stations (PREFIX_view_S.svg, .png).
pub(super) fn draw_views(
    r: &TraverseReport,
    drawing: &Drawing<'_>,
    terrain: &Terrain,
    views: &[(&str, f64)],
    prefix: &std::path::Path,
    force: bool,
) -> Result<()> {
    for &(item, s) in views {
        let Some(p) = r
            .positions
            .iter()
            .filter(|p| !p.contacts.is_empty())
            .min_by(|a, b| (a.s - s).abs().total_cmp(&(b.s - s).abs()))
        else {
            return Err(miette!("no placed position to draw at s = {s}"));
        };
        let sample = drawing.view(r, p, terrain);
        let targets = view_targets(prefix, item);
        crate::files::write_all(&targets, force, |_, tmp| {
            crate::plot::render_view(&sample, tmp)
        })
        .map_err(crate::files::output_error)?;
    }
    Ok(())
}

/// Largest number of frames of an animation: longer sweeps are subsampled.
const MAX_FRAMES: usize = 200;
/// Animations of more frames than this show a progress bar (on a terminal).
const PROGRESS_FROM: usize = 20;

/// An animated GIF of the whole traversal (every placed position, at most [`MAX_FRAMES`]).
pub(super) fn animate(
    r: &TraverseReport,
    drawing: &Drawing<'_>,
    terrain: &Terrain,
    file: &std::path::Path,
    force: bool,
) -> Result<()> {
    let placed: Vec<&PositionReport> = r
        .positions
        .iter()
        .filter(|p| !p.contacts.is_empty())
        .collect();
    if placed.is_empty() {
        return Err(miette!("no placed position to animate"));
    }
    let every = placed.len().div_ceil(MAX_FRAMES);
    let frames: Vec<ViewSample> = placed
        .iter()
        .step_by(every)
        .map(|p| drawing.view(r, p, terrain))
        .collect();
    // indicatif draws nothing where stderr is not a terminal.
    let bar = (frames.len() > PROGRESS_FROM).then(|| {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(frames.len() as u64),
            indicatif::ProgressDrawTarget::stderr(),
        );
        bar.set_message("frames");
        bar
    });
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let written = crate::files::write_all(&[file.to_path_buf()], force, |_, tmp| {
        crate::plot::render_animation(&frames, tmp, 80, &tick)
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    written.map_err(crate::files::output_error)
}
