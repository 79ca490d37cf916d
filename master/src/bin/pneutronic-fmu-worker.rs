//! `pneutronic-fmu-worker`: one FMU instance in a process of its own, for
//! `pneutronic run --isolate`. It speaks only to the master that started
//! it, over its stdin and stdout; it is not meant to be run by hand.

use std::io::{stdin, stdout, BufReader, BufWriter};
use std::process::ExitCode;

fn main() -> ExitCode {
    let input = BufReader::new(stdin().lock());
    let output = BufWriter::new(stdout().lock());
    match pneutronic::simulator::isolated::worker::serve(input, output) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pneutronic-fmu-worker: {e}");
            ExitCode::FAILURE
        }
    }
}
