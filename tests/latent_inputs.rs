//! Issue 14 item 1: every instance's inputs are a fixed-length vector of latent uniforms
//! ([`StudyPlan::latent`]) through [`StudyPlan::inputs_from_latent`], bit for bit, for every
//! kind of input: toleranced scalars (random, lhs, saltelli), tooth records (grade and
//! explicit distributions), and inclusions.

mod common;

use drumdrive::scenario::Scenario;
use drumdrive::study::plan::StudyPlan;

fn plan(path: &str, edits: &[(&str, &str)]) -> StudyPlan {
    let text = common::edited(std::fs::read_to_string(path).unwrap(), edits, path);
    let scenario = Scenario::from_toml_str(&text, path).unwrap_or_else(|e| panic!("{e}"));
    StudyPlan::new(&scenario.with_instances(40).unwrap()).unwrap()
}

/// Instances 0 … 39 through their latent vectors equal their inputs, and the vector has
/// the plan's dimension; returns d.
fn check(name: &str, plan: &StudyPlan) -> usize {
    let d = plan.latent_dim();
    for i in 0..plan.instances() {
        let u = plan.latent(i);
        assert_eq!(u.len(), d, "{name}");
        assert!(
            u.iter().all(|&x| x > 0.0 && x < 1.0),
            "{name}: latent values are uniforms"
        );
        let mut from_latent = plan.inputs_from_latent(&u).unwrap();
        from_latent.instance = i;
        let direct = plan.inputs(i).unwrap();
        assert!(from_latent == direct, "{name}, instance {i}");
    }
    d
}

#[test]
fn every_kind_of_input_comes_from_its_latent_uniforms() {
    let seam = "scenarios/seam-inclusions.toml";
    let d = check("seam (tolerances, grade 7, inclusions)", &plan(seam, &[]));
    // 7 tolerances; sun 20, ring 68 teeth × 3 fields, 4 planets × 24 teeth × 5 fields;
    // the count and 4 per slot for the cap at λ·T = 2.
    let inputs = plan(seam, &[]).inputs(0).unwrap();
    let teeth = 3 * (inputs.records.sun.len() + inputs.records.ring.len())
        + 5 * inputs.records.planets.iter().map(Vec::len).sum::<usize>();
    assert!(d > 7 + teeth, "d = {d}");
    eprintln!("seam-inclusions: d = {d} ({teeth} tooth fields)");
    check(
        "seam, lhs",
        &plan(seam, &[("design = \"random\" ", "design = \"lhs\" ")]),
    );
    check(
        "seam, saltelli",
        &plan(seam, &[("design = \"random\" ", "design = \"saltelli\" ")]),
    );
    // Explicit tooth-field distributions (the form deviation kept) and inclusions without
    // errors, on the CI scenario.
    let explicit = "[study.errors]\nf_pt = { dist = \"normal\", mean = 0.0, sd = 2.0e-6 }\n\
                    phi = { dist = \"uniform\", min = 0.0, max = 6.283 }\n\n\
                    [study.inclusions]\nrate = 20.0\namplitude = { dist = \"lognormal\", median = 0.5, gsd = 1.6 }\n\
                    width = { dist = \"uniform\", min = 0.002, max = 0.01 }\ntau = { dist = \"uniform\", min = 0.0, max = 0.3 }\n\n\
                    [fatigue]";
    let d = check(
        "gpu-validate (explicit errors, inclusions)",
        &plan("scenarios/gpu-validate.toml", &[("[fatigue]", explicit)]),
    );
    eprintln!("gpu-validate with explicit errors and inclusions: d = {d}");
}

#[test]
fn an_inclusion_count_above_the_cap_is_an_error() {
    let plan = plan("scenarios/seam-inclusions.toml", &[]);
    let mut u = plan.latent(0);
    let at = plan.latent_count_index().expect("the seam study has inclusions");
    assert_eq!(plan.latent_dim(), at + 1 + 4 * (plan.latent_dim() - at - 1) / 4);
    u[at] = 1.0 - 1e-16;
    let err = plan.inputs_from_latent(&u).unwrap_err().to_string();
    assert!(err.contains("above the cap"), "{err}");
}
