//! The report generation end to end, into a temporary directory, without matplotlib (with
//! [`paper::Settings::quick`]: a two-leg survey and 120 s depth steps, so that the debug build
//! stays within ~30 s; every experiment and every row is still computed): every
//! table has every row, every number we computed is finite, every CSV the figures read exists
//! with finite values, and paper.md shows each row and references each figure.

use std::path::PathBuf;

use paper::{Row, Tables};

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("paper-report-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn labels(rows: &[Row]) -> Vec<&str> {
    rows.iter().map(|r| r.label.as_str()).collect()
}

fn assert_ours_finite(section: &str, rows: &[Row]) {
    for r in rows {
        for (i, (_, ours)) in r.values.iter().enumerate() {
            // The one row the model does not have (u_p, optional thruster model) is NaN.
            if section == "trim" && r.label == "u_p" {
                continue;
            }
            assert!(
                ours.is_finite(),
                "{section} / {} value {i}: {ours}",
                r.label
            );
        }
    }
}

#[test]
fn the_report_is_complete_and_finite() {
    let dir = temp_dir();
    let (t, md): (Tables, String) =
        paper::generate(&dir, 2, paper::Settings::quick()).expect("report generation");

    // 1. trim: the paper's table ttrim, every row.
    assert_eq!(
        labels(&t.trim),
        ["u", "v", "w", "phi", "theta", "n", "alpha", "beta", "delta_s", "delta_r", "u_p"]
    );
    // 2. three subsystems.
    assert_eq!(t.transfer_functions.len(), 3);
    // 3. depth step: 12 metrics for both vehicles.
    assert_eq!(t.depth_step.len(), 12);
    assert!(t.depth_step.iter().all(|r| r.values.len() == 2));
    // 4. current.
    assert_eq!(t.ocean_current.len(), 10);
    // 5. lawnmower summary.
    assert_eq!(t.lawnmower.len(), 6);
    // 6. RMSE: 3 coefficients x 3 levels, 4 buoyancies, combined, spread.
    let rmse = labels(&t.rmse);
    for c in ["X_uu", "M_uw", "Z_uw"] {
        for level in ["-25 %", "0 % (nominal)", "+25 %"] {
            let l = format!("{c} {level}");
            assert!(rmse.contains(&l.as_str()), "missing RMSE row {l}: {rmse:?}");
        }
    }
    for g in [100, 340, 650, 1000] {
        let l = format!("(B - W)/g = {g} g");
        assert!(rmse.contains(&l.as_str()), "missing RMSE row {l}");
    }
    assert!(rmse.contains(&"combined") && rmse.contains(&"spread"));
    assert_eq!(t.rmse.len(), 15);
    for r in &t.rmse {
        for (paper, ours) in &r.values {
            assert!(
                paper.is_finite() && *paper > 0.0,
                "{}: paper {paper}",
                r.label
            );
            assert!(ours.is_finite() && *ours >= 0.0, "{}: ours {ours}", r.label);
        }
    }
    // 7. chattering: sgn, boundary layer, conventional.
    assert_eq!(t.chattering.len(), 3);

    for (name, rows) in [
        ("trim", &t.trim),
        ("transfer_functions", &t.transfer_functions),
        ("depth_step", &t.depth_step),
        ("ocean_current", &t.ocean_current),
        ("lawnmower", &t.lawnmower),
        ("rmse", &t.rmse),
        ("chattering", &t.chattering),
    ] {
        assert_ours_finite(name, rows);
        // Every row is printed in paper.md.
        for r in rows.iter() {
            let shown = match name {
                "rmse" if r.label == "combined" => "| combined (x_g 8 mm".to_string(),
                "rmse" if r.label == "spread" => "| spread (max - min)".to_string(),
                _ => format!("| {} |", r.label),
            };
            assert!(
                md.contains(&shown),
                "{name}: row {:?} not in paper.md",
                r.label
            );
        }
    }
    for section in 1..=8 {
        assert!(
            md.contains(&format!("\n## {section}. ")),
            "section {section}"
        );
    }
    for line in md.lines().filter(|l| l.starts_with('|')) {
        let lower = line.to_lowercase();
        assert!(
            !lower.contains("nan") && !lower.contains("inf"),
            "a non-finite number in paper.md: {line}"
        );
    }
    assert_eq!(std::fs::read_to_string(dir.join("paper.md")).unwrap(), md);

    // The CSVs the figures are drawn from, each referenced figure named in paper.md.
    for png in [
        "depth_step.png",
        "ocean_current.png",
        "lawnmower.png",
        "lawnmower_combined.png",
        "smc_chattering.png",
        "coupled_ssp.png",
    ] {
        assert!(
            md.contains(&format!("]({png})")),
            "figure {png} not referenced"
        );
    }
    for csv in [
        "depth_step_nominal.csv",
        "depth_step_xg8mm.csv",
        "ocean_current.csv",
        "lawnmower_conventional.csv",
        "lawnmower_smc.csv",
        "lawnmower_combined_conventional.csv",
        "lawnmower_combined_smc.csv",
        "lawnmower_path.csv",
        "rudder_window.csv",
    ] {
        let text = std::fs::read_to_string(dir.join("data").join(csv)).expect(csv);
        let mut lines = text.lines();
        let header = lines.next().expect("a header");
        assert!(
            header.contains('[') && header.contains(']'),
            "{csv}: units in the header"
        );
        let cols = header.split(',').count();
        let mut n = 0;
        for l in lines {
            let vals: Vec<f64> = l.split(',').map(|v| v.parse().expect("a number")).collect();
            assert_eq!(vals.len(), cols, "{csv}: {l}");
            assert!(vals.iter().all(|v| v.is_finite()), "{csv}: {l}");
            n += 1;
        }
        assert!(n >= 50, "{csv}: only {n} rows");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
