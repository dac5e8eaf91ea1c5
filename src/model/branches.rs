//! The branches of the piecewise-smooth right-hand side and the exits from them (MODEL.md
//! §10, issue 11 item 1).
//!
//! Within a sub-step every piecewise part of the model is held on the side it had at the
//! sub-step's start, so that all four RK4 stages see one smooth right-hand side: each mesh's
//! [`MeshBranch`], the table motor's interval and the load's speed floor (pulse pieces are
//! held by the stage time, `StageTime::hold`). A held evaluation reports which branches the
//! state has left, and [`exit_value`] gives the continuous function whose root is the exit.

use super::mesh::{exit_value as mesh_exit, side, MeshBranch};
use super::motor::{MotorLaw, SteadyLaw};
use super::params::Params;
use super::planetary::MAX_PLANETS;
use super::real::Real;
use super::rhs::{mesh_inputs, MeshId};
use super::state::{Layout, MAX_DIM, OMEGA_C, QD, QM};

/// Every branch an evaluation is made on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Branches<T> {
    /// Sun–planet and planet–ring meshes of planets 1…N (entries past N unused).
    pub sp: [MeshBranch<T>; MAX_PLANETS],
    pub pr: [MeshBranch<T>; MAX_PLANETS],
    /// The load's speed floor `max(ωd, 0.05·ωd0)` is engaged (β ≠ 0).
    pub floor: bool,
    /// The table motor's interval `table − 1 … table` of its speeds.
    pub table: u32,
}

impl<T: Real> Branches<T> {
    /// Placeholder branches, every one overwritten by a natural evaluation.
    pub fn new() -> Self {
        let mesh = MeshBranch {
            cycle: 0,
            lo: T::zero(),
            hi: T::one(),
            sides: [side::FREE; super::mesh::MAX_PAIRS],
            teeth: (0, 0),
        };
        Branches {
            sp: [mesh; MAX_PLANETS],
            pr: [mesh; MAX_PLANETS],
            floor: false,
            table: 1,
        }
    }
}

impl<T: Real> Default for Branches<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// Which held branches a state has left: each mesh's exit mask (`mesh::exit` bits), the floor,
/// the table interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Exits {
    pub sp: [u16; MAX_PLANETS],
    pub pr: [u16; MAX_PLANETS],
    pub floor: bool,
    pub table: bool,
}

/// One exit: a mesh's exit bit, the floor, or the table interval (upwards or downwards).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    Mesh(MeshId, u16),
    Floor,
    Table { up: bool },
}

impl Exits {
    pub fn any(&self) -> bool {
        self.floor || self.table || self.sp.iter().chain(&self.pr).any(|&m| m != 0)
    }

    /// Every exit of an instance of `p`, in a fixed order (sun–planet meshes, planet–ring
    /// meshes, each by bit, then the floor and the table): `omega_m` and the branches tell the
    /// table's direction.
    pub fn each<T: Real>(&self, p: &Params<T>, omega_m: T, branches: &Branches<T>, mut f: impl FnMut(Exit)) {
        for (ring, masks) in [(false, &self.sp), (true, &self.pr)] {
            for (planet, &mask) in masks.iter().enumerate().take(p.planets) {
                let mut m = mask;
                while m != 0 {
                    let bit = m & m.wrapping_neg();
                    f(Exit::Mesh(MeshId { ring, planet }, bit));
                    m &= !bit;
                }
            }
        }
        if self.floor {
            f(Exit::Floor);
        }
        if self.table {
            if let MotorLaw::Steady(SteadyLaw::Table { speed, .. }) = &p.motor.law {
                f(Exit::Table {
                    up: omega_m >= speed[branches.table as usize],
                });
            }
        }
    }
}

/// The exit function `(g, left)` of `exit` at state `(phi_int, y)` on `branches`: `g` is
/// continuous in the state, and the branch is left where `left` holds (the negation of the
/// test that chose it). The root finder locates `g = 0` on the interpolated state.
pub fn exit_value<T: Real>(
    p: &Params<T>,
    phi_int: i64,
    y: &[T; MAX_DIM],
    branches: &Branches<T>,
    exit: Exit,
) -> (T, bool) {
    let lay = Layout { planets: p.planets };
    match exit {
        Exit::Mesh(id, bit) => {
            let i = mesh_inputs(p, phi_int, y, id);
            let b = if id.ring {
                &branches.pr[id.planet]
            } else {
                &branches.sp[id.planet]
            };
            mesh_exit(i.law, &i.pos, i.teeth1, i.teeth2, i.delta, i.rate, b, bit)
        }
        Exit::Floor => {
            let g = y[OMEGA_C] + y[lay.qdot(QD)] - p.load_law.omega_floor;
            if branches.floor {
                (g, g >= T::zero())
            } else {
                (-g, g < T::zero())
            }
        }
        Exit::Table { up } => {
            let omega_m = p.mech.km * y[OMEGA_C] + y[lay.qdot(QM)];
            let MotorLaw::Steady(SteadyLaw::Table { speed, .. }) = &p.motor.law else {
                return (-T::one(), false);
            };
            let i = branches.table as usize;
            if up {
                (omega_m - speed[i], omega_m >= speed[i])
            } else {
                (speed[i - 1] - omega_m, omega_m < speed[i - 1])
            }
        }
    }
}
