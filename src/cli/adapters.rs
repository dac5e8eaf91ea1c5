//! `drumdrive adapters`.

use crate::backends::gpu::list_adapters;

pub fn adapters() -> anyhow::Result<()> {
    let all = list_adapters();
    if all.is_empty() {
        println!("no GPU adapters found (install a Vulkan driver; lavapipe: Debian's mesa-vulkan-drivers)");
    }
    for a in all {
        println!(
            "{:>2}: {} [{}; {}{}] driver {} {}; SHADER_F64 {}",
            a.index,
            a.name,
            a.backend,
            a.device_type,
            if a.is_software { ", software" } else { "" },
            a.driver,
            a.driver_info,
            if a.f64 { "yes" } else { "no" }
        );
    }
    Ok(())
}
