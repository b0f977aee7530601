//! The documentation's drawings as inline SVG (no image files, no fonts beyond the page's):
//! the frames and sign conventions of the vehicle, drawn from its own hull geometry.

use std::fmt::Write as _;

use crate::hull::{fin_outline, Myring, CB_FROM_NOSE, REMUS};

const HULL_FILL: &str = "#f2c230";
const FIN_FILL: &str = "#555";
const AXIS: &str = "#1f4fa8";
const POSITIVE: &str = "#c0392b";

fn defs() -> String {
    format!(
        "<defs>\
         <marker id=\"ax\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" orient=\"auto-start-reverse\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"{AXIS}\"/></marker>\
         <marker id=\"pos\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" orient=\"auto-start-reverse\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"{POSITIVE}\"/></marker>\
         </defs>"
    )
}

fn arrow(
    s: &mut String,
    (x1, y1): (f64, f64),
    (x2, y2): (f64, f64),
    colour: &str,
    label: &str,
    (lx, ly): (f64, f64),
) {
    let marker = if colour == AXIS { "ax" } else { "pos" };
    let _ = write!(
        s,
        "<line x1=\"{x1:.1}\" y1=\"{y1:.1}\" x2=\"{x2:.1}\" y2=\"{y2:.1}\" stroke=\"{colour}\" stroke-width=\"2\" marker-end=\"url(#{marker})\"/>\
         <text x=\"{lx:.1}\" y=\"{ly:.1}\" fill=\"{colour}\">{label}</text>"
    );
}

/// A circular arc arrow around (cx, cy) from angle a0 to a1 (degrees, SVG screen angles).
fn arc(
    s: &mut String,
    (cx, cy): (f64, f64),
    r: f64,
    a0: f64,
    a1: f64,
    label: &str,
    (lx, ly): (f64, f64),
) {
    let p = |a: f64| (cx + r * a.to_radians().cos(), cy + r * a.to_radians().sin());
    let (x0, y0) = p(a0);
    let (x1, y1) = p(a1);
    let sweep = if a1 > a0 { 1 } else { 0 };
    let large = if (a1 - a0).abs() > 180.0 { 1 } else { 0 };
    let _ = write!(
        s,
        "<path d=\"M{x0:.1},{y0:.1} A{r},{r} 0 {large} {sweep} {x1:.1},{y1:.1}\" fill=\"none\" stroke=\"{POSITIVE}\" stroke-width=\"2\" marker-end=\"url(#pos)\"/>\
         <text x=\"{lx:.1}\" y=\"{ly:.1}\" fill=\"{POSITIVE}\">{label}</text>"
    );
}

/// A closed SVG path through outline points (xi aft of the nose, r off the centreline, m):
/// nose at (`x0`, `y0`), `scale` px per m, pointing right, or up when `vertical` (a plan view
/// with north up).
fn outline_path(
    points: impl Iterator<Item = (f64, f64)>,
    scale: f64,
    x0: f64,
    y0: f64,
    vertical: bool,
) -> String {
    let mut d = String::new();
    for (k, (xi, r)) in points.enumerate() {
        let (px, py) = if vertical {
            (x0 + r * scale, y0 + xi * scale)
        } else {
            (x0 - xi * scale, y0 + r * scale)
        };
        let _ = write!(d, "{}{px:.1},{py:.1} ", if k == 0 { "M" } else { "L" });
    }
    d.push('z');
    d
}

/// The hull's outline (both sides of the centreline).
fn hull_path(h: &Myring, scale: f64, x0: f64, y0: f64, vertical: bool) -> String {
    let o = h.outline(120);
    let upper = o.iter().map(|&(xi, r)| (xi, -r));
    let lower = o.iter().rev().map(|&(xi, r)| (xi, r));
    outline_path(upper.chain(lower), scale, x0, y0, vertical)
}

/// A fin's outline, on the positive side of the centreline if `below`.
fn fin_path(h: &Myring, scale: f64, x0: f64, y0: f64, below: bool, vertical: bool) -> String {
    let fin = fin_outline(h);
    let side = fin.iter().map(|&(xi, r)| (xi, if below { r } else { -r }));
    outline_path(side, scale, x0, y0, vertical)
}

/// The vehicle in outline, its two fins of the plane drawn behind the hull.
fn vehicle(s: &mut String, h: &Myring, scale: f64, x0: f64, y0: f64, vertical: bool) {
    for below in [false, true] {
        let _ = write!(
            s,
            "<path d=\"{}\" fill=\"{FIN_FILL}\"/>",
            fin_path(h, scale, x0, y0, below, vertical)
        );
    }
    let _ = write!(
        s,
        "<path d=\"{}\" fill=\"{HULL_FILL}\" stroke=\"#333\"/>",
        hull_path(h, scale, x0, y0, vertical)
    );
}

/// The documentation's frames section: the drawing and the conventions it shows.
pub fn frames_html() -> String {
    let mut h = frames_svg();
    h.push_str(
        "<ul>\n<li><b>Earth frame NED</b>: x north, y east, z down (z is the depth, in m; \
         positive below the surface). Heading ψ is measured from north towards east.</li>\n\
         <li><b>Body frame</b> (SNAME): x<sub>b</sub> forward, y<sub>b</sub> to starboard, \
         z<sub>b</sub> down, origin at the centre of buoyancy 0.611 m aft of the nose. u, v, w \
         are the velocities along these axes; p, q, r the rates about them, positive by the \
         right-hand rule (roll starboard down, pitch nose up, yaw nose to starboard).</li>\n\
         <li><b>Euler angles</b> φ, θ, ψ: zyx (yaw, then pitch, then roll), in rad (tools \
         display deg).</li>\n\
         <li><b>Fins</b>: stern planes 1 (port) and 2 (starboard), rudders 1 (upper) and 2 \
         (lower). A positive stern-plane deflection (trailing edge down) lifts the tail and \
         pitches the nose down, so the vehicle dives; a positive rudder deflection (trailing \
         edge to port) pushes the tail to starboard and turns the vehicle to port. The \
         differential deflection δ<sub>roll</sub> = (δs1 − δs2) + (δr1 − δr2) rolls it \
         starboard down. The propeller speed n_prop is in rpm, positive forward.</li>\n</ul>\n",
    );
    h
}

/// Side view (x_b forward to the left... drawn nose right), plan view and rear view with the
/// axes, the positive rotations and the positive fin deflections.
pub fn frames_svg() -> String {
    let h = REMUS;
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 1000 640\" width=\"1000\" height=\"640\" \
         role=\"img\" aria-label=\"Frames and sign conventions\" font-family=\"sans-serif\" font-size=\"15\">{}",
        defs()
    );
    s.push_str("<rect x=\"0\" y=\"0\" width=\"1000\" height=\"640\" fill=\"white\"/>");

    // --- Side view: nose to the right, z_b down. The nose is at the right end: xi grows to the left.
    let scale = 330.0;
    let nose_x = 560.0;
    let cy = 150.0;
    s.push_str("<text x=\"20\" y=\"28\" font-weight=\"bold\">Side view (from starboard)</text>");
    vehicle(&mut s, &h, scale, nose_x, cy, false);
    let cb = nose_x - CB_FROM_NOSE * scale;
    let _ = write!(s, "<circle cx=\"{cb:.1}\" cy=\"{cy}\" r=\"4\" fill=\"#000\"/><text x=\"{:.1}\" y=\"{:.1}\">CB (origin)</text>", cb - 40.0, cy - 40.0);
    arrow(
        &mut s,
        (cb, cy),
        (cb + 220.0, cy),
        AXIS,
        "x_b (forward, u, X)",
        (cb + 140.0, cy - 12.0),
    );
    arrow(
        &mut s,
        (cb, cy),
        (cb, cy + 110.0),
        AXIS,
        "z_b (down, w, Z)",
        (cb + 8.0, cy + 125.0),
    );
    arc(
        &mut s,
        (cb, cy),
        60.0,
        40.0,
        -40.0,
        "θ, q &gt; 0: nose up",
        (cb + 50.0, cy - 55.0),
    );
    // Stern plane: positive deflection = trailing edge down, force up at the tail, nose down.
    let fin_x = nose_x - (CB_FROM_NOSE + 0.638) * scale;
    let _ = write!(s, "<line x1=\"{:.1}\" y1=\"{cy}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{POSITIVE}\" stroke-width=\"4\"/>", fin_x + 18.0, fin_x - 18.0, cy + 10.0);
    arrow(
        &mut s,
        (fin_x, cy - 20.0),
        (fin_x, cy - 75.0),
        POSITIVE,
        "δs &gt; 0: trailing edge down,",
        (fin_x - 60.0, cy - 105.0),
    );
    let _ = write!(s, "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"{POSITIVE}\">lift up at the tail: nose down, dives</text>", fin_x - 60.0, cy - 88.0);

    // --- Plan view: north up, east right; heading psi from north, clockwise.
    let px = 140.0;
    let py = 380.0;
    s.push_str("<text x=\"20\" y=\"330\" font-weight=\"bold\">Earth frame NED (plan view)</text>");
    arrow(
        &mut s,
        (px, py + 200.0),
        (px, py + 30.0),
        AXIS,
        "x: north",
        (px - 30.0, py + 20.0),
    );
    arrow(
        &mut s,
        (px, py + 200.0),
        (px + 170.0, py + 200.0),
        AXIS,
        "y: east",
        (px + 150.0, py + 190.0),
    );
    let _ = write!(s, "<circle cx=\"{px}\" cy=\"{:.1}\" r=\"9\" fill=\"none\" stroke=\"{AXIS}\" stroke-width=\"2\"/><path d=\"M{:.1},{:.1} l12,12 m0,-12 l-12,12\" stroke=\"{AXIS}\" stroke-width=\"2\"/><text x=\"{:.1}\" y=\"{:.1}\" fill=\"{AXIS}\">z: down (into the page, depth)</text>", py + 200.0, px - 6.0, py + 194.0, px - 60.0, py + 228.0);

    // Plan view of the vehicle heading psi = 30 deg.
    let vx = 470.0;
    let vy = 480.0;
    let psi = 30.0f64;
    let ps = 150.0;
    let _ = write!(s, "<g transform=\"rotate({psi} {vx} {vy})\">");
    // Vertical hull: nose up (north) means xi grows downwards from the nose at the top.
    let top = vy - CB_FROM_NOSE * ps;
    vehicle(&mut s, &h, ps, vx, top, true);
    arrow(
        &mut s,
        (vx, vy),
        (vx, vy - 130.0),
        AXIS,
        "x_b",
        (vx + 6.0, vy - 120.0),
    );
    arrow(
        &mut s,
        (vx, vy),
        (vx + 90.0, vy),
        AXIS,
        "y_b (starboard, v, Y)",
        (vx + 30.0, vy + 18.0),
    );
    s.push_str("</g>");
    let _ = write!(s, "<line x1=\"{vx}\" y1=\"{vy}\" x2=\"{vx}\" y2=\"{:.1}\" stroke=\"#888\" stroke-dasharray=\"4 3\"/>", vy - 140.0);
    arc(
        &mut s,
        (vx, vy),
        100.0,
        -90.0,
        -90.0 + psi,
        "ψ, r &gt; 0: clockwise from north",
        (vx - 40.0, vy - 150.0),
    );
    let _ = write!(s, "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"{POSITIVE}\">δr &gt; 0: trailing edge to port,</text><text x=\"{:.1}\" y=\"{:.1}\" fill=\"{POSITIVE}\">lift to starboard at the tail: turns to port</text>", vx - 120.0, vy + 120.0, vx - 120.0, vy + 137.0);

    // --- Rear view (looking forward from behind): starboard right, down below.
    let rx = 830.0;
    let ry = 420.0;
    s.push_str("<text x=\"690\" y=\"290\" font-weight=\"bold\">Rear view (looking forward)</text>");
    let rr = 0.5 * h.d * 420.0;
    let fin = 0.09 * 420.0;
    let _ = write!(
        s,
        "<circle cx=\"{rx}\" cy=\"{ry}\" r=\"{rr:.1}\" fill=\"{HULL_FILL}\" stroke=\"#333\"/>"
    );
    for (dx, dy, label, lx, ly) in [
        (-1.0, 0.0, "δs1 (port)", -135.0, -14.0),
        (1.0, 0.0, "δs2 (starboard)", 40.0, -14.0),
        (0.0, -1.0, "δr1 (upper)", 10.0, -62.0),
        (0.0, 1.0, "δr2 (lower)", 10.0, 75.0),
    ] {
        let (x1, y1) = (rx + dx * rr, ry + dy * rr);
        let (x2, y2) = (rx + dx * (rr + fin), ry + dy * (rr + fin));
        let _ = write!(s, "<line x1=\"{x1:.1}\" y1=\"{y1:.1}\" x2=\"{x2:.1}\" y2=\"{y2:.1}\" stroke=\"{FIN_FILL}\" stroke-width=\"7\"/><text x=\"{:.1}\" y=\"{:.1}\">{label}</text>", rx + lx, ry + ly);
    }
    arrow(
        &mut s,
        (rx, ry),
        (rx + 120.0, ry + 0.0),
        AXIS,
        "",
        (0.0, 0.0),
    );
    let _ = write!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"{AXIS}\">y_b</text>",
        rx + 110.0,
        ry + 20.0
    );
    arrow(
        &mut s,
        (rx, ry),
        (rx, ry + 130.0),
        AXIS,
        "z_b",
        (rx + 8.0, ry + 140.0),
    );
    arc(
        &mut s,
        (rx, ry),
        rr + 55.0,
        -150.0,
        -110.0,
        "φ, p &gt; 0: starboard down",
        (rx - 150.0, ry - 105.0),
    );
    let _ = write!(s, "<text x=\"690\" y=\"{:.1}\" fill=\"{POSITIVE}\">(δs1 − δs2) + (δr1 − δr2) &gt; 0</text><text x=\"690\" y=\"{:.1}\" fill=\"{POSITIVE}\">rolls starboard down</text>", ry + 170.0, ry + 188.0);
    s.push_str("</svg>");
    s
}
