//! The FMU's icon (`model.png`, FMI 2.0 section 2.2.1) as vector shapes in a unit square:
//! the vehicle drawn from its own Myring hull (paper Table 6) and fins, the autopilot as a
//! block with its ports, the mission as the vehicle on its lawnmower survey. The packager
//! rasterises the shapes (y grows downwards, as on screen).

use crate::hull::{fin_outline, Myring, REMUS};

/// An sRGB colour with alpha.
pub type Rgba = [u8; 4];

/// One filled or stroked shape, coordinates in [0, 1] x [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A closed polygon, filled, with an optional outline (colour, width).
    Polygon {
        points: Vec<(f64, f64)>,
        fill: Rgba,
        outline: Option<(Rgba, f64)>,
    },
    /// An open polyline of the given colour and width.
    Line {
        points: Vec<(f64, f64)>,
        colour: Rgba,
        width: f64,
    },
}

const HULL: Rgba = [242, 194, 48, 255];
const DARK: Rgba = [51, 51, 51, 255];
const FIN: Rgba = [85, 85, 85, 255];
const BLUE: Rgba = [31, 79, 168, 255];
const PALE: Rgba = [228, 236, 250, 255];
const PATH: Rgba = [192, 57, 43, 255];

/// The hull's side view with its fins, nose to the right, fitted into the box (x0, y0, width).
fn vehicle(h: &Myring, x0: f64, yc: f64, width: f64) -> Vec<Shape> {
    let s = width / h.length();
    let map = |(xi, r): (f64, f64)| (x0 + width - xi * s, yc + r * s);
    let outline = h.outline(80);
    let mut points: Vec<(f64, f64)> = outline.iter().map(|&(xi, r)| map((xi, -r))).collect();
    points.extend(outline.iter().rev().map(|&(xi, r)| map((xi, r))));
    let fin = fin_outline(h);
    let upper: Vec<(f64, f64)> = fin.iter().map(|&(xi, r)| map((xi, -r))).collect();
    let lower: Vec<(f64, f64)> = fin.iter().map(|&(xi, r)| map((xi, r))).collect();
    // The propeller: a thin disc behind the tail tip.
    let tip = h.length();
    let prop_r = 0.05;
    let prop = vec![
        map((tip, -prop_r)),
        map((tip + 0.015, -prop_r)),
        map((tip + 0.015, prop_r)),
        map((tip, prop_r)),
    ];
    vec![
        Shape::Polygon {
            points: upper,
            fill: FIN,
            outline: None,
        },
        Shape::Polygon {
            points: lower,
            fill: FIN,
            outline: None,
        },
        Shape::Polygon {
            points: prop,
            fill: DARK,
            outline: None,
        },
        Shape::Polygon {
            points,
            fill: HULL,
            outline: Some((DARK, 0.006)),
        },
    ]
}

fn rect(x: f64, y: f64, w: f64, h: f64) -> Vec<(f64, f64)> {
    vec![(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
}

fn arrow(x0: f64, x1: f64, y: f64) -> Vec<Shape> {
    let head = 0.035;
    vec![
        Shape::Line {
            points: vec![(x0, y), (x1 - head, y)],
            colour: BLUE,
            width: 0.018,
        },
        Shape::Polygon {
            points: vec![
                (x1 - head, y - head * 0.7),
                (x1, y),
                (x1 - head, y + head * 0.7),
            ],
            fill: BLUE,
            outline: None,
        },
    ]
}

/// The icon of `model_identifier` (an empty list: no icon).
pub fn icon_shapes(model_identifier: &str) -> Vec<Shape> {
    match model_identifier {
        "AUVPlant" => vehicle(&REMUS, 0.04, 0.5, 0.92),
        "AUVAutopilot" => {
            let mut s = vec![Shape::Polygon {
                points: rect(0.2, 0.18, 0.6, 0.64),
                fill: PALE,
                outline: Some((BLUE, 0.014)),
            }];
            for y in [0.3, 0.43, 0.57, 0.7] {
                s.extend(arrow(0.02, 0.2, y));
                s.extend(arrow(0.8, 0.98, y));
            }
            s.extend(vehicle(&REMUS, 0.26, 0.5, 0.48));
            s
        }
        "AUVMission" => {
            // Two lawnmower legs with their turn, and the vehicle on the first leg.
            let (left, right, r) = (0.2, 0.78, 0.14);
            let mut path = vec![(left, 0.2), (right, 0.2)];
            for k in 0..=16 {
                let a = std::f64::consts::PI * (f64::from(k) / 16.0 - 0.5);
                path.push((right + r * a.cos(), 0.2 + r + r * a.sin()));
            }
            path.push((left, 0.2 + 2.0 * r));
            for k in 0..=16 {
                let a = std::f64::consts::PI * (f64::from(k) / 16.0 - 0.5);
                path.push((left - r * a.cos(), 0.2 + 3.0 * r + r * a.sin()));
            }
            path.push((right, 0.2 + 4.0 * r));
            let mut s = vec![Shape::Line {
                points: path,
                colour: PATH,
                width: 0.02,
            }];
            s.extend(vehicle(&REMUS, 0.3, 0.2 + 4.0 * r, 0.42));
            s
        }
        "Trivial" => {
            let curve: Vec<(f64, f64)> = (0..=40)
                .map(|k| {
                    let t = f64::from(k) / 40.0;
                    (0.1 + 0.8 * t, 0.85 - 0.7 * (1.0 - (-4.0 * t).exp()))
                })
                .collect();
            vec![
                Shape::Line {
                    points: vec![(0.1, 0.1), (0.1, 0.9), (0.92, 0.9)],
                    colour: DARK,
                    width: 0.015,
                },
                Shape::Line {
                    points: curve,
                    colour: BLUE,
                    width: 0.03,
                },
            ]
        }
        _ => vec![],
    }
}
