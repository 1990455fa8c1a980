//! Prints the simulated Spinbot data file the project ships:
//! `cargo run --example spinbot_data > data/spinbotdata.txt`.
fn main() -> Result<(), rlbook::spinbot_sim::SimError> {
    print!("{}", rlbook::spinbot_sim::simulate(&Default::default())?);
    Ok(())
}
