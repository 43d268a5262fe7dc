//! `usm-cli`: runs ultrasonic-motor control scenarios.

fn main() {
    eprintln!("usm-cli: not yet implemented; see the README");
    std::process::exit(2);
}
