//! The wingbeat database's index and interpolation on synthetic entries: the k-d tree against a
//! brute-force search, interpolation weights summing to 1, local linear regression reproducing
//! an affine function, clamping and extrapolation flags.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use wingfarm::db::{Feature, Features, Index, Interpolation, N_FEATURES, Normalizer};
use wingfarm::wingbeat::{N_PARAMS, WingbeatParams};

/// A box over four of the features (the others not varied).
fn ranges() -> Vec<(Feature, f64, f64)> {
    vec![
        (Feature::Speed, 8.0, 14.0),
        (Feature::Roll, -30.0, 30.0),
        (Feature::PitchRate, -40.0, 40.0),
        (Feature::DemandTurn, -45.0, 45.0),
    ]
}

fn random_features(rng: &mut StdRng, r: &[(Feature, f64, f64)]) -> Features {
    let mut f = [0.0; N_FEATURES];
    // Unvaried features get arbitrary values: they must not affect distances.
    for x in f.iter_mut() {
        *x = rng.random_range(-5.0..5.0);
    }
    for (feature, lo, hi) in r {
        f[feature.index()] = rng.random_range(*lo..*hi);
    }
    f
}

/// Entries whose parameter j is `value(j, u)` of the normalised features.
fn entries(
    n: usize,
    seed: u64,
    value: &dyn Fn(usize, &[f64; N_FEATURES]) -> f64,
) -> Vec<(usize, Features, WingbeatParams)> {
    let mut rng = StdRng::seed_from_u64(seed);
    let norm = Normalizer::new(&ranges());
    (0..n)
        .map(|i| {
            let f = random_features(&mut rng, &ranges());
            let u = norm.unit(&f);
            let mut p = WingbeatParams::neutral();
            for j in 0..N_PARAMS {
                p.values[j] = value(j, &u);
            }
            (i * 3 + 1, f, p)
        })
        .collect()
}

fn distance(a: &[f64; N_FEATURES], b: &[f64; N_FEATURES]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn the_kd_tree_finds_the_brute_force_neighbours() {
    let es = entries(2000, 1, &|_, _| 0.5);
    let norm = Normalizer::new(&ranges());
    let units: Vec<[f64; N_FEATURES]> = es.iter().map(|e| norm.unit(&e.1)).collect();
    let index = Index::new(norm.clone(), es.clone());
    let mut rng = StdRng::seed_from_u64(2);
    for _ in 0..200 {
        let q = random_features(&mut rng, &ranges());
        let uq = norm.unit(&q);
        let mut brute: Vec<(usize, f64)> = units
            .iter()
            .enumerate()
            .map(|(i, u)| (i, distance(u, &uq)))
            .collect();
        brute.sort_by(|a, b| a.1.total_cmp(&b.1));
        for k in [1, 4, 16] {
            let got = index.nearest(&q, k);
            assert_eq!(got.len(), k);
            for (j, (item, d)) in got.iter().enumerate() {
                // Same distances in order (ties could swap items; none at these random points).
                assert!(
                    (d - brute[j].1).abs() < 1e-12,
                    "k {k}, rank {j}: {d} vs {}",
                    brute[j].1
                );
                assert_eq!(index.entry(*item), es[brute[j].0].0);
            }
        }
    }
}

#[test]
fn interpolation_weights_sum_to_one_and_an_exact_hit_takes_all() {
    let es = entries(500, 3, &|j, u| {
        (0.3 + 0.1 * u[0] + 0.01 * j as f64).clamp(0.0, 1.0)
    });
    let index = Index::new(Normalizer::new(&ranges()), es.clone());
    let mut rng = StdRng::seed_from_u64(4);
    for _ in 0..50 {
        let q = random_features(&mut rng, &ranges());
        for method in [
            Interpolation::Nearest,
            Interpolation::Idw,
            Interpolation::Lwr,
        ] {
            let p = index.interpolate(&q, 12, method);
            let sum: f64 = p.neighbours.iter().map(|n| n.weight).sum();
            assert!((sum - 1.0).abs() < 1e-9, "{method:?}: weights sum to {sum}");
            assert_eq!(
                p.interpolation, method,
                "no fallback with 12 neighbours in 4-D"
            );
            assert!(p.extrapolated.is_empty());
            assert!(p.params.as_slice().iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }
    let (id, f, params) = &es[17];
    let p = index.interpolate(f, 4, Interpolation::Idw);
    assert_eq!(p.neighbours[0].entry, *id);
    assert_eq!(p.neighbours[0].weight, 1.0);
    assert_eq!(p.params, *params);
}

#[test]
fn local_linear_regression_reproduces_an_affine_function() {
    // y_j = a_j + b·u over the four varied features: LWR is exact for affine data, IDW is not.
    let affine = |j: usize, u: &[f64; N_FEATURES]| {
        0.2 + 0.01 * j as f64 + 0.1 * u[Feature::Speed.index()] - 0.05 * u[Feature::Roll.index()]
            + 0.08 * u[Feature::PitchRate.index()]
            + 0.03 * u[Feature::DemandTurn.index()]
    };
    let es = entries(400, 5, &affine);
    let norm = Normalizer::new(&ranges());
    let index = Index::new(norm.clone(), es);
    let mut rng = StdRng::seed_from_u64(6);
    let (mut lwr_err, mut idw_err) = (0.0f64, 0.0f64);
    for _ in 0..30 {
        let q = random_features(&mut rng, &ranges());
        let u = norm.unit(&q);
        let lwr = index.interpolate(&q, 16, Interpolation::Lwr);
        let idw = index.interpolate(&q, 16, Interpolation::Idw);
        for j in 0..N_PARAMS {
            lwr_err = lwr_err.max((lwr.params.values[j] - affine(j, &u)).abs());
            idw_err = idw_err.max((idw.params.values[j] - affine(j, &u)).abs());
        }
    }
    assert!(lwr_err < 1e-9, "LWR error on affine data {lwr_err}");
    assert!(
        idw_err > 1e-4,
        "IDW is not exact on affine data ({idw_err})"
    );
}

#[test]
fn too_few_neighbours_for_lwr_fall_back_to_idw() {
    let es = entries(100, 7, &|_, u| 0.4 + 0.1 * u[0]);
    let index = Index::new(Normalizer::new(&ranges()), es);
    let mut rng = StdRng::seed_from_u64(8);
    let q = random_features(&mut rng, &ranges());
    // 4 varied features need k ≥ 6.
    let p = index.interpolate(&q, 5, Interpolation::Lwr);
    assert_eq!(p.interpolation, Interpolation::Idw);
    assert_eq!(p.neighbours.len(), 5);
}

#[test]
fn a_query_outside_the_box_is_clamped_and_flagged() {
    let es = entries(300, 9, &|_, _| 0.5);
    let norm = Normalizer::new(&ranges());
    let index = Index::new(norm.clone(), es);
    let mut q = [0.0; N_FEATURES];
    q[Feature::Speed.index()] = 30.0; // above 14
    q[Feature::Roll.index()] = 0.0;
    let p = index.interpolate(&q, 4, Interpolation::Idw);
    assert_eq!(p.extrapolated, vec!["speed"]);
    // Clamped: the same neighbours as the query on the box's face.
    let mut on_face = q;
    on_face[Feature::Speed.index()] = 14.0;
    assert_eq!(index.nearest(&q, 4), index.nearest(&on_face, 4));
}

#[test]
fn entries_outside_the_box_widen_the_bounds_queries_are_clamped_to() {
    // A grown database's entries may lie outside the spec's box (`db grow`): queries are clamped
    // to the box widened to hold them, with the box's normalisation unchanged.
    let mut es = entries(300, 9, &|_, _| 0.5);
    let mut outside = es[0].1;
    outside[Feature::Speed.index()] = 20.0; // the box is [8, 14]
    es.push((7_000, outside, WingbeatParams::neutral()));
    let norm = Normalizer::new(&ranges()).covering(es.iter().map(|e| &e.1));
    assert_eq!(
        norm.unit(&outside),
        Normalizer::new(&ranges()).unit(&outside)
    );
    let (_, lo, hi) = norm.bounds().next().unwrap();
    assert_eq!((lo, hi), (8.0, 20.0));
    let index = Index::new(norm, es);
    // At the outside entry: found at distance 0, not flagged.
    let p = index.interpolate(&outside, 4, Interpolation::Idw);
    assert_eq!(p.neighbours[0].entry, 7_000);
    assert_eq!(p.neighbours[0].distance, 0.0);
    assert!(p.extrapolated.is_empty());
    // Beyond it: clamped onto the widened bounds and flagged.
    let mut beyond = outside;
    beyond[Feature::Speed.index()] = 26.0;
    let p = index.interpolate(&beyond, 4, Interpolation::Idw);
    assert_eq!(p.extrapolated, vec!["speed"]);
    assert_eq!(index.nearest(&beyond, 4), index.nearest(&outside, 4));
    assert!(
        (index.distance(&beyond) - 1.0).abs() < 1e-12,
        "6 m/s of a 6 m/s box beyond it"
    );
}

/// Every database spec the repository ships (`scenes/databases/*.toml`) or names a build of
/// (`benches/db_*.toml`) loads, and its flight scene is a file: a spec edited out of step with
/// the format fails here rather than in a half-hour build.
#[test]
fn shipped_database_specs_load() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut loaded = Vec::new();
    for (dir, prefix) in [("scenes/databases", ""), ("benches", "db_")] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                p.extension().is_some_and(|x| x == "toml")
                    && p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with(prefix))
            })
            .collect();
        files.sort();
        for p in files {
            let spec = wingfarm::db::DbSpec::load(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(
                spec.scene.is_file(),
                "{}: {}",
                p.display(),
                spec.scene.display()
            );
            assert!(
                spec.entries >= 1 && !spec.ranges.is_empty(),
                "{}",
                p.display()
            );
            loaded.push(p);
        }
    }
    // The three birds' specs and the four documented builds.
    assert!(loaded.len() >= 7, "{loaded:?}");
}
