//! Prints the `modelDescription.xml` of every FMU table, each after a `==== <id> <guid>` line.
//!
//! The cross-platform test builds this for every platform it can run (linux64 natively, win64
//! under Wine) and compares the outputs byte for byte: the GUID and every start value must
//! not depend on the platform's floating-point library.

use auv_autopilot_fmu::table as autopilot;
use auv_mission_fmu::table as mission;
use auv_plant_fmu::table as plant;
use model_description::{guid, model_description_xml};
use trivial_fmu::table as trivial;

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
