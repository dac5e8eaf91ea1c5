//! The physical design of one drive: every parameter of MODEL.md section 7, grouped as in
//! the scenario file. Plain data with serde derives (the scenario module reads it from TOML);
//! no derived quantities live here — [`crate::model::params`] computes those.
//!
//! SI units throughout, angles in rad. Each field's doc gives its unit, where MODEL.md uses
//! it and its physical range: what a real shearer's drum drive cannot fall outside of, with
//! the reason (the baseline of MODEL.md §7 is a 300 kW, 1140 V cutting unit; the ranges are
//! decades wider than any shearer, and narrow enough that f64 carries every derived quantity).
//! `scenario::validate` enforces them (physical values finite and > 0, dampings ≥ 0, unless a
//! field says otherwise).

use serde::{Deserialize, Serialize};

/// The motor's mechanical characteristic or dynamic model (MODEL.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotorModel {
    /// Dynamic d-q model with four flux-linkage states (§1b).
    Dq,
    /// Steady-state exact T-circuit through its Thévenin equivalent (§1a).
    Circuit,
    /// Steady-state Kloss formula from breakdown torque and slip (§1a).
    Kloss,
    /// Steady-state measured torque–speed table (§1a).
    Table,
}

/// Induction motor (MODEL.md §1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorDesign {
    /// Which motor model drives the shaft.
    pub model: MotorModel,
    /// Phase rms supply voltage `U`, V (1140 V line ⇒ 658.2 V phase), in [1, 1e4]: shearer
    /// motors run at 1140 V, 3.3 kV or 4.16 kV line (658 to 2400 V phase).
    pub u: f64,
    /// Supply frequency `f`, Hz, in [1, 400]: 50 or 60 Hz mains, 5 to 100 Hz from a converter;
    /// 400 Hz is an aircraft supply.
    pub f: f64,
    /// Pole pairs `p` (integer), 1 ..= `MAX_POLE_PAIRS` (24, 125 rpm at 50 Hz; cutting motors
    /// have 2).
    pub p: u32,
    /// Stator resistance `Rs`, Ω, in [1e-5, 100]: 0.036 Ω at 300 kW; megawatt machines have
    /// milliohms, motors of a few kW ohms.
    pub rs: f64,
    /// Referred rotor resistance `Rr`, Ω, in [1e-5, 100] (as `Rs`).
    pub rr: f64,
    /// Stator leakage inductance `Lls`, H, in [1e-6, 1] (1.14 mH at 300 kW).
    pub lls: f64,
    /// Referred rotor leakage inductance `Llr`, H, in [1e-6, 1].
    pub llr: f64,
    /// Magnetising inductance `Lm`, H, in [1e-5, 10] (34 mH at 300 kW; tens of henries
    /// belong to no motor that drives a drum).
    pub lm: f64,
    /// Kloss breakdown torque `Mk`, N·m, in [1, 1e6] (5240 N·m at 300 kW; 1e6 N·m is 200
    /// times that) (default: the circuit's breakdown torque, §9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mk: Option<f64>,
    /// Kloss breakdown slip `sk`, 1, in (0, 1]: breakdown lies between synchronous speed and
    /// standstill (0.07 for the baseline) (default: the circuit's breakdown slip, §9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sk: Option<f64>,
    /// Measured characteristic, required for `model = "table"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<TorqueTable>,
}

/// Measured torque–speed characteristic at the motor shaft (MODEL.md §1a, §9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueTable {
    /// Motor shaft speeds, rad/s, at least 2, finite and strictly increasing, in [−1e4, 1e4]
    /// (95 000 rpm either way; a 50 Hz two-pole-pair motor turns at 157 rad/s).
    pub speed: Vec<f64>,
    /// Electromagnetic torque at each speed (one per speed), N·m, finite, in [−1e6, 1e6] (as
    /// `mk`).
    pub torque: Vec<f64>,
}

/// Motor-side shafts and the parallel stage lumped on the motor shaft (MODEL.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftsDesign {
    /// Motor rotor plus parallel-stage inertia on the motor shaft `Jmpe`, kg·m², in
    /// [1e-3, 1e4] (8 kg·m² at 300 kW).
    pub j_mpe: f64,
    /// Parallel-stage ratio `imp` (motor speed over sun speed), 1, in [0.1, 100] (8.8; a
    /// parallel stage of two or three spur pairs reduces up to about 30).
    pub i_mp: f64,
    /// Motor-to-sun connection stiffness `kmpe`, referred to the sun side, N·m/rad, in
    /// [1e3, 1e10] (1e6 for the baseline's shafts and couplings).
    pub k_mpe: f64,
    /// Motor-to-sun connection damping `cmpe`, sun side, N·m·s/rad, in [0, 1e8] (1.9e3; 1e8
    /// is beyond critical for every stiffness and inertia in range).
    pub c_mpe: f64,
    /// Carrier-to-drum shaft stiffness `kpd`, N·m/rad, in [1e3, 1e11] (8e6).
    pub k_pd: f64,
    /// Carrier-to-drum shaft damping `cpd`, N·m·s/rad, in [0, 1e8] (2.8e4).
    pub c_pd: f64,
}

/// The cutting drum (MODEL.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrumDesign {
    /// Drum inertia `Jd`, kg·m², in [1, 1e5]: 1200 kg·m² for a 2 m, 5 t drum; 1e5 would be a
    /// 10 m drum.
    pub j: f64,
}

/// How the mesh stiffness is modelled (MODEL.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StiffnessModel {
    /// Per-pair parabolic stiffness over the contact zone: the stiffness jumps as pairs
    /// enter and leave (the paper's case).
    Fluctuating,
    /// Constant mean stiffness `k̄` ("fluctuation ignored").
    Mean,
}

/// Spur planetary stage: sun input, carrier output, ring held (MODEL.md §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetaryDesign {
    /// Sun teeth `zs`, 1 ..= `MAX_TEETH` (1000: a ring of 1000 teeth at a 6 mm module is 6 m
    /// across, wider than the drum).
    pub zs: u32,
    /// Planet teeth `zp`, 1 ..= `MAX_TEETH`.
    pub zp: u32,
    /// Ring teeth `zr`, 1 ..= `MAX_TEETH`; must equal `zs + 2·zp`.
    pub zr: u32,
    /// Number of planets `N`, 1 ≤ N ≤ `MAX_PLANETS`; `(zs + zr)/N` must be an integer (equal
    /// spacing) and adjacent planets' tip circles must not overlap.
    pub n: u32,
    /// Module `m`, m, in [1e-4, 0.1] (8 mm; shearer planetary stages have 6 to 16 mm, ISO 54
    /// ends at 50 mm).
    pub module: f64,
    /// Pressure angle `α`, rad, in (0, π/2) (20° = 0.3490658503988659).
    pub alpha: f64,
    /// Face width, m, in [1e-3, 2] (0.12 m). Not used by the torsional model; kept for stress
    /// post-processing.
    pub face_width: f64,
    /// Sun–planet contact ratio `εE`, in [1, `MAX_PAIRS`); computed from the geometry (§2)
    /// when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps_sp: Option<f64>,
    /// Planet–ring contact ratio `εI`, in [1, `MAX_PAIRS`); computed from the geometry (§2)
    /// when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps_pr: Option<f64>,
    /// Mean sun–planet mesh stiffness `k̄E`, N/m, in [1e6, 1e12]: ISO 6336's `cγ` of about
    /// 20 N/(mm·µm) over a face of up to 2 m is 4e10 N/m (the baseline's 2.4e9).
    pub k_sp: f64,
    /// Mean planet–ring mesh stiffness `k̄I`, N/m, in [1e6, 1e12] (as `k_sp`).
    pub k_pr: f64,
    /// Mesh damping ratio `ζm`, 1, in [0, 1]: `cm = 2·ζm·sqrt(k̄·me)` (0.02 to 0.1 for gear
    /// meshes; a mesh is never damped beyond critical).
    pub zeta_m: f64,
    /// Single-pair stiffness shape factor `a`, 1 (in [0, 1)).
    pub shape_a: f64,
    /// Tip-relief length `ξr` as a fraction of the contact zone, 1 (in [0, 0.5]).
    pub tip_relief: f64,
    /// Phase `γrs` of a planet's ring mesh against its sun mesh, mesh cycles, in [−1, 1]:
    /// only its fraction matters, and [−1, 1] holds every phase either way round (default 0).
    #[serde(default)]
    pub gamma_rs: f64,
    /// Backlash `b`, m, in (0, 0.01]: gear backlash is tenths of a millimetre, 10 mm would be
    /// a broken tooth; absent: no back-side contact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash: Option<f64>,
    /// Fluctuating (per-pair) or mean mesh stiffness.
    pub stiffness: StiffnessModel,
    /// Sun inertia `Js`, kg·m², in [1e-5, 1e4] (0.05); the same range for every gear and
    /// the carrier: a gear of 1e4 kg·m² is a 4 m, 5 t wheel.
    pub j_s: f64,
    /// Planet inertia about its own axis `Jp`, kg·m², in [1e-5, 1e4] (0.15).
    pub j_p: f64,
    /// Ring inertia `Jr`, kg·m², in [1e-5, 1e4] (5.0).
    pub j_r: f64,
    /// Carrier inertia `Jc` (without the planets' masses), kg·m², in [1e-5, 1e4] (3.0).
    pub j_c: f64,
    /// Planet mass `mp`, kg, in [0.01, 1e4]: 28 kg; the planets of a wind turbine's gearbox
    /// weigh about a tonne.
    pub m_p: f64,
    /// Ring support torsional stiffness `kθr`, N·m/rad, in [1e3, 1e12] (1e9).
    pub k_ring: f64,
    /// Ring support torsional damping `cθr`, N·m·s/rad, in [0, 1e8] (7.07e3).
    pub c_ring: f64,
}

/// Which gear a tooth-error override addresses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Gear {
    Sun,
    Planet,
    Ring,
}

/// Which flank of a planet tooth (MODEL.md §3: a planet tooth meets the sun on one flank and
/// the ring on the other).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Flank {
    Sun,
    Ring,
}

/// Tooth profile errors (MODEL.md §2): `e_t(ξ) = f_pt[t] + f_fα[t]·sin(2πξ + φ[t])`.
/// The defaults apply to every tooth and flank; `tooth` entries override single teeth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorsDesign {
    /// Profile form deviation amplitude `f_fα`, m, in [0, 1e-3] (sine amplitude, not
    /// peak-to-peak): ISO 1328-1 class 11 allows about 80 µm at an 8 mm module; 1 mm is a
    /// broken flank.
    pub f_fa: f64,
    /// Pitch deviation `f_pt`, m, in [−1e-3, 1e-3] (as `f_fa`).
    pub f_pt: f64,
    /// Phase `φ` of the form deviation, rad, in [−2π, 2π]: every phase either way round.
    pub phi: f64,
    /// Per-tooth overrides.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tooth: Vec<ToothError>,
}

/// One tooth's error record overriding the defaults (MODEL.md §2, §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToothError {
    /// The gear.
    pub gear: Gear,
    /// Planet number 1…N (required for planet teeth, not allowed for the others).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planet: Option<u32>,
    /// Tooth index 0…z−1, in the order the teeth come into mesh.
    pub tooth: u32,
    /// Planet flank for `f_fa` and `phi` (planets only; the pitch deviation is shared);
    /// absent: both flanks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flank: Option<Flank>,
    /// Pitch deviation, m, in [−1e-3, 1e-3] (replaces the default when given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_pt: Option<f64>,
    /// Form deviation amplitude, m, in [0, 1e-3] (replaces the default when given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_fa: Option<f64>,
    /// Form deviation phase, rad, in [−2π, 2π] (replaces the default when given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi: Option<f64>,
}

/// One load pulse of the seam hardness `h(t)` (MODEL.md §5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseDesign {
    /// Start time `tk`, s, ≥ 0; the pulse's end `tk + wk` within `MAX_STEPS` steps (the step
    /// counters' range).
    pub t: f64,
    /// Width `wk` (start of rise to end of fall), s, > 0.
    pub w: f64,
    /// Amplitude `Ak` relative to `M0`, 1, in (−1, 100] (1.0 doubles the load; rock bands and
    /// inclusions raise it a few times, 101 times the base load stalls any drive).
    pub a: f64,
    /// Rise (and fall) time `τk`, s; 0 is a rectangle; at most `wk/2`.
    #[serde(default)]
    pub tau: f64,
}

/// Drum load (MODEL.md §5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadDesign {
    /// Base load torque `M0`, N·m, in [1, 1e7] (70 kN·m at 300 kW; the largest shearer drums
    /// take a few hundred kN·m).
    pub m0: f64,
    /// Speed exponent `β`, 1, in [0, 5]: 0 is a load independent of speed, 1 a constant
    /// haulage speed (the chip thickness grows as the drum slows; 5 would be a load that
    /// rises 32-fold when the drum halves). β ≠ 0 needs a loaded steady state (base load
    /// below the breakdown torque).
    #[serde(default)]
    pub beta: f64,
    /// Pick-passing ripple amplitude `apick` relative to `M0`, 1, in [0, 1]: picks ripple the
    /// load, at 1 it touches zero once a pick (default 0).
    #[serde(default)]
    pub a_pick: f64,
    /// Picks per drum revolution `npick`, ≥ 1 when `a_pick > 0`, at most `MAX_PICKS` (1000;
    /// drums carry 30 to 80 picks).
    #[serde(default)]
    pub n_pick: u32,
    /// Load pulses.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pulse: Vec<PulseDesign>,
}

/// The whole drive: motor, shafts, planetary stage, drum, tooth errors, load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Design {
    pub motor: MotorDesign,
    pub shafts: ShaftsDesign,
    pub drum: DrumDesign,
    pub planetary: PlanetaryDesign,
    pub errors: ErrorsDesign,
    pub load: LoadDesign,
}

/// Integer-valued parameters by dotted path (tooth counts, planets, pole pairs, picks): they
/// cannot be toleranced by a continuous distribution.
pub const INTEGER_PARAMETER_PATHS: [&str; 6] = [
    "motor.p",
    "planetary.zs",
    "planetary.zp",
    "planetary.zr",
    "planetary.n",
    "load.n_pick",
];

/// A real (f64) scalar parameter of a [`Design`]: its dotted path as in the scenario file, the
/// unit tag of its study column name, and where it lives (`None`: an optional field not set).
struct RealParameter {
    path: &'static str,
    unit: &'static str,
    place: fn(&mut Design) -> Option<&mut f64>,
}

/// `real!(section.field, "unit")` for a plain field, `real!(section.field?, "unit")` for an
/// `Option<f64>` field.
macro_rules! real {
    ($section:ident . $field:ident, $unit:literal) => {
        RealParameter {
            path: concat!(stringify!($section), ".", stringify!($field)),
            unit: $unit,
            place: |d| Some(&mut d.$section.$field),
        }
    };
    ($section:ident . $field:ident ?, $unit:literal) => {
        RealParameter {
            path: concat!(stringify!($section), ".", stringify!($field)),
            unit: $unit,
            place: |d| d.$section.$field.as_mut(),
        }
    };
}

/// Every real scalar parameter, in the order of the scenario file. Unit tags: `v` volt, `hz`
/// hertz, `ohm`, `h` henry, `nm` N·m, `kgm2` kg·m², `nm_rad` N·m/rad, `nms_rad` N·m·s/rad,
/// `n_m` N/m, `m` metre, `rad`, `kg`, `1` dimensionless (`planetary.gamma_rs` is in mesh
/// cycles, also tagged `1`). The first load pulse's fields are `load.pulse1.t|w|a|tau` (when
/// the scenario has a pulse); other array elements (torque table points, tooth overrides,
/// further pulses) are not scalar parameters.
static REAL_PARAMETERS: [RealParameter; 45] = [
    real!(motor.u, "v"),
    real!(motor.f, "hz"),
    real!(motor.rs, "ohm"),
    real!(motor.rr, "ohm"),
    real!(motor.lls, "h"),
    real!(motor.llr, "h"),
    real!(motor.lm, "h"),
    real!(motor.mk?, "nm"),
    real!(motor.sk?, "1"),
    real!(shafts.j_mpe, "kgm2"),
    real!(shafts.i_mp, "1"),
    real!(shafts.k_mpe, "nm_rad"),
    real!(shafts.c_mpe, "nms_rad"),
    real!(shafts.k_pd, "nm_rad"),
    real!(shafts.c_pd, "nms_rad"),
    real!(drum.j, "kgm2"),
    real!(planetary.module, "m"),
    real!(planetary.alpha, "rad"),
    real!(planetary.face_width, "m"),
    real!(planetary.eps_sp?, "1"),
    real!(planetary.eps_pr?, "1"),
    real!(planetary.k_sp, "n_m"),
    real!(planetary.k_pr, "n_m"),
    real!(planetary.zeta_m, "1"),
    real!(planetary.shape_a, "1"),
    real!(planetary.tip_relief, "1"),
    real!(planetary.gamma_rs, "1"),
    real!(planetary.backlash?, "m"),
    real!(planetary.j_s, "kgm2"),
    real!(planetary.j_p, "kgm2"),
    real!(planetary.j_r, "kgm2"),
    real!(planetary.j_c, "kgm2"),
    real!(planetary.m_p, "kg"),
    real!(planetary.k_ring, "nm_rad"),
    real!(planetary.c_ring, "nms_rad"),
    real!(errors.f_fa, "m"),
    real!(errors.f_pt, "m"),
    real!(errors.phi, "rad"),
    real!(load.m0, "nm"),
    real!(load.beta, "1"),
    real!(load.a_pick, "1"),
    RealParameter {
        path: "load.pulse1.t",
        unit: "s",
        place: |d| d.load.pulse.first_mut().map(|p| &mut p.t),
    },
    RealParameter {
        path: "load.pulse1.w",
        unit: "s",
        place: |d| d.load.pulse.first_mut().map(|p| &mut p.w),
    },
    RealParameter {
        path: "load.pulse1.a",
        unit: "1",
        place: |d| d.load.pulse.first_mut().map(|p| &mut p.a),
    },
    RealParameter {
        path: "load.pulse1.tau",
        unit: "s",
        place: |d| d.load.pulse.first_mut().map(|p| &mut p.tau),
    },
];

fn real_parameter(path: &str) -> Option<&'static RealParameter> {
    REAL_PARAMETERS.iter().find(|p| p.path == path)
}

/// The dotted paths of every real scalar parameter (`motor.u`, …, `load.a_pick`), in file order.
pub fn real_parameter_paths() -> impl Iterator<Item = &'static str> {
    REAL_PARAMETERS.iter().map(|p| p.path)
}

/// The unit tag of real parameter `path` for column names (e.g. `"v"` for `motor.u`), `None`
/// if `path` is not a real scalar parameter.
pub fn real_parameter_unit(path: &str) -> Option<&'static str> {
    real_parameter(path).map(|p| p.unit)
}

impl Design {
    /// The real scalar parameter at dotted `path` (e.g. `"planetary.k_sp"`), in its SI unit;
    /// `None` if `path` is not a real scalar parameter, or is an optional one that is not set
    /// (`motor.mk`, `motor.sk`, `planetary.eps_sp`, `planetary.eps_pr`, `planetary.backlash`).
    pub fn real_parameter_mut(&mut self, path: &str) -> Option<&mut f64> {
        real_parameter(path).and_then(|p| (p.place)(self))
    }
}
