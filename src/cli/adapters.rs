//! `drumdrive adapters`.

use std::process::ExitCode;

/// Lists the GPU adapters wgpu finds (exit 2 in a build without the GPU backend).
#[cfg(feature = "gpu")]
pub fn adapters() -> ExitCode {
    let all = crate::backends::gpu::list_adapters();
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
    ExitCode::SUCCESS
}

/// Lists the GPU adapters wgpu finds (exit 2 in a build without the GPU backend).
#[cfg(not(feature = "gpu"))]
pub fn adapters() -> ExitCode {
    eprintln!("error: {}", crate::backends::NO_GPU_BUILD);
    ExitCode::from(2)
}
