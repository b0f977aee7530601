//! Prints the `modelDescription.xml` of every FMU table, each after a `==== <id> <guid>` line.
//!
//! The cross-platform test builds this for every platform it can run (linux64 natively, win64
//! under Wine) and compares the outputs byte for byte: the GUID and every start value must
//! not depend on the platform's floating-point library.

use model_description::tables::{autopilot, mission, plant, trivial};
use model_description::{guid, model_description_xml};

fn main() {
    for table in [
        plant::plant_table(),
        trivial::trivial_table(),
        autopilot::autopilot_table(),
        mission::mission_table(),
    ] {
        println!("==== {} {}", table.model_identifier, guid(table));
        print!("{}", model_description_xml(table));
    }
}
