//! A sweep packed for Dask workers (the system and its FMUs as one .ssp,
//! the spec naming it) gives the rows of the sweep run in place, bit for
//! bit: here a system outside the paper layer, its FMUs found by absolute
//! paths, split into chunks as the workers get them.

#[path = "../../master/tests/common/mod.rs"]
mod common;

use std::ops::ControlFlow;

use pneutronic_native::sweep::{pack, run_packed};
use pneutronic_sweep::{run_indices, Spec};

#[test]
fn packed_chunks_give_the_rows_of_the_sweep_in_place() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = common::gain_lag_system(dir.path(), 0.2);
    let text = format!(
        "system = \"{}\"\nsamples = 6\nseed = 3\n\
         [[parameter]]\nname = \"src.k\"\nuniform = [0.5, 2.0]\n\
         [[parameter]]\nname = \"lag1.tau\"\nnormal = {{ mean = 0.1, sd = 0.01 }}\n\
         [figures]\nfinal = [\"lag1.y\"]\n",
        system.display()
    );
    let spec = Spec::from_toml_str(&text, dir.path()).unwrap();
    let all: Vec<u64> = (0..6).collect();
    let in_place = run_indices(&spec, &all, 1, |_| ControlFlow::Continue(())).unwrap();

    let (worker_spec, ssp, samples) = pack(&text, dir.path()).unwrap();
    assert_eq!(samples, 6);
    // The worker's spec names only the packed system: nothing of this
    // machine's paths travels with it.
    assert!(
        !worker_spec.contains(&dir.path().display().to_string()),
        "{worker_spec}"
    );
    // Moved away from the files it was made of, as on another machine.
    drop(dir);
    let mut packed = run_packed(&worker_spec, &ssp, &[4, 5, 0]).unwrap();
    packed.extend(run_packed(&worker_spec, &ssp, &[1, 2, 3]).unwrap());
    packed.sort_by_key(|r| r.index);
    assert_eq!(packed.len(), in_place.len());
    for (a, b) in packed.iter().zip(&in_place) {
        assert!(a.same_bits(b), "{a:?}\n{b:?}");
    }
    assert!(
        in_place.iter().all(|r| r.status.name() == "done"),
        "{in_place:?}"
    );
}
