//! Rigid spacecraft with N reaction wheels: thesis §4.3, eq. 15–21.
//!
//! # What is modelled
//! A rigid hub with inertia `J̃` (about the centre of mass, body frame) carries `n` axisymmetric
//! rotors. Rotor `l` spins about the body unit vector `w_l` with axial inertia `J∥_l` and
//! transverse inertia `J⊥_l` (eq. 15), at speed `Ω_l` relative to the body. With
//! `J = J̃ + Σ J⊥_l (I − w_l w_lᵀ)` (eq. 16) the total angular momentum in body components is
//!
//! ```text
//! H = J ω + Σ J∥_l (w_l·ω + Ω_l) w_l                                   (eq. 17–18, exact)
//! ```
//!
//! Each free rotor obeys `J∥_l (w_l·ω̇ + Ω̇_l) = u_l`, with `u_l` the **motor torque on the rotor**
//! (docs/design-notes.md §2: the body feels `−u_l w_l`). Substituting into `dH/dt + ω × H = L` gives
//!
//! ```text
//! (J + Σ_stuck J∥ w wᵀ) ω̇ = L − Σ_free u_l w_l − ω × H                  (eq. 21 with L^w = Σ u_l w_l)
//! Ω̇_l = u_l / J∥_l − w_l·ω̇          (free rotor)      Ω̇_l = 0   (stuck rotor)
//! q̇ = ½ ω ⊗ q̄                                                           (eq. 14)
//! ```
//!
//! [`WheelCoupling::Approximate`] replaces eq. 18 by eq. 19 (`H^w ≈ Σ J∥ Ω_l w_l`), as the
//! thesis' Simulink model does; the exact coupling is the default because only it conserves the
//! true angular momentum.
//!
//! # Integration
//! Classic fixed-step RK4 on `(q, ω, Ω)`, with the quaternion renormalised after every sub-step.
//! A bus step `dt` is split into `substeps` equal sub-steps; torques are sampled once at the start
//! of each sub-step and held (zero-order hold), which is what a motor driver running at the
//! sub-step rate does.
//!
//! # Assumptions and limitations
//! - Rigid hub; no flexible panels, no fuel slosh, no rotor imbalance.
//! - The centre of mass does not move when rotors are added or removed (their mass is part of `J̃`).
//! - Removing a rotor takes its angular momentum out of the system ([`Spacecraft::remove_rotor`]
//!   returns it); a physically de-powered wheel is *not* removed but left free with `u = 0`.
//! - The body rate `ω` is the body's rate with respect to the inertial frame, in body components.

use adcs_attitude::quaternion_rate;
use nalgebra::{Matrix3, Quaternion, Unit, UnitQuaternion, Vector3};

mod profile;
pub use profile::{ProfileError, TorqueProfile};

/// Identifier of a rotor, unique within one spacecraft. Rotors are kept sorted by id so that every
/// sum runs in the same order whatever order they were added in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RotorId(pub u32);

/// How the wheels' axial momentum couples into the body equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WheelCoupling {
    /// Eq. 18: the rotor's axial momentum includes the body rate component `J∥ (w·ω + Ω)`.
    #[default]
    Exact,
    /// Eq. 19: `H^w ≈ Σ J∥ Ω w`, neglecting the body rate seen by the rotor.
    Approximate,
}

/// One axisymmetric reaction wheel rotor.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor {
    /// Unique id.
    pub id: RotorId,
    /// Spin axis `w_l` in the body frame.
    pub axis_b: Unit<Vector3<f64>>,
    /// `J∥_l` \[kg m²\], inertia about the spin axis.
    pub spin_inertia_kg_m2: f64,
    /// `J⊥_l` \[kg m²\], inertia about any axis perpendicular to the spin axis.
    pub transverse_inertia_kg_m2: f64,
    /// `Ω_l` \[rad/s\], speed relative to the body about `axis_b`.
    pub speed_rad_s: f64,
    /// A stuck rotor turns with the body (`Ω` held constant) whatever torque its motor applies.
    pub stuck: bool,
}

impl Rotor {
    /// A free rotor at rest relative to the body.
    pub fn new(
        id: RotorId,
        axis_b: Unit<Vector3<f64>>,
        spin_inertia_kg_m2: f64,
        transverse_inertia_kg_m2: f64,
    ) -> Self {
        Self {
            id,
            axis_b,
            spin_inertia_kg_m2,
            transverse_inertia_kg_m2,
            speed_rad_s: 0.0,
            stuck: false,
        }
    }

    /// The rotor's axial angular momentum `J∥ (w·ω + Ω)` \[N m s\] for a body rate `omega_b`
    /// (eq. 18), or `J∥ Ω` under the eq. 19 approximation.
    pub fn axial_momentum_nms(&self, omega_b: &Vector3<f64>, coupling: WheelCoupling) -> f64 {
        match coupling {
            WheelCoupling::Exact => {
                self.spin_inertia_kg_m2 * (self.axis_b.dot(omega_b) + self.speed_rad_s)
            }
            WheelCoupling::Approximate => self.spin_inertia_kg_m2 * self.speed_rad_s,
        }
    }
}

/// Why a dynamics call was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// A rotor with this id is already mounted.
    #[error("rotor {0:?} is already mounted; rotor ids must be unique")]
    DuplicateRotor(RotorId),
    /// No rotor with this id is mounted.
    #[error("no rotor {0:?} is mounted")]
    UnknownRotor(RotorId),
    /// A rotor parameter is not physical.
    #[error("rotor {id:?}: {field} is {value}; expected {expected}")]
    BadRotor {
        /// Rotor concerned.
        id: RotorId,
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The hub inertia is not symmetric positive definite.
    #[error("hub inertia is not symmetric positive definite: {0}")]
    BadInertia(String),
    /// The number of motor torques does not match the number of rotors.
    #[error("{got} motor torques given for {expected} rotors")]
    TorqueCount {
        /// Torques given.
        got: usize,
        /// Rotors mounted.
        expected: usize,
    },
    /// A step parameter or torque is not finite or not positive.
    #[error("{field} is {value}; expected {expected}")]
    BadInput {
        /// Input name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
}

/// Torques held over one sub-step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Torques {
    /// External torque on the spacecraft about its centre of mass \[N m\], body frame.
    pub external_b: Vector3<f64>,
    /// Motor torque on each rotor \[N m\], in the order of [`Spacecraft::rotors`].
    pub motor_nm: Vec<f64>,
}

/// A rigid spacecraft with N reaction wheels, and its state.
#[derive(Debug, Clone)]
pub struct Spacecraft {
    hub_inertia_b: Matrix3<f64>,
    rotors: Vec<Rotor>,
    coupling: WheelCoupling,
    /// Attitude: the nalgebra quaternion of the thesis' `q̄_BI` (see `adcs-attitude`).
    q_bi: UnitQuaternion<f64>,
    /// Body rate with respect to the inertial frame \[rad/s\], body frame.
    omega_bi_b: Vector3<f64>,
    /// `J` of eq. 16 (hub plus rotor transverse inertia).
    inertia_b: Matrix3<f64>,
    /// Inverse of `J + Σ_stuck J∥ w wᵀ`, the matrix multiplying `ω̇`.
    mass_matrix_inv: Matrix3<f64>,
    /// Scratch for torques, reused so that a step never allocates.
    torques: Torques,
}

/// Time derivative of the state, in the same layout as the state.
struct Derivative {
    q: Quaternion<f64>,
    omega: Vector3<f64>,
}

impl Spacecraft {
    /// A spacecraft with no rotors, at rest in the inertial frame with identity attitude.
    ///
    /// # Errors
    /// The hub inertia must be symmetric (to 1e-9 relative) and positive definite.
    pub fn new(
        hub_inertia_b: Matrix3<f64>,
        coupling: WheelCoupling,
    ) -> Result<Self, DynamicsError> {
        let mut sc = Self {
            hub_inertia_b,
            rotors: Vec::new(),
            coupling,
            q_bi: UnitQuaternion::identity(),
            omega_bi_b: Vector3::zeros(),
            inertia_b: hub_inertia_b,
            mass_matrix_inv: Matrix3::identity(),
            torques: Torques::default(),
        };
        sc.set_hub_inertia(hub_inertia_b)?;
        Ok(sc)
    }

    /// Replaces the hub inertia `J̃` (for example when the solar panels deploy). The body rate is
    /// kept; the caller decides whether angular momentum should be carried over instead.
    ///
    /// # Errors
    /// The inertia must be finite, symmetric and positive definite.
    pub fn set_hub_inertia(&mut self, hub_inertia_b: Matrix3<f64>) -> Result<(), DynamicsError> {
        if hub_inertia_b.iter().any(|v| !v.is_finite()) {
            return Err(DynamicsError::BadInertia("an entry is not finite".into()));
        }
        let asym = (hub_inertia_b - hub_inertia_b.transpose()).abs().max();
        if asym > 1e-9 * hub_inertia_b.abs().max() {
            return Err(DynamicsError::BadInertia(format!(
                "asymmetric by {asym:e} kg m²"
            )));
        }
        if hub_inertia_b.cholesky().is_none() {
            return Err(DynamicsError::BadInertia("not positive definite".into()));
        }
        self.hub_inertia_b = hub_inertia_b;
        self.rebuild_inertia();
        Ok(())
    }

    /// Sets the attitude `q̄_BI` and body rate `ω^BI` \[rad/s\].
    pub fn set_state(&mut self, q_bi: UnitQuaternion<f64>, omega_bi_b: Vector3<f64>) {
        self.q_bi = q_bi;
        self.omega_bi_b = omega_bi_b;
    }

    /// Attitude `q̄_BI` (nalgebra quaternion, body → inertial rotation).
    pub fn attitude(&self) -> &UnitQuaternion<f64> {
        &self.q_bi
    }

    /// Body rate with respect to the inertial frame \[rad/s\], body frame.
    pub fn body_rate(&self) -> &Vector3<f64> {
        &self.omega_bi_b
    }

    /// Mounted rotors, sorted by id.
    pub fn rotors(&self) -> &[Rotor] {
        &self.rotors
    }

    /// The coupling model in use.
    pub fn coupling(&self) -> WheelCoupling {
        self.coupling
    }

    /// Hub inertia `J̃` \[kg m²\].
    pub fn hub_inertia(&self) -> &Matrix3<f64> {
        &self.hub_inertia_b
    }

    /// `J` of eq. 16 \[kg m²\]: hub plus the rotors' transverse inertia.
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia_b
    }

    /// Index of a rotor in [`Self::rotors`].
    pub fn rotor_index(&self, id: RotorId) -> Option<usize> {
        self.rotors.binary_search_by_key(&id, |r| r.id).ok()
    }

    /// Mounts a rotor. Its speed relative to the body is taken as given; the system's angular
    /// momentum grows by the rotor's own momentum.
    ///
    /// # Errors
    /// Duplicate id, or a non-physical inertia or speed.
    pub fn add_rotor(&mut self, rotor: Rotor) -> Result<(), DynamicsError> {
        let check = |field, value: f64, ok: bool, expected| {
            if ok {
                Ok(())
            } else {
                Err(DynamicsError::BadRotor {
                    id: rotor.id,
                    field,
                    value,
                    expected,
                })
            }
        };
        let jp = rotor.spin_inertia_kg_m2;
        let jt = rotor.transverse_inertia_kg_m2;
        check("spin_inertia_kg_m2", jp, jp.is_finite() && jp > 0.0, "> 0")?;
        check(
            "transverse_inertia_kg_m2",
            jt,
            jt.is_finite() && jt >= 0.0,
            ">= 0",
        )?;
        check(
            "speed_rad_s",
            rotor.speed_rad_s,
            rotor.speed_rad_s.is_finite(),
            "a finite number",
        )?;
        let axis_norm = rotor.axis_b.norm();
        check(
            "axis_b",
            axis_norm,
            axis_norm.is_finite() && (axis_norm - 1.0).abs() < 1e-9,
            "a unit vector",
        )?;
        match self.rotors.binary_search_by_key(&rotor.id, |r| r.id) {
            Ok(_) => Err(DynamicsError::DuplicateRotor(rotor.id)),
            Err(pos) => {
                self.rotors.insert(pos, rotor);
                self.rebuild_inertia();
                Ok(())
            }
        }
    }

    /// Unmounts a rotor and returns it with its state: its axial angular momentum
    /// ([`Rotor::axial_momentum_nms`] along its axis) leaves the system with it.
    ///
    /// # Errors
    /// No rotor with this id.
    pub fn remove_rotor(&mut self, id: RotorId) -> Result<Rotor, DynamicsError> {
        let idx = self
            .rotor_index(id)
            .ok_or(DynamicsError::UnknownRotor(id))?;
        let rotor = self.rotors.remove(idx);
        self.rebuild_inertia();
        Ok(rotor)
    }

    /// Seizes a rotor's bearing (`stuck = true`) or frees it again.
    ///
    /// A seizing rotor stops relative to the body at once: its relative momentum `J∥ Ω` passes
    /// impulsively to the body, so the total angular momentum is unchanged and the body rate jumps.
    /// From then on the rotor turns with the body (`Ω = 0`) whatever torque its motor applies.
    ///
    /// # Errors
    /// No rotor with this id.
    pub fn set_stuck(&mut self, id: RotorId, stuck: bool) -> Result<(), DynamicsError> {
        let idx = self
            .rotor_index(id)
            .ok_or(DynamicsError::UnknownRotor(id))?;
        let h_b = self.angular_momentum_b();
        let rotor = &mut self.rotors[idx];
        rotor.stuck = stuck;
        if stuck {
            rotor.speed_rad_s = 0.0;
        }
        self.rebuild_inertia();
        // Solve H = J ω + Σ J∥ (w·ω + Ω) w for the new ω (eq. 17–18), or H = J ω + Σ J∥ Ω w (eq. 19).
        let mut locked = self.inertia_b;
        let mut relative = Vector3::zeros();
        for r in &self.rotors {
            let w = r.axis_b.into_inner();
            if self.coupling == WheelCoupling::Exact {
                locked += w * w.transpose() * r.spin_inertia_kg_m2;
            }
            relative += w * (r.spin_inertia_kg_m2 * r.speed_rad_s);
        }
        if let Some(inv) = locked.try_inverse() {
            self.omega_bi_b = inv * (h_b - relative);
        }
        Ok(())
    }

    fn rebuild_inertia(&mut self) {
        let mut j = self.hub_inertia_b;
        let mut mass = Matrix3::zeros();
        for r in &self.rotors {
            let wwt = r.axis_b.into_inner() * r.axis_b.transpose();
            j += (Matrix3::identity() - wwt) * r.transverse_inertia_kg_m2; // eq. 16
            if r.stuck && self.coupling == WheelCoupling::Exact {
                mass += wwt * r.spin_inertia_kg_m2;
            }
        }
        self.inertia_b = j;
        // J is positive definite (hub SPD plus positive semi-definite terms), so this succeeds.
        self.mass_matrix_inv = (j + mass).try_inverse().unwrap_or_else(Matrix3::identity);
        self.torques.motor_nm.resize(self.rotors.len(), 0.0);
    }

    /// Total angular momentum of hub and rotors \[N m s\], body frame (eq. 17–18, or eq. 19 under
    /// the approximate coupling).
    pub fn angular_momentum_b(&self) -> Vector3<f64> {
        self.momentum_at(&self.omega_bi_b, |i| self.rotors[i].speed_rad_s)
    }

    /// Total angular momentum \[N m s\] in the inertial frame: constant without external torque.
    pub fn angular_momentum_inertial(&self) -> Vector3<f64> {
        self.q_bi.transform_vector(&self.angular_momentum_b())
    }

    /// Rotors' angular momentum `H^w` \[N m s\], body frame.
    pub fn wheel_momentum_b(&self) -> Vector3<f64> {
        self.rotors.iter().fold(Vector3::zeros(), |acc, r| {
            acc + r.axis_b.into_inner() * r.axial_momentum_nms(&self.omega_bi_b, self.coupling)
        })
    }

    /// Rotational kinetic energy of hub and rotors \[J\]:
    /// `½ ωᵀ J ω + Σ ½ J∥ (w·ω + Ω)²` (exact coupling). Constant without any torque.
    pub fn kinetic_energy_j(&self) -> f64 {
        let w = &self.omega_bi_b;
        let rotors: f64 = self
            .rotors
            .iter()
            .map(|r| {
                let h = r.axial_momentum_nms(w, self.coupling);
                0.5 * h * h / r.spin_inertia_kg_m2
            })
            .sum();
        0.5 * w.dot(&(self.inertia_b * w)) + rotors
    }

    fn momentum_at(&self, omega: &Vector3<f64>, speed: impl Fn(usize) -> f64) -> Vector3<f64> {
        let mut h = self.inertia_b * omega;
        for (i, r) in self.rotors.iter().enumerate() {
            let axial = match self.coupling {
                WheelCoupling::Exact => r.spin_inertia_kg_m2 * (r.axis_b.dot(omega) + speed(i)),
                WheelCoupling::Approximate => r.spin_inertia_kg_m2 * speed(i),
            };
            h += r.axis_b.into_inner() * axial;
        }
        h
    }

    /// Derivative of `(q, ω)` and the rotor accelerations (written into `speed_dot`).
    fn derivative(
        &self,
        q: &Quaternion<f64>,
        omega: &Vector3<f64>,
        speed: &[f64],
        torques: &Torques,
        speed_dot: &mut [f64],
    ) -> Derivative {
        let h = self.momentum_at(omega, |i| speed[i]);
        let mut rhs = torques.external_b - omega.cross(&h);
        for (r, &u) in self.rotors.iter().zip(&torques.motor_nm) {
            if !r.stuck {
                rhs -= r.axis_b.into_inner() * u;
            }
        }
        let omega_dot = self.mass_matrix_inv * rhs;
        for ((r, &u), sd) in self
            .rotors
            .iter()
            .zip(&torques.motor_nm)
            .zip(speed_dot.iter_mut())
        {
            *sd = if r.stuck {
                0.0
            } else {
                match self.coupling {
                    WheelCoupling::Exact => u / r.spin_inertia_kg_m2 - r.axis_b.dot(&omega_dot),
                    WheelCoupling::Approximate => u / r.spin_inertia_kg_m2,
                }
            };
        }
        let q_unit = UnitQuaternion::new_unchecked(*q);
        Derivative {
            q: quaternion_rate(&q_unit, omega),
            omega: omega_dot,
        }
    }

    /// Advances the state by `dt_s` in `substeps` RK4 sub-steps under constant torques.
    ///
    /// # Errors
    /// Non-positive or non-finite `dt_s`, zero sub-steps, a torque count that does not match the
    /// rotors, or a non-finite torque.
    pub fn step(
        &mut self,
        dt_s: f64,
        substeps: u32,
        torques: &Torques,
    ) -> Result<(), DynamicsError> {
        self.step_with(dt_s, substeps, |_, _, out| {
            out.external_b = torques.external_b;
            out.motor_nm.clear();
            out.motor_nm.extend_from_slice(&torques.motor_nm);
        })
    }

    /// Advances the state by `dt_s` in `substeps` RK4 sub-steps, asking `torques` at the start of
    /// every sub-step (with the sub-step's start offset from the beginning of this step in seconds
    /// and the current state) and holding its answer over the sub-step. This is how a motor driver
    /// running faster than the bus step is coupled to the rotors.
    ///
    /// `out.motor_nm` arrives with one entry per rotor; the closure fills the values.
    ///
    /// # Errors
    /// As [`Self::step`].
    pub fn step_with<F>(
        &mut self,
        dt_s: f64,
        substeps: u32,
        mut torques: F,
    ) -> Result<(), DynamicsError>
    where
        F: FnMut(f64, &Spacecraft, &mut Torques),
    {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(DynamicsError::BadInput {
                field: "dt_s",
                value: dt_s,
                expected: "a finite number > 0",
            });
        }
        if substeps == 0 {
            return Err(DynamicsError::BadInput {
                field: "substeps",
                value: 0.0,
                expected: ">= 1",
            });
        }
        let h = dt_s / f64::from(substeps);
        let mut scratch = std::mem::take(&mut self.torques);
        let result = (0..substeps).try_for_each(|k| {
            scratch.motor_nm.resize(self.rotors.len(), 0.0);
            torques(h * f64::from(k), self, &mut scratch);
            self.validate_torques(&scratch)?;
            self.rk4(h, &scratch);
            Ok(())
        });
        self.torques = scratch;
        result
    }

    fn validate_torques(&self, t: &Torques) -> Result<(), DynamicsError> {
        if t.motor_nm.len() != self.rotors.len() {
            return Err(DynamicsError::TorqueCount {
                got: t.motor_nm.len(),
                expected: self.rotors.len(),
            });
        }
        if let Some(bad) = t
            .motor_nm
            .iter()
            .chain(t.external_b.iter())
            .find(|v| !v.is_finite())
        {
            return Err(DynamicsError::BadInput {
                field: "torque",
                value: *bad,
                expected: "a finite number",
            });
        }
        Ok(())
    }

    fn rk4(&mut self, h: f64, torques: &Torques) {
        // Up to this many rotors the RK4 stages live on the stack.
        const STACK_ROTORS: usize = 16;
        let n = self.rotors.len();
        let mut heap;
        let mut stack = [0.0; 5 * STACK_ROTORS];
        let buf: &mut [f64] = if n <= STACK_ROTORS {
            &mut stack[..5 * n]
        } else {
            heap = vec![0.0; 5 * n];
            &mut heap
        };
        let (s0, rest) = buf.split_at_mut(n);
        let (k1, rest) = rest.split_at_mut(n);
        let (k2, rest) = rest.split_at_mut(n);
        let (k3, k4) = rest.split_at_mut(n);
        for (s, r) in s0.iter_mut().zip(&self.rotors) {
            *s = r.speed_rad_s;
        }
        let q0 = *self.q_bi.as_ref();
        let w0 = self.omega_bi_b;
        let mut stage = [0.0; STACK_ROTORS];
        let mut stage_heap;
        let stage: &mut [f64] = if n <= STACK_ROTORS {
            &mut stage[..n]
        } else {
            stage_heap = vec![0.0; n];
            &mut stage_heap
        };

        let d1 = self.derivative(&q0, &w0, s0, torques, k1);
        for i in 0..n {
            stage[i] = s0[i] + 0.5 * h * k1[i];
        }
        let d2 = self.derivative(
            &(q0 + d1.q * (0.5 * h)),
            &(w0 + d1.omega * (0.5 * h)),
            stage,
            torques,
            k2,
        );
        for i in 0..n {
            stage[i] = s0[i] + 0.5 * h * k2[i];
        }
        let d3 = self.derivative(
            &(q0 + d2.q * (0.5 * h)),
            &(w0 + d2.omega * (0.5 * h)),
            stage,
            torques,
            k3,
        );
        for i in 0..n {
            stage[i] = s0[i] + h * k3[i];
        }
        let d4 = self.derivative(&(q0 + d3.q * h), &(w0 + d3.omega * h), stage, torques, k4);

        let sixth = h / 6.0;
        let q = q0 + (d1.q + (d2.q + d3.q) * 2.0 + d4.q) * sixth;
        self.q_bi = UnitQuaternion::from_quaternion(q);
        self.omega_bi_b = w0 + (d1.omega + (d2.omega + d3.omega) * 2.0 + d4.omega) * sixth;
        for (i, r) in self.rotors.iter_mut().enumerate() {
            r.speed_rad_s = s0[i] + (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]) * sixth;
        }
    }
}

#[cfg(test)]
mod tests;
