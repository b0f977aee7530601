//! References a reader can follow: the paper's printed equation, table and section numbers in
//! place of its LaTeX labels, and the project's modelling notes (the decisions of MODEL.md,
//! carried into every FMU's documentation page as numbered notes).
//!
//! The numbers were counted in the paper's source (`llncs` class: equations, tables and figures
//! numbered consecutively through the chapter; an `eqnarray` numbers each row). A user holds
//! the printed chapter, never the LaTeX, so no label may reach a description, a page or a
//! message; the test `user_text` checks every table against [`PAPER_LABELS`].

/// The paper every FMU of the project is built from.
pub const PAPER: &str = "R. Makam, P. Mane, S. Sundaram, P. B. Sujit, \"A Comprehensive Study on \
Modelling and Control of Autonomous Underwater Vehicle\"";

/// The vehicle's source: Prestero's thesis (hull, coefficient table, Iyy).
pub const PRESTERO: &str =
    "T. Prestero, \"Verification of a Six-Degree of Freedom Simulation Model \
for the REMUS Autonomous Underwater Vehicle\", MIT/WHOI, 2001";

/// Every LaTeX label of the paper that the project cites, with its printed reference.
pub const PAPER_LABELS: [(&str, &str); 38] = [
    ("tapp", "Table 1"),
    ("tmodpara", "Table 2"),
    ("ttrim", "Table 3"),
    ("coeff_var_lm", "Table 4"),
    ("Buoyancy_var_lm", "Table 5"),
    ("tpara", "Table 6"),
    ("tfc", "Table 7"),
    ("coord", "Fig. 1"),
    ("smod", "Section 2"),
    ("strim", "Section 3"),
    ("slin", "Section 3.2"),
    ("ssim", "Section 4"),
    ("eblvav", "eq. (4)"),
    ("eepo", "eq. (5)"),
    ("ekin", "eq. (7)"),
    ("e6dof1", "eq. (10)"),
    ("e6dof2", "eq. (11)"),
    ("force_equations", "eq. (12)"),
    ("moment_equations", "eq. (13)"),
    ("ematrix", "eq. (14)"),
    ("evect", "eq. (15)"),
    ("ehs", "eq. (26)"),
    ("ethrust", "eq. (28)"),
    ("exprop", "eq. (30)"),
    ("ekprop", "eq. (31)"),
    ("evectoc", "eq. (32)"),
    ("eoceancurrent", "eq. (33)"),
    ("eocv", "eq. (34)"),
    ("etrimfinal", "eqs. (35)-(40)"),
    ("edcl", "eq. (63)"),
    ("epcl", "eq. (64)"),
    ("eycl", "eq. (66)"),
    ("eyacl", "eq. (67)"),
    ("espcl", "eq. (69)"),
    ("erollcontrol", "eq. (71)"),
    ("eslidsurp", "eq. (72)"),
    ("eslidsury", "eq. (73)"),
    ("esliduy", "eq. (77)"),
];

/// The printed reference of a paper label ("eyacl" -> "eq. (67)").
pub fn paper_ref(label: &str) -> Option<&'static str> {
    PAPER_LABELS
        .iter()
        .find(|(l, _)| *l == label)
        .map(|(_, r)| *r)
}

/// The project's modelling notes: the decisions where the paper is silent, inconsistent or has
/// a typo (MODEL.md sections 1-10, in the same numbering). (number, title, text).
pub const MODEL_NOTES: [(u32, &str, &str); 11] = [
    (
        1,
        "Frames, state, time",
        "Earth frame NED (x north, y east, z down); body frame SNAME (x forward, y starboard, \
         z down) with its origin at the centre of buoyancy, 0.611 m aft of the nose. The dynamic \
         state is the velocity relative to the water (paper eq. (32) taken literally), exact for \
         a current constant in NED. Attitude is integrated as a unit quaternion; outputs are \
         zyx Euler angles.",
    ),
    (
        2,
        "Mass properties",
        "Paper Table 2, with two decisions. Iyy is not in the paper: Prestero's 3.45 kg m^2 \
         (Iyy = Izz). Buoyancy: the paper's table says B = 306 N, but its trim table (Table 3) and \
         its nominal RMSE follow from a net buoyancy of 0.75 lbf (340 g light), so the default \
         is B = W + 3.336166 N = 302.541166 N; 306 N is one parameter away. The rows labelled \
         CB in Table 2 are the centre of gravity relative to the centre of buoyancy.",
    ),
    (
        3,
        "Hydrodynamic coefficients",
        "Exactly the paper's Table 7 (Prestero's values; X_qq = +1.93 and K_pp = -0.001 as \
         printed). Damping terms are odd (X_uu u|u|, Y_vv v|v|, ...); the surge terms of pitch \
         and yaw rate are even (X_qq q^2, X_rr r^2), as in Prestero, so port and starboard turns \
         are symmetric. Every velocity is the velocity relative to the water.",
    ),
    (
        4,
        "Rigid-body equations",
        "The standard Newton-Euler form (Fossen 2011, Prestero 2001): the paper's surge row in \
         eq. (10) has two typos. Added mass moves to the left as in eq. (14); the constant 6x6 \
         mass matrix is factored once.",
    ),
    (
        5,
        "Hydrostatics",
        "Derived from first principles with W at the centre of gravity and B at the centre of \
         buoyancy: the roll and yaw rows of the paper's eq. (26) have sign errors. A centre of \
         gravity forward (x_g > 0) gives a nose-down pitching moment.",
    ),
    (
        6,
        "Control inputs and actuators",
        "Propeller n in rpm (rev/s in the formulas), thrust a1 n|n| + a2 n + a3 (eq. (30), made \
         sign-correct for reverse), torque b1 n|n| + b2 n + b3 (eq. (31)). The paper gives no \
         propeller coefficients: a1 and b1 are fitted to its 4 kn trim (n = 1413 rpm, \
         phi = -2.5941 deg). Fin forces are per fin, proportional to u_r|u_r| times the \
         deflection; differential deflection rolls the vehicle with K_uudroll = 1.30 kg/rad \
         (per-fin lift slope 9.64 kg/(m rad) times a roll arm of 0.135 m), as the paper's roll \
         term has no coefficient. Every fin is limited to 15 deg and the propeller to 2000 rpm; \
         a command beyond is clamped and the clamp is reported once through the logger.",
    ),
    (
        7,
        "Ocean current",
        "An Earth-fixed current of speed U_c, vertical direction alpha_c and horizontal \
         direction beta_c (Fossen 2011 section 8.3; the paper's eq. (33) read as relative to the \
         vehicle would turn the current with it), plus the current inputs. U_c follows \
         U_c' + zeta U_c = mu (eq. (34)), mu = mu_mean + sigma white noise, discretised exactly \
         per internal step and seeded per instance. Its variation inside one step is neglected \
         in the dynamics.",
    ),
    (
        8,
        "Level flight and linearisation",
        "The trim is Newton-Raphson on the full nonlinear model (not the paper's reduced \
         small-angle eqs. (35)-(40)): seven equations for alpha, beta, phi, theta, n, delta_s, \
         delta_r. It is an exact equilibrium but open-loop unstable: the Munk moments \
         (M_uw = +24, N_uv = -24) outweigh the pitch and yaw damping, so an uncontrolled vehicle \
         leaves level flight after some 20 s.",
    ),
    (
        9,
        "Controllers",
        "Cascades of the paper's Section 4 with consistent signs: depth PD to a pitch reference \
         (eq. (63)), pitch PD to the stern planes (eq. (64)), cross-track PD to a heading \
         reference (eq. (67)), heading PD to the rudders (eq. (66)), speed PD to the propeller \
         (eq. (69)), a roll loop through differential fins (eq. (71)); or sliding-mode inner \
         loops (eqs. (72)-(77)) with a boundary layer against chattering. The gains are placed on \
         the full model linearised at 4 kn.",
    ),
    (
        10,
        "Guidance and the lawn-mowing manoeuvre",
        "The paper leaves the survey undefined: legs north and south of a given length, stepping \
         east by the leg spacing, joined by half-circle turns of radius spacing / 2, at a \
         constant depth and speed; path following by cross-track PD or line of sight.",
    ),
    (
        12,
        "The free surface and the seabed",
        "With free_surface = 1 (the default) the sea has a top at z = 0: the buoyancy is B V_sub / V_hull, \
         acting at the centroid of the submerged part of the Myring hull (paper Table 6), from \
         circular sections cut by the water plane at the vehicle's depth, pitch and roll; each \
         fin's and the propeller's force is scaled by its immersion (0 in the air, 1 under \
         water). Released at rest the vehicle floats with its axis 0.087 m deep. Added mass and \
         damping keep their deep-water values (no waves, no surface suction, no radiation \
         damping). Fully submerged, nothing changes. water_depth > 0 adds a flat seabed: a stiff \
         spring-damper on the hull's lowest points (about 2 mm of give under 20 N) and a warning \
         on contact; a depth beyond depth_rating is a warning. Both warnings are logged once.",
    ),
];

/// Rewrites the project's internal citations in `text` into references a reader can follow:
/// "paper table tfc" -> "paper Table 7", "paper eqs. exprop, ekprop" -> "paper eqs. (30), (31)",
/// "MODEL.md 6" -> "model note 6", and LaTeX subscripts `X_{u|u|}` -> `X_u|u|`.
pub fn readable(text: &str) -> String {
    let mut out = text.replace("MODEL.md", "model note");
    for (label, printed) in PAPER_LABELS {
        // Longest labels first would matter only for prefixes; none of the cited labels is a
        // prefix of another at a word boundary, which `replace_word` enforces.
        out = replace_word(&out, label, printed);
    }
    // "table Table 7" / "eq. eq. (30)" after the substitution: keep one word.
    for (from, to) in [
        ("tables Table", "Tables"),
        ("table Table", "Table"),
        ("eqs. eq. ", "eqs. "),
        ("eq. eq. ", "eq. "),
        ("eqs. eqs. ", "eqs. "),
        ("section Section", "Section"),
    ] {
        out = out.replace(from, to);
    }
    out = out
        .replace(", Table", ",")
        .replace(", eq. (", ", (")
        .replace("-eq. (", "-(");
    strip_subscript_braces(&out)
}

fn is_word(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Replaces `word` in `text` where it stands as a whole word.
fn replace_word(text: &str, word: &str, with: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(word) {
        let before = rest[..i].chars().next_back();
        let after = rest[i + word.len()..].chars().next();
        out.push_str(&rest[..i]);
        if before.is_some_and(is_word) || after.is_some_and(is_word) {
            out.push_str(word);
        } else {
            out.push_str(with);
        }
        rest = &rest[i + word.len()..];
    }
    out.push_str(rest);
    out
}

/// `X_{u|u|}` -> `X_u|u|`, `X_{u dot}` -> `X_udot`, `N_{uu delta_r}` -> `N_uu delta_r`.
fn strip_subscript_braces(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("_{") {
        out.push_str(&rest[..=i]);
        let inner_start = i + 2;
        let Some(close) = rest[inner_start..].find('}') else {
            out.push_str(&rest[i + 1..]);
            return out;
        };
        let inner = &rest[inner_start..inner_start + close];
        out.push_str(&inner.replace(" dot", "dot"));
        rest = &rest[inner_start + close + 1..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_become_printed_numbers() {
        assert_eq!(
            readable("Share of the roll command (paper eq. erollcontrol)"),
            "Share of the roll command (paper eq. (71))"
        );
        assert_eq!(
            readable("Thrust (paper eqs. exprop, ekprop; coefficients MODEL.md 6)"),
            "Thrust (paper eqs. (30), (31); coefficients model note 6)"
        );
        assert_eq!(
            readable("Vehicle mass, kg (paper table tmodpara)."),
            "Vehicle mass, kg (paper Table 2)."
        );
        assert_eq!(readable("paper tables tmodpara, tfc"), "paper Tables 2, 7");
        assert_eq!(
            readable("Axial drag X_{u|u|}, kg/m."),
            "Axial drag X_u|u|, kg/m."
        );
        assert_eq!(
            readable("Added mass X_{u dot}, kg."),
            "Added mass X_udot, kg."
        );
        // A label inside a longer word is left alone.
        assert_eq!(readable("tfcx"), "tfcx");
    }
}
