//! Pictures of a scenario: lanes, junctions, spawn slots, destinations and special zones
//! (toll block, booths, parking spaces), rendered with plotters.

use std::path::Path;

use plotters::prelude::*;

use super::error::ScenarioError;
use super::geometry::{widen, OrientedRect, Point};
use super::{Network, Scenario};

/// The ground colour around the roads.
pub const BACKGROUND: RGBColor = RGBColor(232, 238, 226);
const ASPHALT: RGBColor = RGBColor(88, 88, 92);
const CLOSED_LANE: RGBColor = RGBColor(150, 150, 150);
const LANE_LINE: RGBColor = RGBColor(200, 200, 200);
const SPAWN: RGBColor = RGBColor(40, 170, 70);
const DESTINATION: RGBColor = RGBColor(50, 110, 230);
const TOLL: RGBColor = RGBColor(250, 200, 0);
const BOOTH: RGBColor = RGBColor(210, 30, 30);
const SPACE: RGBColor = RGBColor(255, 255, 255);

/// Height of the title and legend strip, pixels.
const HEADER: u32 = 36;
const PADDING: u32 = 16;

/// Maps network coordinates to pixels (y up in the net, down in the picture).
struct View {
    min: Point,
    max_y: f64,
    scale: f64,
}

impl View {
    fn px(&self, p: Point) -> (i32, i32) {
        (
            (PADDING as f64 + (p.x - self.min.x) * self.scale).round() as i32,
            ((PADDING + HEADER) as f64 + (self.max_y - p.y) * self.scale).round() as i32,
        )
    }
    fn poly(&self, pts: &[Point]) -> Vec<(i32, i32)> {
        pts.iter().map(|p| self.px(*p)).collect()
    }
}

/// The picture size for a scenario drawn `width` pixels wide.
pub fn picture_size(scenario: &Scenario, width: u32) -> Option<(u32, u32)> {
    let (lo, hi) = scenario.network.bounds()?;
    let scale = (width.saturating_sub(2 * PADDING)) as f64 / (hi.x - lo.x).max(1.0);
    let h = ((hi.y - lo.y) * scale).ceil() as u32 + 2 * PADDING + HEADER;
    Some((width, h.max(HEADER + 2 * PADDING + 10)))
}

/// Renders into an RGB buffer (3 bytes per pixel, row by row) of `picture_size`.
pub fn render_rgb(scenario: &Scenario, width: u32) -> Result<(Vec<u8>, u32, u32), ScenarioError> {
    let path = scenario.network.path.clone();
    let fail = |m: String| ScenarioError::Draw {
        path: path.clone(),
        message: m,
    };
    let (w, h) =
        picture_size(scenario, width).ok_or_else(|| fail("the network has no geometry".into()))?;
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        paint(&area, scenario, width).map_err(|e| fail(e.to_string()))?;
        area.present().map_err(|e| fail(e.to_string()))?;
    }
    Ok((buf, w, h))
}

/// Draws a scenario to a PNG file `width` pixels wide.
pub fn draw_png(scenario: &Scenario, out: &Path, width: u32) -> Result<(), ScenarioError> {
    let fail = |m: String| ScenarioError::Draw {
        path: out.to_owned(),
        message: m,
    };
    let (w, h) =
        picture_size(scenario, width).ok_or_else(|| fail("the network has no geometry".into()))?;
    let area = BitMapBackend::new(out, (w, h)).into_drawing_area();
    paint(&area, scenario, width).map_err(|e| fail(e.to_string()))?;
    area.present().map_err(|e| fail(e.to_string()))
}

/// Draws a network's junctions, lanes (closed ones grey) and road lane borders onto any
/// plotters area, mapping net coordinates to pixels with `px`. Shared with the FCD
/// pictures, which draw trajectories over it.
pub fn paint_network<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    net: &Network,
    px: impl Fn(Point) -> (i32, i32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let poly = |pts: &[Point]| -> Vec<(i32, i32)> { pts.iter().map(|p| px(*p)).collect() };
    for j in net.junctions.iter().filter(|j| j.shape.len() >= 3) {
        area.draw(&Polygon::new(poly(&j.shape), ASPHALT.filled()))?;
    }
    for edge in &net.edges {
        for lane in &edge.lanes {
            let outline = widen(&lane.shape, lane.width);
            if outline.is_empty() {
                continue;
            }
            let colour = if lane.allows_cars() {
                ASPHALT
            } else {
                CLOSED_LANE
            };
            area.draw(&Polygon::new(poly(&outline), colour.filled()))?;
        }
    }
    // Lane borders of roads only; junction internals would clutter.
    for lane in net.normal_edges().flat_map(|e| e.lanes.iter()) {
        let mut outline = poly(&widen(&lane.shape, lane.width));
        if let Some(first) = outline.first().copied() {
            outline.push(first);
            area.draw(&PathElement::new(outline, LANE_LINE.stroke_width(1)))?;
        }
    }
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

fn paint(area: &Area, scenario: &Scenario, width: u32) -> DrawResult {
    let Some((lo, hi)) = scenario.network.bounds() else {
        return Ok(());
    };
    let view = View {
        min: lo,
        max_y: hi.y,
        scale: (width.saturating_sub(2 * PADDING)) as f64 / (hi.x - lo.x).max(1.0),
    };
    area.fill(&BACKGROUND)?;
    let net = &scenario.network;
    paint_network(area, net, |p| view.px(p))?;
    let rect = |r: &OrientedRect| {
        let c = r.corners();
        view.poly(&[c[0], c[1], c[2], c[3]])
    };
    let outline = |r: &OrientedRect| {
        let mut p = rect(r);
        p.push(p[0]);
        p
    };
    let destinations: std::collections::BTreeSet<&str> =
        scenario.routes().map(|(_, d)| d.edge.as_str()).collect();
    for id in destinations {
        for lane in net.edge(id).into_iter().flat_map(|e| e.lanes.iter()) {
            let poly = view.poly(&widen(&lane.shape, lane.width));
            area.draw(&Polygon::new(poly, DESTINATION.mix(0.55).filled()))?;
        }
    }
    if let Some(toll) = &scenario.toll {
        for a in &toll.areas {
            area.draw(&Polygon::new(rect(a), TOLL.mix(0.35).filled()))?;
            area.draw(&PathElement::new(outline(a), TOLL.stroke_width(3)))?;
        }
    }
    for o in &scenario.obstacles {
        area.draw(&Polygon::new(rect(&o.rect), BOOTH.filled()))?;
    }
    for p in &scenario.parking_spaces {
        area.draw(&PathElement::new(outline(&p.rect), SPACE.stroke_width(2)))?;
    }
    for slot in scenario.spawn_roads.iter().flat_map(|r| r.slots.iter()) {
        let shrunk = OrientedRect {
            length: slot.rect.length - 0.6,
            width: slot.rect.width - 0.6,
            ..slot.rect
        };
        area.draw(&Polygon::new(rect(&shrunk), SPAWN.mix(0.45).filled()))?;
        area.draw(&PathElement::new(outline(&shrunk), SPAWN.stroke_width(1)))?;
    }
    header(area, scenario);
    Ok(())
}

/// Title and legend. Text needs a system font; without one the picture is still drawn.
fn header(area: &Area, scenario: &Scenario) {
    let title = format!(
        "{}: {} agents, {} spawn slots",
        scenario.kind.name(),
        scenario.agents,
        scenario.slot_count()
    );
    let font = ("sans-serif", 18).into_font().color(&BLACK);
    let _ = area.draw_text(&title, &font, (PADDING as i32, 10));
    let mut x = PADDING as i32 + 330;
    let small = ("sans-serif", 15).into_font().color(&BLACK);
    for (label, colour) in [
        ("spawn slot", SPAWN),
        ("destination", DESTINATION),
        ("toll block", TOLL),
        ("booth", BOOTH),
        ("closed lane", CLOSED_LANE),
    ] {
        let _ = area.draw(&Rectangle::new([(x, 12), (x + 14, 26)], colour.filled()));
        let _ = area.draw_text(label, &small, (x + 18, 11));
        x += 115;
    }
}
