//! Car colours in a replay: by outcome, or by TraCo's coordinator order z_i.

use crate::env::api::Outcome;
use crate::traci::Color;

/// What the colour of a car shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ColorBy {
    /// Live cars blue; success green, crash red, out of road orange, toll violation
    /// magenta, horizon / simulator lost grey (finished cars keep the colour while they
    /// stand; successful ones leave SUMO at once).
    #[default]
    Outcome,
    /// TraCo: the order z_i the coordinator gave the car, first three dimensions as RGB
    /// (each squashed by `0.5 + 0.5 tanh(z)`). Other algorithms have no order: outcome
    /// colours are used, with a note. Finished cars still get their outcome colour.
    Order,
}

/// A live car (outcome colouring).
pub const LIVE: Color = Color {
    r: 40,
    g: 90,
    b: 230,
    a: 255,
};

/// The colour of a finished car.
pub fn outcome_color(o: Outcome) -> Color {
    let (r, g, b) = match o {
        Outcome::Success => (30, 200, 60),
        Outcome::Crash => (230, 30, 30),
        Outcome::OutOfRoad => (255, 150, 0),
        Outcome::TollViolation => (220, 0, 220),
        Outcome::Horizon | Outcome::SimulatorLost => (150, 150, 150),
    };
    Color { r, g, b, a: 255 }
}

/// The colour of an order z (TraCo): dims 0, 1, 2 -> R, G, B through `0.5 + 0.5 tanh`;
/// missing dimensions count as 0 (mid grey). `None` for an empty z (no coordinator).
pub fn order_color(z: &[f32]) -> Option<Color> {
    if z.is_empty() {
        return None;
    }
    let c = |i: usize| {
        let v = z.get(i).copied().unwrap_or(0.0);
        let v = if v.is_finite() { v } else { 0.0 };
        (255.0 * (0.5 + 0.5 * v.tanh())).round().clamp(0.0, 255.0) as u8
    };
    Some(Color {
        r: c(0),
        g: c(1),
        b: c(2),
        a: 255,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_map_monotonically_into_rgb() {
        assert_eq!(order_color(&[]), None);
        let mid = order_color(&[0.0, 0.0, 0.0]).unwrap();
        assert_eq!((mid.r, mid.g, mid.b), (128, 128, 128));
        let c = order_color(&[5.0, -5.0]).unwrap();
        assert!(c.r > 250 && c.g < 5 && c.b == 128, "{c:?}");
        let lo = order_color(&[0.2]).unwrap().r;
        let hi = order_color(&[0.4]).unwrap().r;
        assert!(hi > lo);
        assert_eq!(order_color(&[f32::NAN]).unwrap().r, 128);
    }

    #[test]
    fn outcomes_have_distinct_colours() {
        let all = [
            Outcome::Success,
            Outcome::Crash,
            Outcome::OutOfRoad,
            Outcome::TollViolation,
            Outcome::Horizon,
        ];
        let mut seen: Vec<Color> = all.iter().map(|&o| outcome_color(o)).collect();
        seen.push(LIVE);
        for i in 0..seen.len() {
            for j in i + 1..seen.len() {
                assert_ne!(seen[i], seen[j]);
            }
        }
    }
}
