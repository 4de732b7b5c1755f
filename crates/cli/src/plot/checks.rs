//! The pictures checked by their SVG geometry: every polyline inside its chart's frame (or in
//! the legend strip), curves shown whole, clipped ones named, event lines at the feature,
//! hidden curves marked, ends marked with their reasons, part outlines closed and without
//! reversals, wheels round.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::svg::{Px, Svg, bounds, inside, turns};
use super::tests::out;
use super::view::{FORCE, PART, WHEEL};
use super::*;

fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Renders to SVG and parses it.
fn svg_of(name: &str, render: impl FnOnce(&Path) -> Result<(), String>) -> Svg {
    let path = out(&format!(
        "quasistatic_check_{name}_{}.svg",
        std::process::id()
    ));
    assert_eq!(render(&path), Ok(()));
    let svg = Svg::read(&path);
    std::fs::remove_file(&path).ok();
    svg
}

/// Every polyline is inside one of the frames (2 pixels of slack, for rounding and the
/// markers' strokes), or wholly below them all (the legend strip).
fn assert_polylines_framed(svg: &Svg) {
    let frames = svg.frames(&hex(FRAME));
    assert!(!frames.is_empty(), "no frame drawn");
    let bottom = frames.iter().map(|f| f.3).fold(0.0, f64::max);
    for p in svg.all("polyline").map(|e| e.points()) {
        let framed = frames.iter().any(|f| inside(&p, *f, 6.0));
        let legend = bounds(&p).1 > bottom + 20.0;
        assert!(framed || legend, "a polyline outside every frame: {p:?}");
    }
}

fn curve(name: &str, values: &[Option<f64>]) -> Curve {
    let points = values
        .iter()
        .enumerate()
        .map(|(i, v)| (i as f64 * 0.1, *v))
        .collect();
    Curve::new(name, points, |_| None)
}

fn path_sample(curves: Vec<Curve>) -> PathSample {
    PathSample {
        title: "check".into(),
        x_label: "station s [m]".into(),
        y_label: "required friction".into(),
        curves,
        events: Vec::new(),
        profile: Vec::new(),
        features: Vec::new(),
    }
}

/// The topmost pixel row of the polylines stroked in `colour` within `frame`.
fn top_of(svg: &Svg, colour: RGBColor, frame: (f64, f64, f64, f64)) -> f64 {
    svg.polylines(&hex(colour))
        .iter()
        .filter(|p| inside(p, frame, 1.0))
        .map(|p| bounds(p).1)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn plot_path_shows_every_curve_whole() {
    // Equal torques peaking at 1.42 over an exact optimum of 0.45: nothing cut, no flat top.
    let exact = curve("exact", &[Some(0.1), Some(0.45), Some(0.2), Some(0.1)]);
    let equal = curve(
        "equal_torques",
        &[Some(0.2), Some(1.42), Some(0.3), Some(0.2)],
    );
    let svg = svg_of("whole", |p| {
        render_path(&path_sample(vec![exact, equal]), p)
    });
    assert_polylines_framed(&svg);
    let frame = svg.frames(&hex(FRAME))[0];
    let top = top_of(&svg, viridis(0.5), frame);
    assert!(
        top > frame.1 + 2.0,
        "the peak is on the frame's top edge: {top} vs {frame:?}"
    );
    assert!(
        svg.texts()
            .iter()
            .any(|t| t.contains("equal_torques: peak 1.420"))
    );
}

#[test]
fn plot_path_breaks_its_axis_for_a_rover_that_needs_far_more() {
    let curves = vec![
        curve("Shrimp", &[Some(0.3), Some(0.5), Some(0.5)]),
        curve("RockerBogie", &[Some(0.4), Some(0.9), Some(0.9)]),
        curve("ThreeWheels", &[Some(0.6), Some(128.0), Some(128.0)]),
    ];
    let svg = svg_of("broken", |p| render_path(&path_sample(curves), p));
    assert_polylines_framed(&svg);
    let texts = svg.texts();
    assert!(
        texts.iter().any(|t| t.contains("logarithmic above")),
        "{texts:?}"
    );
    assert!(texts.contains(&"100") && texts.contains(&"ThreeWheels: peak 128.0"));
    // The others keep most of the height: the RockerBogie's peak above its middle.
    let frame = svg.frames(&hex(FRAME))[0];
    let top = top_of(&svg, viridis(1.0 / 3.0), frame);
    assert!(top < 0.5 * (frame.1 + frame.3), "{top} in {frame:?}");
}

#[test]
fn plot_section_names_the_peak_it_cuts() {
    let svg = svg_of("section_cut", |p| render_section(&tests::synthetic(), p));
    assert_polylines_framed(&svg);
    assert!(
        svg.texts().iter().any(|t| t.starts_with("cut at ")),
        "{:?}",
        svg.texts()
    );
}

#[test]
fn plot_events_on_the_terrain_panel_are_at_the_feature() {
    let mut sample = path_sample(vec![curve("exact", &[Some(0.1), Some(0.3), Some(0.1)])]);
    sample.events = vec![0.1];
    sample.features = vec![0.5];
    sample.profile = (0..=100)
        .map(|i| {
            let x = f64::from(i) / 100.0;
            (x, if x < 0.5 { 0.0 } else { 0.1 })
        })
        .collect();
    let svg = svg_of("events", |p| render_path(&sample, p));
    assert_polylines_framed(&svg);
    let frames = svg.frames(&hex(FRAME));
    let (upper, lower) = (frames[0], frames[1]);
    let red = svg.polylines("#C83C3C");
    let on = |f: (f64, f64, f64, f64)| -> Vec<f64> {
        red.iter()
            .filter(|p| inside(p, f, 1.0))
            .map(|p| p[0].0)
            .collect()
    };
    // The curves' panel runs over the path (0 to 0.2), the terrain panel over the terrain (0
    // to 1): the event at its station above, at the step's edge below.
    let expect = |f: (f64, f64, f64, f64), t: f64| f.0 + t * (f.2 - f.0);
    assert_eq!(on(upper).len(), 1);
    assert!(
        (on(upper)[0] - expect(upper, 0.5)).abs() <= 1.5,
        "{:?}",
        on(upper)
    );
    assert_eq!(on(lower).len(), 1);
    assert!(
        (on(lower)[0] - expect(lower, 0.5)).abs() <= 1.5,
        "{:?}",
        on(lower)
    );
}

#[test]
fn plot_a_curve_under_another_gets_markers() {
    let values = [Some(0.2), Some(0.5), Some(0.4), Some(0.3)];
    let curves = vec![curve("exact", &values), curve("paper", &values)];
    let svg = svg_of("hidden", |p| render_path(&path_sample(curves), p));
    let exact = hex(viridis(0.0));
    let markers = svg.all("circle").filter(|c| c.stroke() == exact).count();
    assert!(markers >= 4, "{markers} markers");
    assert!(svg.texts().iter().any(|t| t.contains("mostly under paper")));
    // The one on top is dashed: many short pieces.
    assert!(svg.polylines(&hex(viridis(0.5))).len() > 4);
}

#[test]
fn plot_curve_ends_are_marked_with_their_reason() {
    let points = (0..6)
        .map(|i| {
            (
                f64::from(i) * 0.05,
                (i < 4).then_some(0.3 + 0.1 * f64::from(i)),
            )
        })
        .collect();
    let failing = Curve::new("equal_torques", points, |i| {
        (i == 4).then(|| "motor torque over its limit".to_string())
    });
    assert_eq!(failing.ends.len(), 1);
    let svg = svg_of("ends", |p| render_path(&path_sample(vec![failing]), p));
    assert_polylines_framed(&svg);
    assert!(
        svg.texts()
            .contains(&"equal_torques ends at 0.2: motor torque over its limit"),
        "{:?}",
        svg.texts()
    );
    // The cross: two strokes of three pixels in the curve's colour, in the chart, at the end.
    let frame = svg.frames(&hex(FRAME))[0];
    let strokes: Vec<&super::svg::Element> = svg
        .all("polyline")
        .filter(|e| e.attr("stroke-width") == Some("3") && inside(&e.points(), frame, 6.0))
        .collect();
    assert_eq!(strokes.len(), 2, "{strokes:?}");
    let x = bounds(&strokes[0].points());
    let end_x = frame.0 + (0.2 / 0.25) * (frame.2 - frame.0);
    assert!((0.5 * (x.0 + x.2) - end_x).abs() <= 1.5, "{x:?} vs {end_x}");
}

/// A Shrimp-like 3-D view: a bogie tilted on a step (a flat triangle seen from the side,
/// the points that made the polylines go back and forth), a link, the body.
fn view_sample() -> ViewSample {
    let wheel = |x: f64, z: f64| ViewWheel {
        centre: (x, z),
        radius: 0.05,
        edge: None,
        lifted: false,
    };
    let side = ViewPanel {
        parts: vec![
            ViewPart {
                points: vec![(0.0, 0.15), (0.1, 0.15), (0.2, 0.15)],
                far: false,
            },
            ViewPart {
                points: vec![(0.1, 0.15), (0.0, 0.05), (0.2, 0.151), (0.2, 0.151)],
                far: true,
            },
            ViewPart {
                points: vec![(-0.2, 0.05), (0.3, 0.25), (0.1, 0.15), (-0.05, 0.2)],
                far: false,
            },
        ],
        wheels: vec![wheel(0.0, 0.05), wheel(0.2, 0.15), wheel(-0.2, 0.05)],
        forces: vec![((0.0, 0.0), (0.0, 20.0)), ((0.2, 0.1), (-3.0, 15.0))],
        ground: vec![vec![(-0.4, 0.0), (0.15, 0.0), (0.15, 0.1), (0.5, 0.1)]],
        far_ground: Vec::new(),
    };
    let front = ViewPanel {
        parts: vec![ViewPart {
            points: vec![(-0.15, 0.15), (0.15, 0.15), (0.0, 0.2)],
            far: false,
        }],
        wheels: vec![ViewWheel {
            centre: (0.15, 0.05),
            radius: 0.05,
            edge: Some((0.1, 1.0)),
            lifted: false,
        }],
        forces: vec![((0.15, 0.0), (2.0, 20.0))],
        ground: vec![vec![(0.05, 0.0), (0.25, 0.0)]],
        far_ground: Vec::new(),
    };
    ViewSample {
        title: "Shrimp at s = 0.5 m".into(),
        side,
        front: Some(front),
    }
}

/// The outlines are closed and turn by less than 90 degrees anywhere (a reversal is 180).
fn assert_outlines_clean(points: &[Vec<Px>]) {
    assert!(!points.is_empty());
    for p in points {
        assert_eq!(p.first(), p.last(), "an outline not closed: {p:?}");
        let worst = turns(p).into_iter().fold(0.0, f64::max);
        assert!(
            worst < 90.0,
            "an outline turns back by {worst} degrees: {p:?}"
        );
    }
}

#[test]
fn plot_view_outlines_are_closed_without_reversals_and_wheels_round() {
    let sample = view_sample();
    let svg = svg_of("view", |p| render_view(&sample, p));
    assert_polylines_framed(&svg);
    assert_eq!(svg.frames(&hex(FRAME)).len(), 2, "side and front views");
    assert_outlines_clean(&svg.polylines(&hex(PART)));
    assert_outlines_clean(&svg.polylines(&hex(view::FAR_PART)));
    let wheels = svg.polylines(&hex(WHEEL));
    assert_eq!(wheels.len(), 4);
    // Round: as wide as high (within a pixel's rounding), and all of one size.
    let circles: Vec<(f64, f64)> = wheels
        .iter()
        .map(|p| bounds(p))
        .map(|b| (b.2 - b.0, b.3 - b.1))
        .filter(|(w, h)| (w - h).abs() <= 2.0)
        .collect();
    assert_eq!(circles.len(), 3, "{wheels:?}");
    assert!(circles.iter().all(|c| (c.0 - circles[0].0).abs() <= 2.0));
    assert!(!svg.polylines(&hex(FORCE)).is_empty());
}

#[test]
fn plot_animation_frames_share_one_scale_and_stay_round() {
    let mut frames = vec![view_sample(), view_sample()];
    // The second frame further on: a wider union of the boxes, the wheels still round.
    for part in &mut frames[1].side.parts {
        for p in &mut part.points {
            p.0 += 0.6;
        }
    }
    for w in &mut frames[1].side.wheels {
        w.centre.0 += 0.6;
    }
    let views = view::common_views(&frames).unwrap();
    for (k, v) in views.iter().enumerate() {
        let svg = svg_of(&format!("frame{k}"), |p| render_to(v, p));
        assert_polylines_framed(&svg);
        assert_outlines_clean(&svg.polylines(&hex(PART)));
        let sizes: Vec<(f64, f64)> = svg
            .polylines(&hex(WHEEL))
            .iter()
            .map(|p| bounds(p))
            .map(|b| (b.2 - b.0, b.3 - b.1))
            .collect();
        assert!(
            sizes.iter().filter(|(w, h)| (w - h).abs() <= 2.0).count() == 3,
            "{sizes:?}"
        );
    }
    let gif = out(&format!("quasistatic_check_{}.gif", std::process::id()));
    std::fs::File::create(&gif).unwrap();
    let ticks = std::sync::atomic::AtomicUsize::new(0);
    let tick = || {
        ticks.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    assert_eq!(render_animation(&frames, &gif, 80, &tick), Ok(()));
    assert_eq!(ticks.into_inner(), 2);
    let mut decoder = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    let mut count = 0;
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert_eq!(f.delay, 8);
        count += 1;
    }
    assert_eq!(count, 2);
    std::fs::remove_file(&gif).ok();
}

#[test]
fn svg_reader_finds_polylines_texts_and_frames() {
    let svg = Svg::parse(
        r##"<svg width="800" height="600" viewBox="0 0 800 600" xmlns="http://www.w3.org/2000/svg">
<rect x="10" y="20" width="100" height="50" opacity="1" fill="none" stroke="#5A5A5A"/>
<polyline fill="none" opacity="1" stroke="#282828" stroke-width="3" points="1,2 3,4 5,2 "/>
<text x="5" y="6" dy="0.5ex" font-size="12">a &amp; b</text>
</svg>"##,
    );
    assert_eq!(svg.size, (800.0, 600.0));
    assert_eq!(
        svg.polylines("#282828"),
        vec![vec![(1.0, 2.0), (3.0, 4.0), (5.0, 2.0)]]
    );
    assert_eq!(svg.texts(), vec!["a & b"]);
    assert_eq!(svg.frames("#5a5a5a"), vec![(10.0, 20.0, 110.0, 70.0)]);
    let t = turns(&[(0.0, 0.0), (1.0, 0.0), (0.0, 0.0)]);
    assert!((t[0] - 180.0).abs() < 1e-9);
}
