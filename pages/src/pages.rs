//! What each FMU's documentation page says beyond its variable table: what it models (with the
//! equations), how to run it, the solver advice and the known limitations. Keyed by model
//! identifier; an FMU without an entry gets the generic page.

use model_description::{Equation, Note, Page};

use crate::refs::{MODEL_NOTES, PAPER, PRESTERO};

/// The modelling notes `numbers` (in the order of [`MODEL_NOTES`]).
fn notes(numbers: &[u32]) -> Vec<Note> {
    MODEL_NOTES
        .iter()
        .filter(|(n, _, _)| numbers.contains(n))
        .map(|&(number, title, text)| Note {
            number,
            title,
            text,
        })
        .collect()
}

const NOTES_INTRO: &str = "Where the paper is silent, inconsistent or has a typo, the project \
    decided; the decisions that this FMU depends on:";

/// The platforms row of every page's capabilities table.
const PLATFORMS: &str = "linux64 (glibc 2.17 and later)";

/// The sources every page cites.
fn references() -> String {
    let e = model_description::html_escape;
    format!(
        "<ul>\n<li>\"paper\": {} (equation, table and section numbers as printed).</li>\n\
         <li>\"Prestero 2001\": {}.</li>\n<li>Fossen 2011: T. I. Fossen, Handbook of Marine \
         Craft Hydrodynamics and Motion Control, Wiley, 2011.</li>\n</ul>\n",
        e(PAPER),
        e(PRESTERO)
    )
}

const PLANT_EQUATIONS: &[Equation] = &[
    Equation {
        caption: "Kinematics (paper eq. (7), attitude as a unit quaternion q; model note 1): position rate in NED from the velocity through water and the current",
        math: r"\dot{\bm{p}}^n = \bm{R}(\bm{q}) \mat{u_r \\ v_r \\ w_r} + \bm{v}_c^n , \quad \dot{\bm{q}} = \frac{1}{2} \bm{q} \otimes \mat{0 \\ p \\ q \\ r} + k_q (1 - |\bm{q}|^2) \bm{q}",
    },
    Equation {
        caption: "Kinetics in the velocity relative to the water (paper eq. (32)), added mass on the left (eq. (14))",
        math: r"\bm{M} \dot{\bm{\nu}}_r + \bm{C}(\bm{\nu}_r) \bm{\nu}_r + \bm{D}(\bm{\nu}_r) \bm{\nu}_r + \bm{g}(\bm{\eta}) = \bm{\tau} , \quad \bm{\nu}_r = \mat{u_r & v_r & w_r & p & q & r}^T",
    },
    Equation {
        caption: "Rigid body, surge and pitch rows (Newton-Euler form, model note 4; the other four rows likewise)",
        math: r"m[\dot{u} - v r + w q - x_g(q^2 + r^2) + y_g(p q - \dot{r}) + z_g(p r + \dot{q})] = X",
    },
    Equation {
        caption: "",
        math: r"I_{yy} \dot{q} + (I_{xx} - I_{zz}) r p + m[z_g(\dot{u} - v r + w q) - x_g(\dot{w} - u q + v p)] = M",
    },
    Equation {
        caption: "Hydrodynamic forces, heave and pitch (paper eqs. (12), (13) with the FMU's parameter names; every u, v, w relative to the water; model note 3)",
        math: r"Z = Z_{HS} + Z_{ww} w|w| + Z_{qq} q|q| + Z_{wdot} \dot{w} + Z_{qdot} \dot{q} + Z_{uq} u q + Z_{vp} v p + Z_{rp} r p + Z_{uw} u w + Z_{uuds} u|u| (\delta_{s1} + \delta_{s2})",
    },
    Equation {
        caption: "",
        math: r"M = M_{HS} + M_{ww} w|w| + M_{qq} q|q| + M_{wdot} \dot{w} + M_{qdot} \dot{q} + M_{uq} u q + M_{vp} v p + M_{rp} r p + M_{uw} u w + M_{uuds} u|u| (\delta_{s1} + \delta_{s2})",
    },
    Equation {
        caption: "Surge with propeller thrust (paper eq. (30), n in rev/s; model note 6), and roll with propeller torque (eq. (31)) and differential fins",
        math: r"X = X_{HS} + X_{uu} u|u| + X_{udot} \dot{u} + X_{wq} w q + X_{qq} q^2 + X_{vr} v r + X_{rr} r^2 + a_1 n|n| + a_2 n + a_3",
    },
    Equation {
        caption: "",
        math: r"K = K_{HS} + K_{pp} p|p| + K_{pdot} \dot{p} + b_1 n|n| + b_2 n + b_3 + K_{uudroll} u|u| \delta_{roll} , \quad \delta_{roll} = (\delta_{s1} - \delta_{s2}) + (\delta_{r1} - \delta_{r2})",
    },
    Equation {
        caption: "Hydrostatics, W = m g at the centre of gravity, B at the centre of buoyancy (derived from first principles, model note 5)",
        math: r"X_{HS} = -(W - B) \rm{sin} \theta , \quad Z_{HS} = (W - B) \rm{cos} \theta \, \rm{cos} \phi , \quad M_{HS} = -(z_g W - z_b B) \rm{sin} \theta - (x_g W - x_b B) \rm{cos} \theta \, \rm{cos} \phi",
    },
    Equation {
        caption: "Ocean current, Earth-fixed (paper eqs. (33), (34) as Fossen 2011 section 8.3; model note 7), plus the inputs current_north, current_east, current_down",
        math: r"\bm{v}_c^n = U_c \mat{\rm{cos} \alpha_c \, \rm{cos} \beta_c \\ \rm{sin} \beta_c \\ \rm{sin} \alpha_c \, \rm{cos} \beta_c} , \quad \dot{U}_c + \zeta U_c = \mu , \quad \mu = \mu_{mean} + \sigma \, \rm{white noise}",
    },
];

const PLANT_MODEL_TEXT: &str = "<p>The vehicle is a rigid body of mass <code>m</code> with \
    added mass, quadratic cross-flow drag, body lift and Munk moments, four tail fins and a \
    propeller, in an ocean current. The state is the position in NED, the attitude as a unit \
    quaternion and the six body velocities <em>relative to the water</em> (13 continuous \
    states); a constraint term with k<sub>q</sub> = 1 1/s pulls |q| back to 1, so no solver \
    needs to renormalise it. Sway, yaw and roll rows follow the same pattern as the rows shown; every \
    coefficient is a parameter of the FMU under the name used here.</p>";

const PLANT_EXAMPLE: &str = r#"from fmpy import simulate_fmu
import numpy as np

# 60 s from the 4 kn level-flight trim, a 5 deg stern-plane step at 5 s on top of the
# trim deflection (the plant alone is open-loop unstable: model note 8).
trim_ds = -0.0221     # rad, the trim.delta_s output at 4 kn
trim_n = 1413.07      # rpm, the trim.n_prop output at 4 kn
steps = np.array([(0.0, trim_n, trim_ds, trim_ds),
                  (5.0, trim_n, trim_ds + np.radians(5), trim_ds + np.radians(5))],
                 dtype=[('time', float), ('n_prop', float),
                        ('delta_s1', float), ('delta_s2', float)])
res = simulate_fmu('AUVPlant.fmu', stop_time=60.0, output_interval=0.1,
                   input=steps, output=['x', 'y', 'z', 'theta', 'u_r'])
print(res['z'][-1], np.degrees(res['theta'][-1]))

# Model Exchange with a variable-step solver (see the solver advice):
res = simulate_fmu('AUVPlant.fmu', fmi_type='ModelExchange', solver='CVode',
                   relative_tolerance=1e-6, stop_time=20.0, output=['z', 'theta'])"#;

const PLANT_STEPPING: &str = "<p><b>Co-Simulation</b>: internal steps lie on a fixed grid of \
    <code>h</code> (default 0.01 s) from the start time, whatever the communication steps: \
    steps of 0.01, 0.1, 1 s or an irregular sequence give the same trajectory (to 1e-9). \
    <code>integrator</code> chooses classical RK4 with step <code>h</code> (default) or \
    Dormand-Prince 5(4) with tolerance <code>rtol</code> and steps of at most <code>h</code>. \
    Any communication step is accepted; inputs are held constant over a communication \
    step.</p><p><b>Model Exchange</b>: 13 continuous states (x, y, z, quat.w .. quat.z, u_r, \
    v_r, w_r, p, q, r), no event indicators, no time events; directional derivatives are \
    provided. The stochastic part of the current (<code>current.sigma</code>) exists in \
    Co-Simulation only.</p><p><b>Default experiment</b> (10 s): the vehicle starts at rest \
    floating at the surface (<code>start_floating</code>, model note 12) with its inputs at \
    their start values 0, i.e. the propeller stopped and the fins neutral, and stays afloat \
    where it is (axis 0.0872 m deep, pitch -0.25 deg). Setting <code>z0</code> (say 30 m) \
    starts it at the 4 kn level-flight trim there instead: with the inputs at 0 it departs \
    from level flight within seconds, the open-loop instability of the model (model note 8); \
    even with the <code>trim.*</code> outputs fed to the inputs it leaves level flight after \
    some 20 s. For a controlled run couple AUVAutopilot (or use AUVMission).</p>";

const PLANT_SOLVER: &str = "<p>The model is smooth, with no events, but stiff enough to \
    matter for fixed-step solvers. Its linearisation at the 4 kn trim has a lightly damped roll \
    mode (eigenvalues -0.023 ± 5.58i 1/s: period 1.1 s, damping ratio 0.004), fast heave and \
    sway modes (-3.1 1/s) and the two unstable modes of model note 8 (+1.38 and +1.01 1/s). \
    Use a <b>variable-step solver</b> (CVODE/BDF or Dormand-Prince, relative tolerance 1e-6, as \
    the default experiment says), or a fixed-step <b>RK4 with a step of at most 0.01 s</b> \
    (the Co-Simulation default; RK4 stays stable up to some 0.5 s, accuracy needs the short \
    step). <b>Explicit Euler</b> is unstable on the roll mode for any step above 1.5 ms: it \
    multiplies the roll amplitude by about exp((5.58<sup>2</sup> h / 2 - 0.023) t), so at \
    h = 0.01 s by e<sup>0.13 t</sup>. Measured with fmpy on the default experiment: Euler at \
    0.05 s gives a wrong run (the roll swings through 180 deg), and at 0.1 s (a common default \
    of fixed-step checkers) the solution grows without bound and the FMU stops the run with an \
    error naming the derivative and the largest rate, for example <code>der(quat.w) = NaN is \
    not finite ... (largest: q = 1.38e89 rad/s)</code>; the instance stays usable. The \
    quaternion needs no renormalisation by the solver (the constraint term above keeps its \
    length at 1).</p>";

const PLANT_LIMITATIONS: &[&str] = &[
    "The trim is an exact equilibrium but open-loop unstable (model note 8): without an \
     autopilot the vehicle leaves level flight after some 20 s, so long open-loop runs show the \
     departure, not a manoeuvre. Couple AUVAutopilot (or use AUVMission) for runs longer than a \
     minute.",
    "The free surface is on by default (free_surface = 1), the seabed off (water_depth = 0). \
     By default the vehicle starts at rest floating at the surface (start_floating); a start \
     at depth is start_at_trim with z0 (or the initial values x0 .. r0). Near the surface \
     (model note 12) added mass and damping keep their deep-water values \
     (no waves, no surface suction, no radiation damping: a floating vehicle's small motions \
     die out slowly), the seabed has no friction, and the Boolean surfaced is read at the \
     points the master asks (no event indicator in Model Exchange).",
    "No thruster dynamics: the propeller speed is set directly (the paper's two-state thruster \
     model, eq. (28), is not built); fins move instantly within their limits.",
    "Hydrodynamic coefficients are the constant derivatives of the paper's Table 7, fitted near \
     4 kn: large angles of attack, reverse motion and hovering are outside their validity.",
    "The current's variation inside one internal step is neglected in the dynamics; its noise \
     (current.sigma) is Co-Simulation only.",
    "Outputs are zyx Euler angles: near theta = ±90 deg roll and heading are ill-defined (the \
     state itself, a quaternion, stays regular).",
];

const AUTOPILOT_EQUATIONS: &[Equation] = &[
    Equation {
        caption: "Depth cascade: outer PD to a pitch reference (paper eq. (63)), inner PD to the stern planes (eq. (64)); z_ref low-pass filtered, theta_ref limited",
        math: r"\theta_{ref} = \theta_{trim} - (K_{pd} e_z + K_{dd} \dot{e}_z) , \quad \delta_s = \delta_{s,trim} - (K_{pp} e_\theta + K_{dp} \dot{e}_\theta) , \quad e_z = z_{ref} - z , \; e_\theta = \theta_{ref} - \theta",
    },
    Equation {
        caption: "Track-heading cascade: cross-track PD to a heading (eq. (67), e_ct positive to starboard of the path) or line of sight, heading PD to the rudders (eq. (66)) with a turn feed-forward",
        math: r"\psi_{ref} = \chi_{path} - (K_{py} e_{ct} + K_{dy} \dot{e}_{ct}) , \quad \delta_r = \delta_{r,trim} + K_{rff} r_{ref} - (K_{p\psi} e_\psi + K_{d\psi} \dot{e}_\psi) , \quad e_\psi = \psi_{ref} - \psi",
    },
    Equation {
        caption: "Speed PD to the propeller with the trim feed-forward (eq. (69)); roll PD mixed into the four fins (eq. (71), share kappa to the stern planes)",
        math: r"n = n_{trim}(u_{ref}) + K_{ps} e_u + K_{ds} \dot{e}_u , \quad \delta_{s1,2} = \delta_s \pm \kappa \frac{\delta_a}{2} , \quad \delta_{r1,2} = \delta_r \pm (1 - \kappa) \frac{\delta_a}{2}",
    },
    Equation {
        caption: "Sliding-mode inner loops instead of the PDs (eqs. (72)-(77)), with a boundary layer Phi against chattering (Phi = 0: the paper's sign function)",
        math: r"s = \gamma_1 \dot{e} + \gamma_2 e , \quad \delta = \delta_{trim} \pm \gamma_3 \rm{sat}(s / \Phi)",
    },
];

const AUTOPILOT_EXAMPLE: &str = r#"# AUVAutopilot and AUVPlant connected port to port: dist/AUVSystem.ssp
from fmpy import simulate_fmu
from fmpy.ssp.simulation import simulate_ssp

res = simulate_ssp('AUVSystem.ssp', stop_time=300.0, step_size=0.05)

# The autopilot alone, fed constant plant outputs (level at 4 kn, at the surface) and
# asked for 10 m depth (guidance 1: the reference inputs), gives its first commands:
level = {'u': 2.0577, 'u_r': 2.0577, 'speed': 2.0577}
res = simulate_fmu('AUVAutopilot.fmu', stop_time=1.0, output_interval=0.05,
                   start_values={'guidance': 1, 'u_ref': 2.0577, 'z_ref': 10.0, **level})
print(res['theta_ref'][-1], res['delta_s1'][-1], res['n_prop'][-1])"#;

const AUTOPILOT_STEPPING: &str = "<p>Co-Simulation only. One <code>doStep</code> is one \
    controller sample: the command computed from the inputs set before the step is the output \
    after it, held for the next interval. The default experiment samples at 0.05 s; any step \
    size is accepted, and the derivative terms are filtered (gains.t_f, gains.t_f_outer).</p>";

const AUTOPILOT_LIMITATIONS: &[&str] = &[
    "Gains are placed on the plant linearised at 4 kn (model note 9): far from that speed the \
     loops are slower or less damped.",
    "The lawnmower starts at the origin heading north (model note 10); there are no waypoints \
     beyond its legs.",
    "Near the surface (mission_profile 2, launch to recovery) the autopilot knows what is out \
     of the water only from the measured depth and attitude and the hull's geometry: it holds \
     its integrators, floors the pitch reference so the propeller stays in the water and \
     feeds the stern planes forward against the surface's pitch stiffness; waves are not \
     modelled. After recovery the fins go neutral below 0.6 m/s and the vehicle drifts and \
     slowly yaws as it stops.",
    "The sliding-mode loops chatter with a zero boundary layer; the default layer removes the \
     chattering at the cost of a small steady error.",
];

const MISSION_EXAMPLE: &str = r#"from fmpy import simulate_fmu

res = simulate_fmu('AUVMission.fmu', stop_time=800.0, output_interval=1.0,
                   output=['x', 'y', 'z', 'cross_track_rmse', 'mission_complete'])
print('RMSE', res['cross_track_rmse'][-1], 'm')"#;

const MISSION_STEPPING: &str = "<p>Co-Simulation only. Plant, autopilot and guidance are \
    stepped internally at the controller period <code>control_dt</code>, whatever the \
    communication step, so any step size gives the same run.</p>";

const MISSION_LIMITATIONS: &[&str] = &[
    "mission_profile 1 (default) starts at the level trim of the survey speed at the survey \
     depth; 2 starts floating at rest at the surface and ends there; both at the origin, \
     heading north.",
    "The same model limits as AUVPlant (the seabed off by default, no waves, no thruster \
     dynamics).",
];

const TRIVIAL_EQUATIONS: &[Equation] = &[Equation {
    caption: "The whole model",
    math: r"\dot{x} = k (u - x) , \quad y = x",
}];

const TRIVIAL_EXAMPLE: &str = r#"from fmpy import simulate_fmu

# A unit step on u: y = 1 - exp(-k t).
res = simulate_fmu('Trivial.fmu', stop_time=10.0, start_values={'k': 2.0, 'u': 1.0})
print(res['y'][-1])"#;

/// The page of `model_identifier`.
pub fn page(model_identifier: &str) -> Page {
    match model_identifier {
        "AUVPlant" => Page {
            overview: "<p>The six-degree-of-freedom motion of a REMUS-class autonomous \
                underwater vehicle: propeller speed, four fin deflections and an optional \
                current in; position, attitude and velocities out. It is the model of the paper \
                by Makam, Mane, Sundaram and Sujit (after Prestero 2001), with the paper's gaps \
                and typos settled in the model notes below. Start it at the level-flight trim of \
                <code>trim_speed</code> (the default) and feed it the <code>trim.*</code> \
                outputs, or connect AUVAutopilot.</p>",
            model: Some((PLANT_MODEL_TEXT, PLANT_EQUATIONS)),
            frames: Some(crate::figures::frames_html()),
            stepping: PLANT_STEPPING,
            solver_advice: Some(PLANT_SOLVER),
            example: PLANT_EXAMPLE,
            limitations: PLANT_LIMITATIONS,
            notes_intro: NOTES_INTRO,
            notes: notes(&[1, 2, 3, 4, 5, 6, 7, 8, 12]),
            references: references(),
            platforms: PLATFORMS,
        },
        "AUVAutopilot" => Page {
            overview: "<p>The autopilot of the REMUS-class vehicle: it takes AUVPlant's \
                outputs under the same names and gives AUVPlant's inputs under theirs, so the \
                two connect port to port. Depth-pitch and track-heading cascades, speed and \
                roll loops; PD or sliding-mode inner loops; references from its inputs or the \
                built-in lawnmower survey.</p>",
            model: Some((
                "<p>Control laws (model note 9); every error is reference minus \
                measured; the trim terms are feed-forwards from the autopilot's design model at \
                the reference speed (it never reads the simulated plant's parameters).</p>",
                AUTOPILOT_EQUATIONS,
            )),
            frames: Some(crate::figures::frames_html()),
            stepping: AUTOPILOT_STEPPING,
            solver_advice: None,
            example: AUTOPILOT_EXAMPLE,
            limitations: AUTOPILOT_LIMITATIONS,
            notes_intro: NOTES_INTRO,
            notes: notes(&[9, 10]),
            references: references(),
            platforms: PLATFORMS,
        },
        "AUVMission" => Page {
            overview: "<p>A closed-loop lawnmower survey in one FMU: AUVPlant, AUVAutopilot and \
                the guidance stepped together, with the mission metrics (cross-track RMSE, \
                energy, depth error). For campaigns over parameters: every vehicle parameter \
                of AUVPlant and every gain of AUVAutopilot is a parameter here.</p>",
            model: Some((
                "<p>The plant's equations (see AUVPlant) closed by the autopilot's \
                laws (see AUVAutopilot).</p>",
                AUTOPILOT_EQUATIONS,
            )),
            frames: Some(crate::figures::frames_html()),
            stepping: MISSION_STEPPING,
            solver_advice: None,
            example: MISSION_EXAMPLE,
            limitations: MISSION_LIMITATIONS,
            notes_intro: NOTES_INTRO,
            notes: notes(&[1, 2, 6, 7, 8, 9, 10, 12]),
            references: references(),
            platforms: PLATFORMS,
        },
        "Trivial" => Page {
            overview: "<p>A do-nothing FMU on the same FMI layer as the vehicle's: one \
                first-order state. It is the floor the benchmarks measure the FMI overhead \
                against.</p>",
            model: Some(("", TRIVIAL_EQUATIONS)),
            frames: None,
            stepping: "<p>Co-Simulation with the exact solution over each communication step \
                (inputs held); Model Exchange with one continuous state, no events.</p>",
            solver_advice: Some("<p>Any solver; the state's time constant is 1/k.</p>"),
            example: TRIVIAL_EXAMPLE,
            limitations: &["None beyond its purpose: it models nothing physical."],
            notes_intro: NOTES_INTRO,
            notes: notes(&[]),
            references: references(),
            platforms: PLATFORMS,
        },
        _ => Page {
            platforms: PLATFORMS,
            ..Page::empty()
        },
    }
}
