//! Backends that integrate the model: [`cpu`] is the f64 reference (rayon across instances),
//! [`gpu`] runs the WGSL twins of its files (`shaders/`, under the same names) through wgpu.

pub mod cpu;
pub mod gpu;
