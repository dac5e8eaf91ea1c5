//! The GPU adapter and device, set up once per run.

use super::error::GpuError;
use std::sync::{Arc, Mutex};

/// Which adapter to use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AdapterChoice {
    /// A hardware adapter if there is one (discrete before integrated before virtual), else
    /// none: the caller falls back to the CPU.
    Auto,
    /// The first adapter whose name contains this text (case-insensitive).
    Name(String),
    /// The adapter at this index of [`list_adapters`].
    Index(usize),
}

/// One adapter as [`list_adapters`] reports it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterDescription {
    pub index: usize,
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    /// Whether it offers `SHADER_F64`.
    pub f64: bool,
    /// A software rasteriser (device type Cpu), such as lavapipe.
    pub is_software: bool,
}

impl AdapterDescription {
    fn new(index: usize, adapter: &wgpu::Adapter) -> Self {
        let info = adapter.get_info();
        AdapterDescription {
            index,
            name: info.name,
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver: info.driver,
            driver_info: info.driver_info,
            f64: adapter.features().contains(wgpu::Features::SHADER_F64),
            is_software: info.device_type == wgpu::DeviceType::Cpu,
        }
    }
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

fn adapters(instance: &wgpu::Instance) -> Vec<wgpu::Adapter> {
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
}

/// Every adapter of every backend, in a stable order (the indices of [`AdapterChoice::Index`]).
pub fn list_adapters() -> Vec<AdapterDescription> {
    adapters(&instance())
        .iter()
        .enumerate()
        .map(|(i, a)| AdapterDescription::new(i, a))
        .collect()
}

/// Rank of a hardware device type for [`AdapterChoice::Auto`]; `None` for software.
fn hardware_rank(t: wgpu::DeviceType) -> Option<u8> {
    match t {
        wgpu::DeviceType::DiscreteGpu => Some(0),
        wgpu::DeviceType::IntegratedGpu => Some(1),
        wgpu::DeviceType::VirtualGpu => Some(2),
        wgpu::DeviceType::Other | wgpu::DeviceType::Cpu => None,
    }
}

fn choose(mut all: Vec<wgpu::Adapter>, choice: &AdapterChoice) -> Result<wgpu::Adapter, GpuError> {
    let index = match choice {
        AdapterChoice::Auto => all
            .iter()
            .enumerate()
            .filter_map(|(i, a)| hardware_rank(a.get_info().device_type).map(|r| (r, i)))
            .min()
            .map(|(_, i)| i),
        AdapterChoice::Name(text) => {
            let text = text.to_lowercase();
            all.iter()
                .position(|a| a.get_info().name.to_lowercase().contains(&text))
        }
        AdapterChoice::Index(i) => (*i < all.len()).then_some(*i),
    };
    let asked = match choice {
        AdapterChoice::Auto => "a hardware adapter".to_string(),
        AdapterChoice::Name(text) => format!("name \"{text}\""),
        AdapterChoice::Index(i) => format!("index {i}"),
    };
    let described = match all.len() {
        0 => format!("asked for {asked}; wgpu lists none on this machine"),
        n => format!("asked for {asked}; none of the {n} listed matches"),
    };
    index.map(|i| all.swap_remove(i)).ok_or(GpuError::NoAdapter(described))
}

/// Errors the device reported outside an error scope, and its loss; shared with wgpu's
/// callbacks.
#[derive(Debug, Default)]
pub(crate) struct DeviceEvents {
    pub uncaptured: Mutex<Option<String>>,
    pub lost: Mutex<Option<String>>,
}

impl DeviceEvents {
    /// The first device loss or uncaptured error, as an error.
    pub fn check(&self) -> Result<(), GpuError> {
        if let Some(reason) = self.lost.lock().expect("not poisoned").clone() {
            return Err(GpuError::DeviceLost(reason));
        }
        match self.uncaptured.lock().expect("not poisoned").clone() {
            Some(message) => Err(GpuError::Validation(message)),
            None => Ok(()),
        }
    }
}

/// An adapter and its device with `SHADER_F64` where the adapter has it, and the adapter's
/// own limits (not WebGPU's defaults).
pub struct GpuContext {
    pub(crate) info: wgpu::AdapterInfo,
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    pub(crate) events: Arc<DeviceEvents>,
}

impl GpuContext {
    /// Opens the adapter `choice` selects.
    pub fn new(choice: &AdapterChoice) -> Result<GpuContext, GpuError> {
        let adapter = choose(adapters(&instance()), choice)?;
        let f64 = adapter.features().contains(wgpu::Features::SHADER_F64);
        let desc = wgpu::DeviceDescriptor {
            label: Some("drumdrive"),
            required_features: if f64 {
                wgpu::Features::SHADER_F64
            } else {
                wgpu::Features::empty()
            },
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) =
            pollster::block_on(adapter.request_device(&desc)).map_err(|e| GpuError::RequestDevice(e.to_string()))?;
        let events = Arc::new(DeviceEvents::default());
        let on_error = Arc::clone(&events);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            on_error
                .uncaptured
                .lock()
                .expect("not poisoned")
                .get_or_insert(e.to_string());
        }));
        let on_lost = Arc::clone(&events);
        device.set_device_lost_callback(move |reason, message| {
            on_lost
                .lost
                .lock()
                .expect("not poisoned")
                .get_or_insert(format!("{reason:?}: {message}"));
        });
        Ok(GpuContext {
            info: adapter.get_info(),
            device,
            queue,
            events,
        })
    }

    /// The adapter's name, driver, driver info, backend and device type.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// Whether the device runs f64 shaders (`SHADER_F64`).
    pub fn supports_f64(&self) -> bool {
        self.device.features().contains(wgpu::Features::SHADER_F64)
    }

    /// Whether the adapter is a software rasteriser (device type Cpu), such as lavapipe.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// The device's limits.
    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }
}

/// Waits for submission `index` (all work when `None`), then reports any device loss or
/// uncaptured error.
pub(crate) fn wait(
    device: &wgpu::Device,
    events: &DeviceEvents,
    index: Option<wgpu::SubmissionIndex>,
) -> Result<(), GpuError> {
    device
        .poll(wgpu::PollType::Wait {
            submission_index: index,
            timeout: None,
        })
        .map_err(|e| GpuError::DeviceLost(e.to_string()))?;
    events.check()
}

/// The contents of `buffer` (with `COPY_SRC`) as `T`s, after the work submitted before.
pub(crate) fn read_buffer<T: bytemuck::Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    events: &DeviceEvents,
    buffer: &wgpu::Buffer,
) -> Result<Vec<T>, GpuError> {
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read back"),
        size: buffer.size(),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, buffer.size());
    let index = queue.submit([encoder.finish()]);
    let (send, receive) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        // The receiver waits below; it cannot be gone.
        let _ = send.send(r);
    });
    wait(device, events, Some(index))?;
    receive
        .recv()
        .map_err(|e| GpuError::Readback(e.to_string()))?
        .map_err(|e| GpuError::Readback(e.to_string()))?;
    let view = staging
        .get_mapped_range(..)
        .map_err(|e| GpuError::Readback(format!("{e:?}")))?;
    let out = bytemuck::pod_collect_to_vec(&view);
    drop(view);
    staging.unmap();
    Ok(out)
}
