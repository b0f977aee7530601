//! Prints the modelDescription.xml (or, with `--html`, the documentation) of the sample table.

fn main() {
    let table = model_description::sample_table();
    if let Err(e) = model_description::check_table(&table) {
        eprintln!("{e}");
        std::process::exit(1);
    }
    if std::env::args().any(|a| a == "--html") {
        print!(
            "{}",
            model_description::documentation_html(&table, &model_description::Page::empty())
        );
    } else {
        print!("{}", model_description::model_description_xml(&table));
    }
}
