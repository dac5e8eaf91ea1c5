//! Backends that integrate the model: [`cpu`] is the f64 reference (rayon across instances).
//! The WGSL twins of its files live in `shaders/` under the same names.

pub mod cpu;
