//! Expansion: run id → the run's scene and parameter cells, a pure function of the campaign.
//!
//! **Run-id order.** `run_id = grid_index × K + sample`, with K the Monte-Carlo samples per grid
//! point (1 without Monte Carlo) and `sample` in `0..K`. `grid_index` enumerates the product of
//! the axes row-major in the order the axes are listed: the first axis varies slowest, the last
//! fastest. Axes sharing a `zip` label step together and count as one factor, placed where the
//! first of them is listed.
//!
//! **Random streams.** Run `run_id` draws from ChaCha8 seeded with the campaign seed
//! (`seed_from_u64(seed)`) on stream `run_id` (`set_stream(run_id)`), one draw after the other in
//! the order the dispersions are listed. Nothing else feeds the stream, so any subset of runs
//! (a shard, a resume, a single run re-expanded for debugging) gets identical parameters.
//!
//! **Perturbation seeds.** A run whose scene has a density perturbation
//! (`atmosphere.perturbation.sigma > 0`) without an `atmosphere.perturbation.seed` gets one
//! drawn from its own stream after the dispersions (63 bits, a TOML integer): each run sees
//! its own field, the same one whatever thread or shard runs it and on resume, and the
//! dispersions' draws are those of the campaign without the perturbation. Likewise a
//! multi-pass run with per-pass density dispersion (`aerobraking.pass_density_sigma > 0`)
//! without an `aerobraking.seed` gets the next draw as its seed: every run its own sequence of
//! pass densities.

use rand::rngs::ChaCha8Rng;
use rand::{Rng, SeedableRng};

use super::spec::{Apply, Campaign};
use crate::error::SpecError;
use crate::scene::{SceneSpec, paths};
use crate::table::Value;
use crate::table::params;

/// One expanded run.
#[derive(Debug, Clone)]
pub struct RunParams {
    /// Run id.
    pub run_id: u64,
    /// Grid point.
    pub grid_index: u64,
    /// Sample at the grid point.
    pub sample: u64,
    /// The run's full scene tree.
    pub tree: toml::Value,
    /// The run's parameter cells, in [`Campaign::params`] order.
    pub cells: Vec<Value>,
    /// The deserialised and validated scene spec, or why the parameters are invalid.
    pub spec: Result<SceneSpec, SpecError>,
}

/// The random stream of a run.
pub fn rng_for(seed: u64, run_id: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run_id);
    rng
}

fn number(v: Option<&toml::Value>) -> Option<f64> {
    match v {
        Some(toml::Value::Float(f)) => Some(*f),
        Some(toml::Value::Integer(i)) => Some(*i as f64),
        _ => None,
    }
}

/// Expands one run: grid values, then the Monte-Carlo draws, then the scene spec.
pub fn expand(c: &Campaign, run_id: u64) -> RunParams {
    expand_on(c, run_id, c.grid_tree(run_id / c.samples()))
}

/// Expands run `run_id` on `tree` in place of its grid point's tree: the run's Monte-Carlo
/// draws (its own stream, the same values as [`expand`]) applied to `tree`, then the scene spec.
/// A study that first moves a searched parameter of the grid point's tree (`target`'s success
/// ladder sets the periapse, then the periapse offset draw is added to it) gets the campaign's
/// samples about its own value; with `tree = c.grid_tree(grid_index)` this is [`expand`].
pub(crate) fn expand_on(c: &Campaign, run_id: u64, mut tree: toml::Value) -> RunParams {
    let grid_index = run_id / c.samples();
    let sample = run_id % c.samples();
    let mut problem: Option<SpecError> = None;
    let mut rng = rng_for(c.seed(), run_id);
    for (i, d) in c.dispersions().iter().enumerate() {
        let draw = d.law.sample(&mut rng);
        let current = number(paths::get(&tree, &d.path));
        let value = match (d.apply, current) {
            (Apply::Absolute, _) => draw,
            (Apply::Offset, Some(v)) => v + draw,
            (Apply::Factor, Some(v)) => v * draw,
            (_, None) => {
                problem.get_or_insert_with(|| {
                    SpecError::new(
                        format!("monte_carlo.dispersions[{i}]"),
                        &d.path,
                        "a parameter with a value to offset or scale",
                    )
                });
                continue;
            }
        };
        let cell = if d.integer && value.is_finite() && value.abs() < 9.0e18 {
            toml::Value::Integer(value.round() as i64)
        } else {
            toml::Value::Float(value)
        };
        let _ = paths::set(&mut tree, &d.path, cell);
    }
    for field in SEEDED {
        fill_seed(&mut rng, &mut tree, field);
    }
    let cells = c
        .params()
        .iter()
        .map(|p| params::cell(&tree, &p.path, p.dtype))
        .collect();
    let spec = match problem {
        Some(e) => Err(e),
        None => SceneSpec::from_toml_value(tree.clone()),
    };
    RunParams {
        run_id,
        grid_index,
        sample,
        tree,
        cells,
        spec,
    }
}

/// The random fields a run draws from a seed, as (sigma path, seed path): the atmosphere's
/// perturbation (issue 32) and a multi-pass run's per-pass densities (issue 31).
const SEEDED: [(&str, &str); 2] = [
    (
        "atmosphere.perturbation.sigma",
        "atmosphere.perturbation.seed",
    ),
    ("aerobraking.pass_density_sigma", "aerobraking.seed"),
];

/// Gives a run whose random field is on (its sigma > 0) and has no seed its own: the next
/// draw of its stream `rng` after the dispersions, field by field in [`SEEDED`] order (module
/// doc, "Perturbation seeds").
fn fill_seed(rng: &mut ChaCha8Rng, tree: &mut toml::Value, (sigma, seed): (&str, &str)) {
    let on = number(paths::get(tree, sigma)).is_some_and(|s| s > 0.0);
    if !on || paths::get(tree, seed).is_some() {
        return;
    }
    let drawn = (rng.next_u64() >> 1) as i64;
    let _ = paths::set(tree, seed, toml::Value::Integer(drawn));
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
[orbiter]
mass_kg = 1000.0
[probe]
mass_kg = 500.0
[tether]
length_m = 1000.0
diameter_m = 0.002
segments = 2
[orbit]
periapse_altitude_m = 200000.0
eccentricity = 0.1
[run]
duration_s = 10.0
"#;

    fn campaign(extra: &str) -> Campaign {
        Campaign::from_text(&campaign_text(extra), None).unwrap()
    }

    fn campaign_text(extra: &str) -> String {
        let mut text = String::from("name = \"t\"\nseed = 5\n");
        text.push_str(extra);
        text.push_str("\n[base_scene]\n");
        // Inline base: re-root the base scene's tables under base_scene.
        for line in BASE.lines() {
            if let Some(t) = line.strip_prefix('[') {
                text.push_str(&format!("[base_scene.{t}\n"));
            } else {
                text.push_str(line);
                text.push('\n');
            }
        }
        text
    }

    #[test]
    fn row_major_with_zip_and_samples() {
        let c = campaign(
            r#"
[[axes]]
path = "tether.length_m"
values = [1000.0, 2000.0]
[[axes]]
path = "tether.segments"
values = [2, 3, 4]
zip = "z"
[[axes]]
path = "probe.mass_kg"
values = [100, 200, 300]
zip = "z"
[monte_carlo]
samples = 2
[[monte_carlo.dispersions]]
path = "orbit.periapse_altitude_m"
distribution = "normal"
apply = "offset"
mean = 0.0
sigma = 100.0
"#,
        );
        assert_eq!(c.grid_points(), 6);
        assert_eq!(c.run_count(), 12);
        let p = expand(&c, 9); // grid 4 = (length 1, zip 1), sample 1
        assert_eq!((p.grid_index, p.sample), (4, 1));
        assert_eq!(
            paths::get(&p.tree, "tether.length_m"),
            Some(&toml::Value::Float(2000.0))
        );
        assert_eq!(
            paths::get(&p.tree, "tether.segments"),
            Some(&toml::Value::Integer(3))
        );
        assert_eq!(
            paths::get(&p.tree, "probe.mass_kg"),
            Some(&toml::Value::Float(200.0))
        );
        // Same stream whenever expanded; different runs differ.
        let again = expand(&c, 9);
        assert_eq!(p.tree, again.tree);
        assert_ne!(
            paths::get(&expand(&c, 8).tree, "orbit.periapse_altitude_m"),
            paths::get(&p.tree, "orbit.periapse_altitude_m")
        );
    }

    /// Issue 32: a perturbed run without a field seed gets one from its own stream, after the
    /// dispersions: the same on every expansion, different between runs, and the dispersions'
    /// draws are those of the same campaign without the perturbation. A given seed is kept.
    #[test]
    fn perturbed_runs_get_their_own_field_seed() {
        let draws = r#"
[monte_carlo]
samples = 4
[[monte_carlo.dispersions]]
path = "orbit.periapse_altitude_m"
distribution = "normal"
apply = "offset"
mean = 0.0
sigma = 100.0
"#;
        let plain = campaign(draws);
        let perturbed = campaign(&format!(
            "[set]\n\"atmosphere.perturbation.sigma\" = 0.2\n{draws}"
        ));
        let seed = |c: &Campaign, i| {
            paths::get(&expand(c, i).tree, "atmosphere.perturbation.seed").cloned()
        };
        let seeds: Vec<_> = (0..4).map(|i| seed(&perturbed, i).unwrap()).collect();
        for i in 0..4u64 {
            assert_eq!(seed(&perturbed, i).as_ref(), Some(&seeds[i as usize]));
            assert_eq!(seed(&plain, i), None, "no perturbation, no seed");
            let h =
                |c: &Campaign| paths::get(&expand(c, i).tree, "orbit.periapse_altitude_m").cloned();
            assert_eq!(h(&plain), h(&perturbed), "run {i}'s draw");
            assert!(expand(&perturbed, i).spec.is_ok());
        }
        assert!((1..4).all(|i| seeds[i] != seeds[0]), "{seeds:?}");
        let fixed = campaign(&format!(
            "[set]\n\"atmosphere.perturbation.sigma\" = 0.2\n\"atmosphere.perturbation.seed\" = 7\n{draws}"
        ));
        assert_eq!(seed(&fixed, 3), Some(toml::Value::Integer(7)));
    }

    /// Issue 31: a multi-pass run with dispersed pass densities and no `aerobraking.seed` gets
    /// one from its own stream (different between runs, the same on every expansion), also
    /// when the section comes with the base scene (whose serialised tree must not carry a
    /// seed); a given seed is kept.
    #[test]
    fn multi_pass_runs_get_their_own_pass_density_seed() {
        let section = "[set]\n\"atmosphere.model\" = \"exponential\"\n\
            \"aerobraking.target_apoapse_altitude_m\" = 1e6\n\
            \"aerobraking.pass_density_sigma\" = 0.2\n";
        let axis =
            "[[axes]]\npath = \"tether.length_m\"\nvalues = [1000.0, 1100.0, 1200.0, 1300.0]\n";
        let c = campaign(&format!("{section}{axis}"));
        let seed = |c: &Campaign, i| paths::get(&expand(c, i).tree, "aerobraking.seed").cloned();
        let seeds: Vec<_> = (0..4).map(|i| seed(&c, i).expect("a seed")).collect();
        assert!((1..4).all(|i| seeds[i] != seeds[0]), "{seeds:?}");
        assert_eq!(seed(&c, 2).as_ref(), Some(&seeds[2]));
        assert!(expand(&c, 1).spec.is_ok());
        let fixed = campaign(&format!("{section}\"aerobraking.seed\" = 7\n{axis}"));
        assert_eq!(seed(&fixed, 3), Some(toml::Value::Integer(7)));
    }

    #[test]
    fn integer_paths_get_integers() {
        let c = campaign(
            r#"
[[axes]]
path = "tether.segments"
linspace = { start = 2, stop = 6, num = 3 }
"#,
        );
        let v: Vec<_> = (0..3)
            .map(|i| paths::get(&expand(&c, i).tree, "tether.segments").cloned())
            .collect();
        assert_eq!(
            v,
            vec![
                Some(toml::Value::Integer(2)),
                Some(toml::Value::Integer(4)),
                Some(toml::Value::Integer(6))
            ]
        );
    }

    #[test]
    fn issue16_non_integer_linspace_of_an_integer_path_is_refused() {
        // 2, 3.5, 5 used to become 2, 4, 5 (rounded); a scene refuses 3.5 segments.
        let text = campaign_text(
            r#"
[[axes]]
path = "tether.segments"
linspace = { start = 2, stop = 5, num = 3 }
"#,
        );
        let e = Campaign::from_text(&text, None).unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.value.as_str()),
            ("axes[0].linspace[1]", "3.5")
        );
    }
}
