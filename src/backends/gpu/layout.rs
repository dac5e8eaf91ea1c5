//! Host twins of the WGSL buffer structs: `#[repr(C)]`, `Pod`, generic over the shader
//! precision, field for field as in `shaders/**/*.wgsl` (each struct names its file). The test
//! `tests/gpu.rs` checks every size and member offset against the assembled module by
//! reflection ([`mismatches`]).

use crate::model::planetary::MAX_PLANETS;
use crate::model::real::Real;
use bytemuck::Pod;
use std::mem::{offset_of, size_of};

/// The precision a shader runs in: `f32` or `f64` (`alias real` in `shaders/model/real.wgsl`).
pub trait GpuReal: Real + Pod {
    /// The WGSL type name.
    const WGSL: &'static str;
}

impl GpuReal for f32 {
    const WGSL: &'static str = "f32";
}

impl GpuReal for f64 {
    const WGSL: &'static str = "f64";
}

/// Invocations per workgroup of the entry points (`@workgroup_size(WORKGROUP_SIZE)` in the
/// shaders).
pub const WORKGROUP_SIZE: u32 = 64;

/// A host struct's size and member offsets, bytes, and the name of its WGSL twin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostLayout {
    pub wgsl: &'static str,
    pub size: usize,
    pub fields: Vec<(&'static str, usize)>,
}

/// Size of a `Pod` type (a compile-time check that a field is `Pod`).
const fn pod_size<T: Pod>() -> usize {
    size_of::<T>()
}

/// Defines a `#[repr(C)]` buffer struct (generic over `R: GpuReal` when written `Name<R>`),
/// implements `Pod` for it after checking at compile time, in both precisions, that it has
/// no padding, and gives its [`HostLayout`].
macro_rules! gpu_struct {
    ($(#[$doc:meta])* $name:ident<R> { $($(#[$fdoc:meta])* $field:ident: $ty:ty,)* }) => {
        $(#[$doc])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, Default)]
        pub struct $name<R: GpuReal> {
            $($(#[$fdoc])* pub $field: $ty,)*
        }
        // SAFETY: `repr(C)`, every field `Pod` (`pod_size` demands it), no padding (asserted
        // below for both precisions).
        unsafe impl<R: GpuReal> bytemuck::Zeroable for $name<R> {}
        unsafe impl<R: GpuReal> bytemuck::Pod for $name<R> {}
        impl<R: GpuReal> $name<R> {
            const FIELD_BYTES: usize = 0 $(+ pod_size::<$ty>())*;
            /// Size and member offsets, and the WGSL twin's name.
            pub fn layout() -> HostLayout {
                HostLayout {
                    wgsl: stringify!($name),
                    size: size_of::<Self>(),
                    fields: vec![$((stringify!($field), offset_of!(Self, $field)),)*],
                }
            }
        }
        const _: () = assert!(
            $name::<f32>::FIELD_BYTES == size_of::<$name<f32>>()
                && $name::<f64>::FIELD_BYTES == size_of::<$name<f64>>(),
            concat!(stringify!($name), " has padding")
        );
    };
    ($(#[$doc:meta])* $name:ident { $($(#[$fdoc:meta])* $field:ident: $ty:ty,)* }) => {
        $(#[$doc])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $($(#[$fdoc])* pub $field: $ty,)*
        }
        impl $name {
            /// Size and member offsets, and the WGSL twin's name.
            pub fn layout() -> HostLayout {
                HostLayout {
                    wgsl: stringify!($name),
                    size: size_of::<Self>(),
                    fields: vec![$((stringify!($field), offset_of!(Self, $field)),)*],
                }
            }
        }
    };
}

gpu_struct! {
    /// `shaders/model/params.wgsl`: constants of the mechanics (MODEL.md §3, §4, §6).
    Mechanics<R> {
        i_mp: R,
        km: R,
        ks: R,
        kp: R,
        rbs: R,
        rbp: R,
        rbr: R,
        rc_cos: R,
        j_mpe: R,
        j_s: R,
        j_p: R,
        j_r: R,
        j_carrier: R,
        j_d: R,
        k_mpe: R,
        c_mpe: R,
        k_pd: R,
        c_pd: R,
        k_ring: R,
        c_ring: R,
        zs_2pi: R,
        zp_2pi: R,
        zr_2pi: R,
        two_pi_zr: R,
    }
}

gpu_struct! {
    /// `shaders/model/params.wgsl`: the motor law (MODEL.md §1); `kind` is one of the `MOTOR_*`
    /// constants.
    MotorLaw<R> {
        omega_s: R,
        sk_stall: R,
        c: R,
        rth: R,
        rr: R,
        x: R,
        mk: R,
        sk: R,
        u_sd: R,
        rs: R,
        omega_e: R,
        p: R,
        lr_d: R,
        lm_d: R,
        ls_d: R,
        u: R,
        xls: R,
        xlr: R,
        xm: R,
        kind: u32,
        has_currents: u32,
    }
}

/// `MotorLaw::kind` of the circuit motor. This and the other constants the shaders use by
/// name are generated into every assembled module (`shaders::SHARED_CONSTANTS`).
pub const MOTOR_CIRCUIT: u32 = 0;
/// `MotorLaw::kind` of the Kloss motor.
pub const MOTOR_KLOSS: u32 = 1;
/// `MotorLaw::kind` of the d-q motor.
pub const MOTOR_DQ: u32 = 2;

gpu_struct! {
    /// `shaders/model/params.wgsl`: one mesh kind (MODEL.md §2).
    MeshLaw<R> {
        inv_eps: R,
        k_hat: R,
        k_mean: R,
        shape_a: R,
        relief: R,
        c_mesh: R,
        c_over_k: R,
        backlash: R,
        pairs: u32,
        has_backlash: u32,
        mean_variant: u32,
        pad: u32,
    }
}

gpu_struct! {
    /// `shaders/model/params.wgsl`: drum load constants and the instance's slice of the pulse
    /// buffer (MODEL.md §5).
    LoadLaw<R> {
        m0: R,
        beta: R,
        omega_d0: R,
        omega_floor: R,
        pick: R,
        n_pick: R,
        zr: i32,
        pulse_first: u32,
        pulse_count: u32,
        pad: u32,
    }
}

gpu_struct! {
    /// `shaders/model/params.wgsl`: the references the statistics accumulate deviations from.
    StatReference<R> {
        motor_speed: R,
        drum_speed: R,
        motor_torque: R,
        sun_torque: R,
        force: R,
        current_amp: R,
        isd: R,
        pad: R,
    }
}

gpu_struct! {
    /// `shaders/model/params.wgsl`: one instance's parameters.
    InstanceParams<R> {
        mech: Mechanics<R>,
        motor: MotorLaw<R>,
        sp: MeshLaw<R>,
        pr: MeshLaw<R>,
        load: LoadLaw<R>,
        reference: StatReference<R>,
        gamma_s: [R; 8],
        gamma_r: [R; 8],
        max_compression: R,
        dt: R,
        sun_offset: [i32; 8],
        ring_offset: [i32; 8],
        planet_ring_offset: i32,
        planets: u32,
        zs: u32,
        zp: u32,
        zr: u32,
        teeth_base: u32,
    }
}

gpu_struct! {
    /// `shaders/model/mesh.wgsl`: one tooth's profile error `pt + a·sin 2πξ + b·cos 2πξ`, m.
    ToothError<R> {
        pt: R,
        a: R,
        b: R,
    }
}

gpu_struct! {
    /// `shaders/model/load.wgsl`: one pulse, its corners as (step, fraction of a step).
    Pulse<R> {
        start_frac: R,
        end_frac: R,
        tau_steps: R,
        amplitude: R,
        start_step: i32,
        end_step: i32,
    }
}

gpu_struct! {
    /// `shaders/model/state.wgsl`: Φ = cycles + (hi·2³² + lo)·2⁻⁶⁴ mesh cycles.
    Phase {
        cycles: i32,
        hi: u32,
        lo: u32,
    }
}

/// `InstanceState::status` while integrating (`RUNNING` in the shaders).
pub const RUNNING: u32 = 0;
/// `InstanceState::status` after divergence at state `n`.
pub const DIVERGED: u32 = 1;
/// `InstanceState::status` after a dispatch that ended before the steps it was asked for:
/// the step guard fails the run.
pub const SHORT: u32 = 2;
/// `InstanceState::status` after a stall at state `n` inside the window (issue 10 item 6).
pub const STALLED: u32 = 3;

gpu_struct! {
    /// `shaders/model/state.wgsl`: one instance's integration state between dispatches; `y` in the
    /// layout of `MAX_PLANETS` planets.
    InstanceState<R> {
        y: [[R; 4]; 8],
        phase: Phase,
        n: u32,
        pulse_cursor: u32,
        status: u32,
        dispatches: u32,
        short_completed: u32,
        short_expected: u32,
        limited_steps: u32,
        pad: [u32; 6],
    }
}

gpu_struct! {
    /// `shaders/stats/window.wgsl`: the statistics window, state indices.
    Window {
        n_pre: u32,
        n_from: u32,
        n_to: u32,
        pad: u32,
    }
}

/// `Extreme::step` and the other step fields before any value (`NONE` in the shaders): a
/// step index no run reaches.
pub const NONE: u32 = u32::MAX;

gpu_struct! {
    /// `shaders/stats/window.wgsl`: a running maximum or minimum.
    Extreme<R> {
        value: R,
        step: u32,
        index: u32,
        frac: R,
    }
}

gpu_struct! {
    /// `shaders/model/mesh.wgsl`: a mesh's branch held over a sub-step (MODEL.md §10).
    MeshBranch<R> {
        cycle: i32,
        sides: u32,
        lo: R,
        hi: R,
    }
}

gpu_struct! {
    /// `shaders/model/rhs.wgsl`: every branch of an evaluation (kept in `Crest`).
    Branches<R> {
        sp: [MeshBranch<R>; 8],
        pr: [MeshBranch<R>; 8],
        floor: u32,
        pad: u32,
    }
}

gpu_struct! {
    /// `shaders/backends/crest.wgsl`: the quantities the dense output refines.
    Quantities<R> {
        sp: [R; 8],
        pr: [R; 8],
        motor_speed: R,
        drum_speed: R,
        motor_torque: R,
        sun_torque: R,
        amp: R,
        isd: R,
    }
}

gpu_struct! {
    /// `shaders/backends/crest.wgsl`: an instance's previous piece, kept between dispatches.
    Crest<R> {
        y0: [[R; 4]; 8],
        d0: [[R; 4]; 8],
        y1: [[R; 4]; 8],
        d1: [[R; 4]; 8],
        branches: Branches<R>,
        qa: Quantities<R>,
        qb: Quantities<R>,
        c0: R,
        c1: R,
        hold: R,
        pad_real: R,
        valid: u32,
        n: u32,
        phi_int: i32,
        pad: [u32; 3],
    }
}

gpu_struct! {
    /// `shaders/stats/window.wgsl`: sums of deviations over the steady reference.
    SteadySums<R> {
        motor_speed: R,
        drum_speed: R,
        motor_torque: R,
        sun_torque: R,
        sp_force: R,
        pr_force: R,
        current_amp: R,
        isd: R,
    }
}

gpu_struct! {
    /// `shaders/stats/window.wgsl`: a mesh as the separation count last saw it.
    Tracker {
        cycle: i32,
        contact: u32,
    }
}

gpu_struct! {
    /// `shaders/stats/window.wgsl`: one instance's statistics being accumulated.
    Accumulator<R> {
        steady: SteadySums<R>,
        peak_sp: Extreme<R>,
        peak_pr: Extreme<R>,
        min_motor_speed: Extreme<R>,
        min_drum_speed: Extreme<R>,
        peak_motor_torque: Extreme<R>,
        peak_sun_torque: Extreme<R>,
        peak_current_amp: Extreme<R>,
        peak_isd: Extreme<R>,
        steady_count: u32,
        recovery_step: u32,
        separations_sp: u32,
        separations_pr: u32,
        stall_step: u32,
        trackers_valid: u32,
        trackers_sp: [Tracker; 8],
        trackers_pr: [Tracker; 8],
    }
}

gpu_struct! {
    /// `shaders/backends/run.wgsl`: what one dispatch does (the uniform buffer).
    Control {
        window: Window,
        count: u32,
        steps_per_dispatch: u32,
        n_stop: u32,
        record_every: u32,
        row_base: u32,
        row_count: u32,
        probe_passes: u32,
        pad: u32,
    }
}

gpu_struct! {
    /// `shaders/model/observe.wgsl`: one recorded row of a time series.
    ObservationRow<R> {
        motor_speed: R,
        drum_speed: R,
        motor_torque: R,
        drum_load: R,
        sun_torque: R,
        carrier_torque: R,
        slip: R,
        isd: R,
        isq: R,
        pad: R,
        sp: [R; 8],
        pr: [R; 8],
    }
}

gpu_struct! {
    /// `shaders/fatigue/levels.wgsl`: a signal's levels as the quantiser uses them.
    Levels {
        lo: f32,
        inv_w: f32,
        count: u32,
        pad: u32,
    }
}

gpu_struct! {
    /// `shaders/fatigue/sn.wgsl`: an S–N curve; `miner` is one of the `MINER_*` constants.
    SnCurve {
        k: f32,
        n_knee: f32,
        limit: f32,
        miner: u32,
    }
}

/// `SnCurve::miner` of the original Miner rule (`MINER_ORIGINAL` in the shaders).
pub const MINER_ORIGINAL: u32 = 0;
/// `SnCurve::miner` of the elementary Miner rule.
pub const MINER_ELEMENTARY: u32 = 1;
/// `SnCurve::miner` of Haibach's rule.
pub const MINER_HAIBACH: u32 = 2;

gpu_struct! {
    /// `shaders/fatigue/sn.wgsl`: tooth stresses per force and the tooth S–N curves.
    ToothSn {
        c_f: f32,
        c_h: f32,
        pad0: u32,
        pad1: u32,
        bending: SnCurve,
        contact: SnCurve,
    }
}

gpu_struct! {
    /// `shaders/fatigue/flanks.wgsl`: what the tooth accounting of a chunk needs.
    ToothControl {
        sn: ToothSn,
        levels: Levels,
        hist_base: u32,
        stride: u32,
        damage: u32,
        pad: u32,
    }
}

gpu_struct! {
    /// `shaders/fatigue/record.wgsl`: what fatigue counts, for a whole chunk (a uniform buffer).
    FatigueControl {
        mesh: Levels,
        sun_shaft: Levels,
        drum_shaft: Levels,
        teeth: ToothControl,
        signals: u32,
        stack_words: u32,
        cells: u32,
        shaft_damage: u32,
        n_from: u32,
        n_to: u32,
        pad0: u32,
        pad1: u32,
    }
}

gpu_struct! {
    /// `shaders/fatigue/engagement.wgsl`: the pairs of one mesh in the zone and their peaks so far.
    EngagementTrack<R> {
        cycle: i32,
        in_zone: u32,
        peak: [R; 4],
    }
}

/// Signals rainflow-counted per instance at most: the mesh forces of every planet's two
/// meshes and the two shaft torques.
pub const MAX_SIGNALS: usize = 2 * MAX_PLANETS + 2;

gpu_struct! {
    /// `shaders/fatigue/record.wgsl`: one instance's fatigue state between dispatches.
    FatigueAcc<R> {
        shaft_damage: [R; 2],
        tracks_sp: [EngagementTrack<R>; 8],
        tracks_pr: [EngagementTrack<R>; 8],
        residue_len: [u32; MAX_SIGNALS],
        clamped: [u32; MAX_SIGNALS],
        tooth_clamped: [u32; 4],
    }
}

gpu_struct! {
    /// `shaders/tests/rainflow_signal.wgsl`: one dispatch of the rainflow test kernel.
    SignalControl {
        levels: Levels,
        signals: u32,
        length: u32,
        first: u32,
        count: u32,
        stack_words: u32,
        cells: u32,
        pad0: u32,
        pad1: u32,
    }
}

/// Every host struct shared with the shaders, in precision `R`.
pub fn host_layouts<R: GpuReal>() -> Vec<HostLayout> {
    vec![
        Mechanics::<R>::layout(),
        MotorLaw::<R>::layout(),
        MeshLaw::<R>::layout(),
        LoadLaw::<R>::layout(),
        StatReference::<R>::layout(),
        InstanceParams::<R>::layout(),
        ToothError::<R>::layout(),
        Pulse::<R>::layout(),
        Phase::layout(),
        InstanceState::<R>::layout(),
        Window::layout(),
        Extreme::<R>::layout(),
        MeshBranch::<R>::layout(),
        Branches::<R>::layout(),
        Quantities::<R>::layout(),
        Crest::<R>::layout(),
        SteadySums::<R>::layout(),
        Tracker::layout(),
        Accumulator::<R>::layout(),
        Control::layout(),
        ObservationRow::<R>::layout(),
        Levels::layout(),
        SnCurve::layout(),
        ToothSn::layout(),
        ToothControl::layout(),
        FatigueControl::layout(),
        EngagementTrack::<R>::layout(),
        FatigueAcc::<R>::layout(),
    ]
}

/// How the WGSL struct named `host.wgsl` in `module` differs from `host`: its size (naga's
/// [`naga::proc::Layouter`], which is also the array stride here since WGSL rounds a
/// struct's size up to its alignment), its member names, order and offsets. Empty when they
/// agree.
pub fn mismatches(module: &naga::Module, host: &HostLayout) -> Vec<String> {
    let mut layouter = naga::proc::Layouter::default();
    if let Err(e) = layouter.update(module.to_ctx()) {
        return vec![format!("layout of the module: {e}")];
    }
    let Some((handle, ty)) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(host.wgsl)) else {
        return vec![format!("no WGSL struct {}", host.wgsl)];
    };
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        return vec![format!("WGSL type {} is not a struct", host.wgsl)];
    };
    let mut out = Vec::new();
    let layout = &layouter[handle];
    if layout.to_stride() as usize != host.size || layout.size as usize != host.size {
        out.push(format!(
            "{}: WGSL size {} (stride {}), host size {}",
            host.wgsl,
            layout.size,
            layout.to_stride(),
            host.size
        ));
    }
    let wgsl: Vec<(&str, usize)> = members
        .iter()
        .map(|m| (m.name.as_deref().unwrap_or("?"), m.offset as usize))
        .collect();
    if wgsl != host.fields {
        out.push(format!(
            "{}: WGSL members {wgsl:?}, host fields {:?}",
            host.wgsl, host.fields
        ));
    }
    out
}
