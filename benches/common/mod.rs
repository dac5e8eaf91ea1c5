//! What the GPU benchmarks share: their instances and their adapter.

use drumdrive::backends::gpu::{list_adapters, AdapterChoice, GpuContext};
use drumdrive::integration::InstanceInputs;
use drumdrive::model::teeth::ToothRecords;
use drumdrive::scenario::Scenario;
use std::path::Path;

/// `count` instances of the paper's dynamic case, form-error phase and sun mesh stiffness
/// varied per instance so that no two are alike.
pub fn paper_instances(count: usize) -> Vec<InstanceInputs> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-dynamic.toml");
    let scenario = Scenario::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let base = scenario.design();
    (0..count)
        .map(|i| {
            let mut design = base.clone();
            design.errors.phi = 1e-3 * i as f64;
            design.planetary.k_sp *= 1.0 + 1e-6 * i as f64;
            InstanceInputs {
                instance: i as u64,
                records: ToothRecords::from_design(&design),
                design,
                scalars: vec![],
                inclusions: vec![],
            }
        })
        .collect()
}

/// The first hardware adapter, else the first there is (lavapipe here), opened; `None`
/// without any.
pub fn open_adapter() -> Option<GpuContext> {
    let adapters = list_adapters();
    let adapter = adapters.iter().find(|a| !a.is_software).or(adapters.first())?;
    Some(GpuContext::new(&AdapterChoice::Index(adapter.index)).unwrap_or_else(|e| panic!("{e}")))
}
