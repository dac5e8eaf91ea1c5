//! Induction motor (MODEL.md §1): the exact T-equivalent circuit and its Thévenin torque
//! (§1a), the Kloss curve, a measured table, and the dynamic d-q model (§1b).
//!
//! The circuit analysis runs in `f64` with complex numbers once per parameter set; the
//! per-step laws ([`SteadyLaw`], [`DqLaw`]) are generic over [`Real`]; the d-q law's
//! equations over [`Number`], so the CPU lanes compute them too (`rhs_lanes.rs`).

use super::design::{MotorDesign, MotorModel};
use super::equations::Number;
use super::real::Real;
use nalgebra::Complex;

type C64 = Complex<f64>;

/// The T-equivalent circuit at supply frequency with its Thévenin equivalent seen from the
/// rotor (MODEL.md §1a). All reactances are `X = ωe·L`, Ω.
#[derive(Debug, Clone, PartialEq)]
pub struct Circuit {
    /// Phase rms voltage, V.
    pub u: f64,
    /// Electrical angular frequency `ωe = 2πf`, rad/s.
    pub omega_e: f64,
    /// Synchronous mechanical speed `ωs = ωe/p`, rad/s.
    pub omega_s: f64,
    /// Pole pairs.
    pub p: f64,
    pub rs: f64,
    pub rr: f64,
    pub xls: f64,
    pub xlr: f64,
    pub xm: f64,
    /// Thévenin resistance `Rth`, Ω.
    pub rth: f64,
    /// Thévenin reactance `Xth`, Ω.
    pub xth: f64,
    /// Thévenin voltage `Uth`, V rms.
    pub uth: f64,
}

impl Circuit {
    /// Builds the circuit of a motor design (MODEL.md §1a).
    pub fn new(m: &MotorDesign) -> Self {
        let omega_e = 2.0 * std::f64::consts::PI * m.f;
        let p = m.p as f64;
        let (xls, xlr, xm) = (omega_e * m.lls, omega_e * m.llr, omega_e * m.lm);
        let jxm = C64::new(0.0, xm);
        let zs = C64::new(m.rs, xls);
        let zth = jxm * zs / C64::new(m.rs, xls + xm);
        let uth = m.u * xm / C64::new(m.rs, xls + xm).norm();
        Circuit {
            u: m.u,
            omega_e,
            omega_s: omega_e / p,
            p,
            rs: m.rs,
            rr: m.rr,
            xls,
            xlr,
            xm,
            rth: zth.re,
            xth: zth.im,
            uth,
        }
    }

    /// Slip `s = (ωs − ωm)/ωs` at motor speed `ωm` (rad/s).
    pub fn slip(&self, omega_m: f64) -> f64 {
        (self.omega_s - omega_m) / self.omega_s
    }

    /// Electromagnetic torque `Mm(s)`, N·m, Thévenin form of MODEL.md §1a (smooth through
    /// `s = 0`, valid for `s < 0`).
    pub fn torque(&self, s: f64) -> f64 {
        let x = self.xth + self.xlr;
        3.0 * self.uth * self.uth * self.rr * s / (self.omega_s * ((self.rth * s + self.rr).powi(2) + s * s * x * x))
    }

    /// Breakdown slip `sk = Rr / sqrt(Rth² + (Xth + Xlr)²)` (MODEL.md §9).
    pub fn breakdown_slip(&self) -> f64 {
        self.rr / libm::hypot(self.rth, self.xth + self.xlr)
    }

    /// Breakdown torque `Mk = 3·Uth² / (2·ωs·(Rth + sqrt(Rth² + (Xth + Xlr)²)))`, N·m
    /// (MODEL.md §9).
    pub fn breakdown_torque(&self) -> f64 {
        3.0 * self.uth * self.uth / (2.0 * self.omega_s * (self.rth + libm::hypot(self.rth, self.xth + self.xlr)))
    }

    /// Rotor branch admittance `1/(Rr/s + jXlr) = s/(Rr + j·s·Xlr)`, S (finite at s = 0).
    fn rotor_admittance(&self, s: f64) -> C64 {
        C64::new(s, 0.0) / C64::new(self.rr, s * self.xlr)
    }

    /// Stator and rotor phasor currents (rms, voltage phasor real) at slip `s`: `Is` and the
    /// current `I′r` flowing from the magnetising node into the `Rr/s` branch (MODEL.md §1a).
    pub fn currents(&self, s: f64) -> (C64, C64) {
        let y_par = C64::new(0.0, -1.0 / self.xm) + self.rotor_admittance(s);
        let z = C64::new(self.rs, self.xls) + C64::new(1.0, 0.0) / y_par;
        let is = C64::new(self.u, 0.0) / z;
        let v_node = is / y_par;
        let ir = v_node * self.rotor_admittance(s);
        (is, ir)
    }

    /// Peak stator current space vector `isd + j·isq = √2·Is` at slip `s`, A (MODEL.md §1b).
    pub fn stator_current_dq(&self, s: f64) -> (f64, f64) {
        let is = self.currents(s).0 * std::f64::consts::SQRT_2;
        (is.re, is.im)
    }
}

/// Steady-state mechanical characteristic evaluated each stage (MODEL.md §1a).
#[derive(Debug, Clone, PartialEq)]
pub enum SteadyLaw<T> {
    /// Thévenin form `Mm = c·s / ((Rth·s + Rr)² + s²·X²)` with `c = 3·Uth²·Rr/ωs`,
    /// `X = Xth + Xlr`.
    Circuit { c: T, rth: T, rr: T, x: T },
    /// Kloss `Mm = 2·Mk / (s/sk + sk/s)`, written `2·Mk·sk·s / (s² + sk²)` (zero at s = 0).
    Kloss { mk: T, sk: T },
    /// Table: motor speeds (rad/s, increasing) and torques (N·m), linear interpolation.
    Table { speed: Vec<T>, torque: Vec<T> },
}

/// A motor speed outside the measured table (MODEL.md §9: an error, also mid-run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutsideTable {
    /// The motor speed asked for, rad/s.
    pub speed: f64,
}

impl<T: Real> SteadyLaw<T> {
    /// Torque at slip `s` and motor speed `omega_m` (the table is indexed by speed), with the
    /// table interval `segment` held when given (MODEL.md §10: a breakpoint is a branch):
    /// returns the torque, the interval used and, for a held interval, whether the speed has
    /// left it. Outside the table the end value (natural) or the held line's extension is
    /// returned together with the offending speed.
    #[inline]
    pub fn torque(&self, s: T, omega_m: T, segment: Option<u32>) -> (T, Option<OutsideTable>, u32, bool) {
        match self {
            SteadyLaw::Circuit { c, rth, rr, x } => {
                let a = *rth * s + *rr;
                let b = s * *x;
                (*c * s / (a * a + b * b), None, 0, false)
            }
            SteadyLaw::Kloss { mk, sk } => {
                let two = T::of(2.0);
                (two * *mk * *sk * s / (s * s + *sk * *sk), None, 0, false)
            }
            SteadyLaw::Table { speed, torque } => interpolate(speed, torque, omega_m, segment),
        }
    }
}

/// Linear interpolation in a strictly increasing table on interval `i − 1 … i` (the natural
/// one, or `held`); outside the table the end value (natural) and the speed. A held interval
/// is left when `x ≥ xs[i]` with an interval above, or `x < xs[i − 1]` with one below.
fn interpolate<T: Real>(xs: &[T], ys: &[T], x: T, held: Option<u32>) -> (T, Option<OutsideTable>, u32, bool) {
    let last = xs.len() - 1;
    let outside = !(x >= xs[0] && x <= xs[last]);
    let i = match held {
        Some(i) => i as usize,
        None if outside => {
            let end = if x < xs[0] { ys[0] } else { ys[last] };
            return (end, Some(OutsideTable { speed: x.f64() }), 1, false);
        }
        None => xs.partition_point(|&v| v <= x).clamp(1, last),
    };
    let w = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    let left = held.is_some() && ((i < last && x >= xs[i]) || (i > 1 && x < xs[i - 1]));
    let out = outside.then(|| OutsideTable { speed: x.f64() });
    (ys[i - 1] + w * (ys[i] - ys[i - 1]), out, i as u32, left)
}

/// The dynamic d-q model in the synchronous frame, d axis on the stator voltage (MODEL.md §1b).
#[derive(Debug, Clone, PartialEq)]
pub struct DqLaw<T> {
    /// Stator d voltage `u_sd = √2·U`, V (`u_sq = 0`).
    pub u_sd: T,
    pub rs: T,
    pub rr: T,
    /// `ωe`, rad/s.
    pub omega_e: T,
    /// Pole pairs.
    pub p: T,
    /// `Lr/D`, `Lm/D`, `Ls/D`, 1/H, with `D = Ls·Lr − Lm²`.
    pub lr_d: T,
    pub lm_d: T,
    pub ls_d: T,
}

/// Flux linkages `[ψsd, ψsq, ψrd, ψrq]`, Wb.
pub type Fluxes<T> = [T; 4];

/// Stator currents `(isd, isq)` from the fluxes, A: `is = (Lr·ψs − Lm·ψr)/D`.
#[inline(always)]
pub fn stator_currents<T: Number>(law: &DqLaw<T>, psi: &Fluxes<T>) -> (T, T) {
    (
        law.lr_d * psi[0] - law.lm_d * psi[2],
        law.lr_d * psi[1] - law.lm_d * psi[3],
    )
}

impl<T: Number> DqLaw<T> {
    /// Flux derivatives, Wb/s, and electromagnetic torque, N·m, at motor speed `omega_m`,
    /// rad/s (MODEL.md §1b); in scalars by `rhs.rs`, in lanes by `rhs_lanes.rs`.
    #[inline(always)]
    pub fn derivatives(&self, psi: &Fluxes<T>, omega_m: T) -> (Fluxes<T>, T) {
        let (isd, isq) = stator_currents(self, psi);
        let ird = self.ls_d * psi[2] - self.lm_d * psi[0];
        let irq = self.ls_d * psi[3] - self.lm_d * psi[1];
        let slip_w = self.omega_e - self.p * omega_m;
        let d = [
            self.u_sd - self.rs * isd + self.omega_e * psi[1],
            -self.rs * isq - self.omega_e * psi[0],
            -self.rr * ird + slip_w * psi[3],
            -self.rr * irq - slip_w * psi[2],
        ];
        let torque = T::constant(1.5) * self.p * (psi[0] * isq - psi[1] * isd);
        (d, torque)
    }
}

/// The motor as the integrator sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum MotorLaw<T> {
    Steady(SteadyLaw<T>),
    Dq(DqLaw<T>),
}

/// Resolved motor: its circuit (always defined: the d-q model and the defaults need it), the
/// law the integrator evaluates, and the breakdown slip used for stall detection.
#[derive(Debug, Clone, PartialEq)]
pub struct Motor<T> {
    pub circuit: Circuit,
    pub law: MotorLaw<T>,
    /// Synchronous speed `ωs`, rad/s.
    pub omega_s: T,
    /// Breakdown slip of the characteristic in use, 1 (MODEL.md §9).
    pub sk: f64,
    /// Whether the model yields stator currents (circuit and d-q do, Kloss and table do not).
    pub has_currents: bool,
}

impl Motor<f64> {
    /// Resolves a motor design; `table` must be validated (increasing speeds, ≥ 2 points).
    pub fn new(m: &MotorDesign) -> Self {
        let circuit = Circuit::new(m);
        let (law, sk) = match m.model {
            MotorModel::Circuit => (MotorLaw::Steady(circuit_law(&circuit)), circuit.breakdown_slip()),
            MotorModel::Kloss => {
                let sk = m.sk.unwrap_or_else(|| circuit.breakdown_slip());
                let mk = m.mk.unwrap_or_else(|| circuit.breakdown_torque());
                (MotorLaw::Steady(SteadyLaw::Kloss { mk, sk }), sk)
            }
            MotorModel::Table => {
                let t = m.table.as_ref().expect("validated: table motor has a table");
                let law = SteadyLaw::Table {
                    speed: t.speed.clone(),
                    torque: t.torque.clone(),
                };
                let sk = table_breakdown_slip(&circuit, &t.speed, &t.torque);
                (MotorLaw::Steady(law), sk)
            }
            MotorModel::Dq => {
                let ls = m.lls + m.lm;
                let lr = m.llr + m.lm;
                let d = ls * lr - m.lm * m.lm;
                let law = DqLaw {
                    u_sd: std::f64::consts::SQRT_2 * m.u,
                    rs: m.rs,
                    rr: m.rr,
                    omega_e: circuit.omega_e,
                    p: circuit.p,
                    lr_d: lr / d,
                    lm_d: m.lm / d,
                    ls_d: ls / d,
                };
                (MotorLaw::Dq(law), circuit.breakdown_slip())
            }
        };
        let has_currents = matches!(m.model, MotorModel::Circuit | MotorModel::Dq);
        Motor {
            omega_s: circuit.omega_s,
            circuit,
            law,
            sk,
            has_currents,
        }
    }

    /// Steady-state torque of the characteristic in use at slip `s` (the circuit for the d-q
    /// motor, MODEL.md §9), N·m; `None` outside a table.
    pub fn steady_torque(&self, s: f64) -> Option<f64> {
        match &self.law {
            MotorLaw::Steady(law) => match law.torque(s, self.omega_s * (1.0 - s), None) {
                (t, None, ..) => Some(t),
                (_, Some(_), ..) => None,
            },
            MotorLaw::Dq(_) => Some(self.circuit.torque(s)),
        }
    }

    /// Slip of the loaded steady state: the root of `Mm(s) = torque` on the stable branch
    /// `0 ≤ s < sk` (MODEL.md §9), by bisection to machine precision. `None` when the torque
    /// exceeds the characteristic's breakdown torque (no stable steady state).
    pub fn steady_slip(&self, torque: f64) -> Option<f64> {
        let f = |s: f64| self.steady_torque(s).map(|m| m - torque);
        let (mut lo, mut hi) = (0.0, self.sk);
        if f(lo)? > 0.0 || f(hi)? < 0.0 {
            return None;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid)? < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let s = 0.5 * (lo + hi);
        (s < self.sk).then_some(s)
    }

    /// Rounds the per-stage law to another precision.
    pub fn cast<T: Real>(&self) -> Motor<T> {
        let law = match &self.law {
            MotorLaw::Steady(SteadyLaw::Circuit { c, rth, rr, x }) => MotorLaw::Steady(SteadyLaw::Circuit {
                c: T::of(*c),
                rth: T::of(*rth),
                rr: T::of(*rr),
                x: T::of(*x),
            }),
            MotorLaw::Steady(SteadyLaw::Kloss { mk, sk }) => MotorLaw::Steady(SteadyLaw::Kloss {
                mk: T::of(*mk),
                sk: T::of(*sk),
            }),
            MotorLaw::Steady(SteadyLaw::Table { speed, torque }) => MotorLaw::Steady(SteadyLaw::Table {
                speed: speed.iter().map(|&v| T::of(v)).collect(),
                torque: torque.iter().map(|&v| T::of(v)).collect(),
            }),
            MotorLaw::Dq(d) => MotorLaw::Dq(DqLaw {
                u_sd: T::of(d.u_sd),
                rs: T::of(d.rs),
                rr: T::of(d.rr),
                omega_e: T::of(d.omega_e),
                p: T::of(d.p),
                lr_d: T::of(d.lr_d),
                lm_d: T::of(d.lm_d),
                ls_d: T::of(d.ls_d),
            }),
        };
        Motor {
            circuit: self.circuit.clone(),
            law,
            omega_s: T::of(self.omega_s),
            sk: self.sk,
            has_currents: self.has_currents,
        }
    }

    /// Start-up fluxes ("no-load flux", MODEL.md §1b): rotor currents zero,
    /// `is = u_s/(Rs + jωe·Ls)`, `ψs = Ls·is`, `ψr = Lm·is`.
    pub fn no_load_flux(m: &MotorDesign) -> Fluxes<f64> {
        let c = Circuit::new(m);
        let ls = m.lls + m.lm;
        let is = C64::new(std::f64::consts::SQRT_2 * m.u, 0.0) / C64::new(m.rs, c.omega_e * ls);
        let (ps, pr) = (is * ls, is * m.lm);
        [ps.re, ps.im, pr.re, pr.im]
    }

    /// Fluxes of the loaded steady state at slip `s` (MODEL.md §1b): `is = √2·Is`,
    /// `ir = −√2·I′r`, `ψs = Ls·is + Lm·ir`, `ψr = Lm·is + Lr·ir`.
    pub fn loaded_flux(m: &MotorDesign, s: f64) -> Fluxes<f64> {
        let c = Circuit::new(m);
        let (is, ir) = c.currents(s);
        let is = is * std::f64::consts::SQRT_2;
        let ir = -ir * std::f64::consts::SQRT_2;
        let (ls, lr) = (m.lls + m.lm, m.llr + m.lm);
        let ps = is * ls + ir * m.lm;
        let pr = is * m.lm + ir * lr;
        [ps.re, ps.im, pr.re, pr.im]
    }
}

/// The circuit's per-stage law (MODEL.md §1a).
fn circuit_law(c: &Circuit) -> SteadyLaw<f64> {
    SteadyLaw::Circuit {
        c: 3.0 * c.uth * c.uth * c.rr / c.omega_s,
        rth: c.rth,
        rr: c.rr,
        x: c.xth + c.xlr,
    }
}

/// Breakdown slip of a measured table: the slip at its largest motoring torque.
fn table_breakdown_slip(c: &Circuit, speed: &[f64], torque: &[f64]) -> f64 {
    let (i, _) = torque.iter().enumerate().fold(
        (0, f64::NEG_INFINITY),
        |best, (i, &t)| if t > best.1 { (i, t) } else { best },
    );
    c.slip(speed[i])
}
