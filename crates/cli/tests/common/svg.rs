//! A small reader of the SVG that plotters writes, for tests that check a picture by its
//! geometry: its polylines, polygons, rectangles, circles and texts, with their attributes.
//! Shared by the command-line tests (`mod common`) and the unit tests of `src/plot`.

#![allow(dead_code)]

/// A point in pixels.
pub type Px = (f64, f64);

/// One element: its tag, attributes and text content.
#[derive(Debug, Clone, Default)]
pub struct Element {
    /// `polyline`, `polygon`, `rect`, `circle`, `line`, `text`, ...
    pub tag: String,
    /// Attributes in their order.
    pub attrs: Vec<(String, String)>,
    /// The text of a `text` element, entities decoded.
    pub text: String,
}

impl Element {
    /// The attribute `key`.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The attribute `key` as a number.
    pub fn num(&self, key: &str) -> Option<f64> {
        self.attr(key).and_then(|v| v.trim().parse().ok())
    }

    /// The stroke colour, upper case (`#282828`), or `none`.
    pub fn stroke(&self) -> String {
        self.attr("stroke").unwrap_or("none").to_ascii_uppercase()
    }

    /// The fill colour, upper case, or `none`.
    pub fn fill(&self) -> String {
        self.attr("fill").unwrap_or("none").to_ascii_uppercase()
    }

    /// The points of a polyline or polygon.
    pub fn points(&self) -> Vec<Px> {
        self.attr("points")
            .unwrap_or("")
            .split_whitespace()
            .filter_map(|p| {
                let (x, y) = p.split_once(',')?;
                Some((x.parse().ok()?, y.parse().ok()?))
            })
            .collect()
    }
}

/// A parsed picture.
#[derive(Debug, Clone, Default)]
pub struct Svg {
    /// Width and height in pixels.
    pub size: (f64, f64),
    /// Every element below the root, in document order.
    pub elements: Vec<Element>,
}

fn decode(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

/// The attributes of a tag's inside (`name a="1" b="2"`).
fn attributes(inside: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = inside;
    while let Some(eq) = rest.find("=\"") {
        let key = rest[..eq]
            .trim()
            .rsplit(' ')
            .next()
            .unwrap_or("")
            .to_string();
        let after = &rest[eq + 2..];
        let Some(end) = after.find('"') else { break };
        out.push((key, decode(&after[..end])));
        rest = &after[end + 1..];
    }
    out
}

impl Svg {
    /// Parses the SVG text `text` (plotters' output: one element per tag, no nesting but
    /// the root's).
    pub fn parse(text: &str) -> Svg {
        let mut svg = Svg::default();
        let mut rest = text;
        while let Some(open) = rest.find('<') {
            let after = &rest[open + 1..];
            let Some(close) = after.find('>') else { break };
            let inside = after[..close].trim_end_matches('/');
            let tag: String = inside
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric())
                .collect();
            rest = &after[close + 1..];
            if tag.is_empty() {
                continue;
            }
            let attrs = attributes(&inside[tag.len()..]);
            if tag == "svg" {
                let e = Element {
                    tag,
                    attrs,
                    text: String::new(),
                };
                svg.size = (
                    e.num("width").unwrap_or(0.0),
                    e.num("height").unwrap_or(0.0),
                );
                continue;
            }
            let mut text = String::new();
            if let Some(end) = rest.find("</text>").filter(|_| tag == "text") {
                text = decode(rest[..end].trim());
                rest = &rest[end + 7..];
            }
            svg.elements.push(Element { tag, attrs, text });
        }
        svg
    }

    /// Reads and parses the file `path`.
    pub fn read(path: &std::path::Path) -> Svg {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        Svg::parse(&text)
    }

    /// The elements with tag `tag`.
    pub fn all<'a>(&'a self, tag: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.elements.iter().filter(move |e| e.tag == tag)
    }

    /// The points of every polyline stroked in `colour` (`#RRGGBB`).
    pub fn polylines(&self, colour: &str) -> Vec<Vec<Px>> {
        let colour = colour.to_ascii_uppercase();
        self.all("polyline")
            .filter(|e| e.stroke() == colour)
            .map(Element::points)
            .collect()
    }

    /// The text of every `text` element.
    pub fn texts(&self) -> Vec<&str> {
        self.all("text").map(|e| e.text.as_str()).collect()
    }

    /// The rectangles stroked (not filled) in `colour`, as `(left, top, right, bottom)`.
    pub fn frames(&self, colour: &str) -> Vec<(f64, f64, f64, f64)> {
        let colour = colour.to_ascii_uppercase();
        self.all("rect")
            .filter(|e| e.stroke() == colour && e.fill() == "NONE")
            .filter_map(|e| {
                let (x, y) = (e.num("x")?, e.num("y")?);
                Some((x, y, x + e.num("width")?, y + e.num("height")?))
            })
            .collect()
    }
}

/// The bounding box `(left, top, right, bottom)` of `points`.
pub fn bounds(points: &[Px]) -> (f64, f64, f64, f64) {
    points.iter().fold(
        (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ),
        |(l, t, r, b), &(x, y)| (l.min(x), t.min(y), r.max(x), b.max(y)),
    )
}

/// Whether every point of `points` is inside `frame`, `slack` pixels allowed.
pub fn inside(points: &[Px], frame: (f64, f64, f64, f64), slack: f64) -> bool {
    let (l, t, r, b) = bounds(points);
    l >= frame.0 - slack && t >= frame.1 - slack && r <= frame.2 + slack && b <= frame.3 + slack
}

/// The turns of a polyline at its inner vertices (and, when closed, at the closing vertex), in
/// degrees: 0 straight on, 180 a reversal. Repeated points are skipped.
pub fn turns(points: &[Px]) -> Vec<f64> {
    let mut p: Vec<Px> = points.to_vec();
    p.dedup();
    let closed = p.len() > 3 && p.first() == p.last();
    if closed {
        p.pop();
    }
    let n = p.len();
    let inner: Vec<usize> = if closed {
        (0..n).collect()
    } else {
        (1..n.saturating_sub(1)).collect()
    };
    inner
        .into_iter()
        .map(|i| {
            let a = p[(i + n - 1) % n];
            let (b, c) = (p[i], p[(i + 1) % n]);
            let (u, v) = ((b.0 - a.0, b.1 - a.1), (c.0 - b.0, c.1 - b.1));
            let cos = (u.0 * v.0 + u.1 * v.1) / (u.0.hypot(u.1) * v.0.hypot(v.1));
            cos.clamp(-1.0, 1.0).acos().to_degrees()
        })
        .collect()
}
