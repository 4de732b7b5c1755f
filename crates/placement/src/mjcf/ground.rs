//! The ground of an MJCF export: a terrain rebuilt as MuJoCo geometry (a plane, boxes whose top
//! faces are the segments of an extruded profile, a height field), or a tilted plane.

use super::{Ground, MjcfError, vec3};
use nalgebra::Vector3;
use quasistatic_terrain::Surface;
use std::collections::BTreeMap;
use std::fmt::Write;

/// How far an unbounded profile, or a feature's lateral range, is extended, m.
const EXTENT: f64 = 50.0;

/// How far the boxes reach below the lowest surface, m.
const DEPTH: f64 = 0.1;

/// Segments of a sine bump rebuilt as a polyline.
const SINE_SEGMENTS: usize = 64;

/// The worldbody geometry and the assets of a ground.
pub(super) fn geometry(
    ground: &Ground,
    radii: &BTreeMap<String, f64>,
) -> Result<(String, String), MjcfError> {
    let mut xml = String::new();
    let terrain = match ground {
        Ground::Pads(pads) => {
            let _ = writeln!(
                xml,
                "    <!-- the contacts are not on one plane: a pad tangent to each wheel at its contact point -->"
            );
            for (contact, point, normal) in pads {
                let r = radii.get(contact).copied().unwrap_or(0.1);
                let centre = point - normal * (0.05 * r);
                let _ = writeln!(
                    xml,
                    r#"    <geom name="ground:{}" class="ground" type="box" size="{} {} {}" pos="{}" zaxis="{}"/>"#,
                    super::name(contact),
                    super::num(0.3 * r),
                    super::num(0.3 * r),
                    super::num(0.05 * r),
                    vec3(&centre),
                    vec3(normal)
                );
            }
            return Ok((xml, String::new()));
        }
        Ground::Plane { point, normal } => {
            let _ = writeln!(
                xml,
                r#"    <geom name="ground" class="ground" type="plane" size="0 0 1" pos="{}" zaxis="{}"/>"#,
                vec3(point),
                vec3(normal)
            );
            return Ok((xml, String::new()));
        }
        Ground::Terrain(t) => t,
    };
    match terrain.surface() {
        Surface::Plane { height } => {
            plane(&mut xml, height);
            Ok((xml, String::new()))
        }
        Surface::Extruded { xs, zs, bounded, y } => {
            extruded(&mut xml, xs, zs, bounded, y);
            Ok((xml, String::new()))
        }
        Surface::Sine {
            at,
            length,
            amplitude,
            y,
        } => {
            let _ = writeln!(
                xml,
                "    <!-- the sine bump as {SINE_SEGMENTS} flat segments -->"
            );
            let (xs, zs): (Vec<f64>, Vec<f64>) = (0..=SINE_SEGMENTS)
                .map(|i| {
                    let s = i as f64 / SINE_SEGMENTS as f64;
                    let z = 0.5 * amplitude * (1.0 - (std::f64::consts::TAU * s).cos());
                    (at + s * length, z)
                })
                .unzip();
            extruded(&mut xml, &xs, &zs, false, y);
            Ok((xml, String::new()))
        }
        Surface::Grid {
            x0,
            y0,
            dx,
            dy,
            nx,
            ny,
            heights,
        } => Ok(grid(x0, y0, [dx, dy], [nx, ny], heights)),
        _ => Err(MjcfError::TerrainKind {
            terrain: terrain.to_string(),
        }),
    }
}

fn plane(xml: &mut String, height: f64) {
    let _ = writeln!(
        xml,
        r#"    <geom name="ground" class="ground" type="plane" size="0 0 1" pos="0 0 {height}"/>"#
    );
}

/// A box whose top face is the segment `(x0, z0)-(x1, z1)` over `y`, reaching `floor - DEPTH`.
fn segment_box(xml: &mut String, k: usize, [x0, z0, x1, z1]: [f64; 4], y: [f64; 2], floor: f64) {
    let (dx, dz) = (x1 - x0, z1 - z0);
    let length = dx.hypot(dz);
    let u = Vector3::new(dx / length, 0.0, dz / length);
    let n = Vector3::new(-u.z, 0.0, u.x);
    let thickness = (z0.max(z1) - floor) / u.x + DEPTH;
    let (ylo, yhi) = (y[0].max(-EXTENT), y[1].min(EXTENT));
    let mid = Vector3::new(0.5 * (x0 + x1), 0.5 * (ylo + yhi), 0.5 * (z0 + z1));
    let centre = mid - 0.5 * thickness * n;
    let _ = writeln!(
        xml,
        r#"    <geom name="ground:{k}" class="ground" type="box" size="{} {} {}" pos="{}" xyaxes="{} 0 1 0"/>"#,
        0.5 * length,
        0.5 * (yhi - ylo),
        0.5 * thickness,
        vec3(&centre),
        vec3(&u)
    );
}

/// A polyline extruded over `y` (z = 0 outside it): a plane at the lowest level and a box
/// under every segment above it; outside the lateral range, boxes at z = 0 when the plane is
/// lower.
fn extruded(xml: &mut String, xs: &[f64], zs: &[f64], bounded: bool, y: [f64; 2]) {
    let partial = y[0] > f64::NEG_INFINITY || y[1] < f64::INFINITY;
    let lowest = zs.iter().copied().fold(f64::INFINITY, f64::min);
    let floor = if partial { lowest.min(0.0) } else { lowest };
    let mut points: Vec<(f64, f64)> = xs.iter().copied().zip(zs.iter().copied()).collect();
    if !bounded {
        if let (Some(&(x, z)), Some(&(xl, zl))) = (points.first(), points.last()) {
            points.insert(0, (x.min(xl) - EXTENT, z));
            points.push((xl.max(x) + EXTENT, zl));
        }
    } else {
        let _ = writeln!(
            xml,
            "    <!-- the profile is defined for x in [{}, {}] only -->",
            xs.first().copied().unwrap_or(0.0),
            xs.last().copied().unwrap_or(0.0)
        );
    }
    if !bounded {
        plane(xml, floor);
    }
    let mut k = 0;
    for w in points.windows(2) {
        let ((x0, z0), (x1, z1)) = (w[0], w[1]);
        let above = z0.max(z1) > floor + 1e-12 || bounded;
        if x1 > x0 && above {
            segment_box(xml, k, [x0, z0, x1, z1], y, floor);
            k += 1;
        }
    }
    if partial && floor < 0.0 {
        let (x0, x1) = (-EXTENT, EXTENT);
        for side in [[-EXTENT, y[0]], [y[1], EXTENT]] {
            if side[1] > side[0] {
                segment_box(xml, k, [x0, 0.0, x1, 0.0], side, floor);
                k += 1;
            }
        }
    }
}

/// A height map as a MuJoCo height field (triangles, where the model's map is bilinear in
/// each cell: heights agree at the grid points).
fn grid(
    x0: f64,
    y0: f64,
    [dx, dy]: [f64; 2],
    [nx, ny]: [usize; 2],
    heights: &[f64],
) -> (String, String) {
    let lo = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut xml = String::new();
    if !(hi - lo > 1e-12) {
        plane(&mut xml, lo);
        return (xml, String::new());
    }
    let (rx, ry) = (0.5 * dx * (nx - 1) as f64, 0.5 * dy * (ny - 1) as f64);
    let elevation: Vec<String> = heights
        .iter()
        .map(|h| ((h - lo) / (hi - lo)).to_string())
        .collect();
    let assets = format!(
        "    <hfield name=\"terrain\" nrow=\"{ny}\" ncol=\"{nx}\" size=\"{rx} {ry} {} {DEPTH}\" elevation=\"{}\"/>\n",
        hi - lo,
        elevation.join(" ")
    );
    let _ = writeln!(
        xml,
        r#"    <!-- the height map as a height field: triangles, where the model is bilinear in each cell -->
    <geom name="ground" class="ground" type="hfield" hfield="terrain" pos="{} {} {lo}"/>"#,
        x0 + rx,
        y0 + ry
    );
    (xml, assets)
}
