//! Writes every FMU's documentation page to a directory, to look at without packaging:
//! `cargo run -p auv-fmu-model-description --example docs -- /tmp/docs`.

use model_description::tables::{autopilot, mission, plant, trivial};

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
            model_description::documentation_html(t),
        )?;
        println!("{}", d.join("index.html").display());
    }
    Ok(())
}
