//! Writes every FMU's documentation page to a directory, to look at without packaging:
//! `cargo run -p xtask --example docs -- /tmp/docs`.

use auv_autopilot_fmu::table as autopilot;
use auv_mission_fmu::table as mission;
use auv_plant_fmu::table as plant;
use trivial_fmu::table as trivial;

fn main() -> std::io::Result<()> {
    let dir =
        std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "docs-out".into()));
    for t in [
        plant::plant_table(),
        autopilot::autopilot_table(),
        mission::mission_table(),
        trivial::trivial_table(),
    ] {
        let d = dir.join(t.model_identifier);
        std::fs::create_dir_all(&d)?;
        std::fs::write(
            d.join("index.html"),
            model_description::documentation_html(t, &pages::page(t.model_identifier)),
        )?;
        println!("{}", d.join("index.html").display());
    }
    Ok(())
}
