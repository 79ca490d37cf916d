//! The values each run gets: their statistics, the grid's order, and that
//! they depend only on the spec, its seed and the run index.

use std::path::Path;

use pneutronic_sweep::Spec;

fn spec(text: &str) -> Spec {
    Spec::from_toml_str(text, Path::new(".")).unwrap()
}

fn column(spec: &Spec, k: usize) -> Vec<f64> {
    (0..spec.samples).map(|i| spec.sample(i)[k].1).collect()
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

const N: u64 = 20_000;

#[test]
fn uniform_values_lie_in_their_bounds_with_the_right_mean() {
    let s = spec(&format!(
        "samples = {N}\nseed = 3\n[[parameter]]\nname = \"mpl.m\"\nuniform = [1.0, 10.0]\n"
    ));
    let x = column(&s, 0);
    assert!(x.iter().all(|&v| (1.0..10.0).contains(&v)));
    let (mean, sd) = mean_sd(&x);
    // The mean of N uniforms on [a, b) has the standard error
    // (b - a) / sqrt(12 N); 5 of them bound a false failure below 1e-6.
    let se = 9.0 / (12.0 * N as f64).sqrt();
    assert!((mean - 5.5).abs() < 5.0 * se, "mean {mean}");
    // The sd of the law is (b - a) / sqrt(12) = 2.598; the sample sd's
    // standard error for a uniform is about sd * sqrt(0.8 / (4 N)).
    let law_sd = 9.0 / 12f64.sqrt();
    assert!(
        (sd - law_sd).abs() < 5.0 * law_sd * (0.8 / (4.0 * N as f64)).sqrt(),
        "sd {sd}"
    );
    // Every quarter of the range gets about a quarter of the runs
    // (binomial: sd = sqrt(N / 4 * 3 / 4)).
    for q in 0..4 {
        let lo = 1.0 + 2.25 * q as f64;
        let count = x.iter().filter(|&&v| v >= lo && v < lo + 2.25).count() as f64;
        let expected = N as f64 / 4.0;
        assert!(
            (count - expected).abs() < 5.0 * (expected * 0.75).sqrt(),
            "quarter {q}: {count}"
        );
    }
}

#[test]
fn normal_values_have_the_law_s_mean_and_sd() {
    let s = spec(&format!(
        "samples = {N}\nseed = 11\n[[parameter]]\nname = \"mpl.F_coulomb\"\n\
         normal = {{ mean = 20.0, sd = 3.0 }}\n"
    ));
    let x = column(&s, 0);
    let (mean, sd) = mean_sd(&x);
    // Standard errors: sd / sqrt(N) for the mean, sd / sqrt(2 N) for the
    // sample sd of a normal law.
    assert!(
        (mean - 20.0).abs() < 5.0 * 3.0 / (N as f64).sqrt(),
        "mean {mean}"
    );
    assert!(
        (sd - 3.0).abs() < 5.0 * 3.0 / (2.0 * N as f64).sqrt(),
        "sd {sd}"
    );
    // About 68.27 % within one sd (binomial sd of the share).
    let p = 0.6827;
    let share = x.iter().filter(|&&v| (v - 20.0).abs() < 3.0).count() as f64 / N as f64;
    assert!(
        (share - p).abs() < 5.0 * (p * (1.0 - p) / N as f64).sqrt(),
        "share {share}"
    );
}

#[test]
fn grids_combine_as_a_full_factorial_the_last_axis_fastest() {
    let s = spec(
        "[[parameter]]\nname = \"a.x\"\nvalues = [1.0, 2.0]\n\
         [[parameter]]\nname = \"b.y\"\ngrid = { from = 0.0, to = 1.0, points = 3 }\n",
    );
    assert_eq!(s.samples, 6);
    let cells: Vec<(f64, f64)> = (0..6)
        .map(|i| {
            let v = s.sample(i);
            (v[0].1, v[1].1)
        })
        .collect();
    assert_eq!(
        cells,
        [
            (1.0, 0.0),
            (1.0, 0.5),
            (1.0, 1.0),
            (2.0, 0.0),
            (2.0, 0.5),
            (2.0, 1.0)
        ]
    );
    // The grid's end point is the given one exactly, not a rounded sum.
    let s = spec("[[parameter]]\nname = \"a.x\"\ngrid = { from = 0.1, to = 0.7, points = 7 }\n");
    assert_eq!(s.sample(6)[0].1, 0.7);
}

#[test]
fn grid_cells_repeat_with_fresh_random_draws() {
    let s = spec(
        "samples = 6\n[[parameter]]\nname = \"a.x\"\nvalues = [1.0, 2.0, 3.0]\n\
         [[parameter]]\nname = \"b.y\"\nuniform = [0.0, 1.0]\n",
    );
    let v: Vec<Vec<(String, f64)>> = (0..6).map(|i| s.sample(i)).collect();
    assert_eq!(v[0][0].1, v[3][0].1);
    assert_ne!(v[0][1].1, v[3][1].1);
}

#[test]
fn a_run_s_values_depend_only_on_seed_and_index() {
    let text = "samples = 1000\nseed = 5\n[[parameter]]\nname = \"a.x\"\nuniform = [0.0, 1.0]\n\
                [[parameter]]\nname = \"a.z\"\nnormal = { mean = 0.0, sd = 1.0 }\n";
    let (a, b) = (spec(text), spec(text));
    // Drawn in another order, from another copy of the spec: the same bits.
    let forward: Vec<_> = (0..1000).map(|i| a.sample(i)).collect();
    let backward: Vec<_> = (0..1000).rev().map(|i| b.sample(i)).collect();
    for (i, v) in forward.iter().enumerate() {
        let w = &backward[999 - i];
        assert!(v.iter().zip(w).all(|(x, y)| x.1.to_bits() == y.1.to_bits()));
    }
    // Another seed draws other values.
    let c = spec(&text.replace("seed = 5", "seed = 6"));
    assert_ne!(c.sample(0)[0].1, a.sample(0)[0].1);
    // Runs do not share their draws.
    assert_ne!(a.sample(0)[0].1, a.sample(1)[0].1);
}

#[test]
fn a_follower_is_its_leader_scaled_and_offset() {
    let s = spec(
        "samples = 50\n[[parameter]]\nname = \"bec.y_p\"\nuniform = [0.1, 0.4]\n\
         [[parameter]]\nname = \"bec.y_r\"\nfollows = { parameter = \"bec.y_p\", offset = -0.05 }\n\
         [[parameter]]\nname = \"mpl.F_static\"\nfollows = { parameter = \"bec.y_p\", scale = 2.0 }\n",
    );
    for i in 0..50 {
        let v = s.sample(i);
        assert_eq!(v[1].1, v[0].1 - 0.05);
        assert_eq!(v[2].1, 2.0 * v[0].1);
    }
}
