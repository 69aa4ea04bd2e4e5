//! Reaction wheel: brushless DC motor, friction, and the driver's torque loop.
//!
//! # Model (thesis §7.6, eq. 93–97, table 7, fig. 35)
//! - Motor circuit without inductance (eq. 93; `L = 0.189 mH` gives `L/R ≈ 0.09 ms`, far below
//!   any step): `I = (U − K_e ω)/R`. Eq. 93 prints `U = RI + L dI/dt − K_e ω`; the back-EMF
//!   opposes the supply, `+K_e ω`, which is also what eq. 96 uses (`(6 V − K_e ω_max)/R`).
//! - Torque on the rotor (eq. 94): `L = K_m I − C_c sgn(ω) − C_d ω`. The Coulomb term is
//!   regularised, `sgn(ω) ≈ clamp(ω/ω_ε, −1, 1)` with `ω_ε` = `coulomb_smoothing_rad_s`
//!   (0.1 rad/s), so friction is continuous through zero speed and an explicit integrator does not
//!   chatter. An explicit rotor integrator is stable in that band for steps below
//!   `2 J ω_ε / C_c` (0.17 s with the defaults).
//! - Rotor `J ω̇ = L` (eq. 95) is integrated by the caller (the plant); this module returns `L`.
//! - Driver (fig. 35): the thesis' internal PID turns the commanded torque into a voltage, with
//!   "perfect information about torque" (it measures the net torque `L`, so it compensates
//!   friction). Ours: `U = U_ff + K_p e + ∫K_i e + K_d ė`, `e = L_cmd − L_meas` with `L_meas` the net
//!   torque of the previous loop tick (one-tick measurement delay; without it the loop is
//!   algebraic because the motor has no inductance). `U_ff = R L_cmd/K_m + K_e ω` is a
//!   model-based feed-forward (our addition; the thesis gives no gains: "hand tuned"), so the
//!   integrator only carries friction and model error. The loop runs at `pid_period_s` (1 kHz),
//!   sub-stepped inside each call; the rotor speed is held over a call.
//! - Limits: `|U| ≤ 6 V` and `|I| ≤ I_max` (1.31 A, the maximum continuous current) by clamping
//!   `U` to `[K_e ω − R I_max, K_e ω + R I_max] ∩ [−6, 6]`; anti-windup by conditional
//!   integration (the integrator freezes while the output is clamped and the error pushes further
//!   into the limit). A speed governor limits the commanded net torque to
//!   `J(±ω_max − ω)/Δt`, so one call of length `Δt` cannot carry the rotor past `±ω_max`.
//!
//! # Closed form of the loop between limits (speed; not a change of model)
//! While the voltage window does not clamp, one tick is an affine map of the loop state
//! `x = (∫K_i e, L_meas, e_prev)`. With `v = U − K_e ω` and `g = K_m/R`:
//! `x⁺ = A x + b`, `A = [[1, −K_i T, 0], [g, −g(K_p + K_d/T), −g K_d/T], [0, −1, 0]]`,
//! `v = v₀ + cᵀx`, `c = (1, −(K_p + K_d/T), −K_d/T)`. With `K_i > 0` its fixed point is
//! `x* = (v* − w, L_cmd, 0)`, `v* = (L_cmd + friction)/g` (`w` the feed-forward part of `v`), so
//! `x_k = x* + Aᵏd`, `d = x₀ − x*`, and the `n` ticks of a call sum to
//! `Σv = n v* + σₙ·d`, `Σv² = n v*² + 2v* σₙ·d + dᵀWₙd`, `x_n = x* + Aⁿd`, with
//! `σₙ = Σ_{k<n} cᵀAᵏ` and `Wₙ = Σ_{k<n} (cᵀAᵏ)ᵀ(cᵀAᵏ)` tabulated once per tick length until
//! `‖Aᵏ‖∞ ≤ 1e-20` (159 ticks with our gains; beyond, the dropped terms are below 1e-20 of the
//! kept ones). The torque, current, voltage and power of every tick are affine or quadratic in
//! `v`, so their means follow. The form is used only when no tick can clamp:
//! `|v_k − v*| ≤ Σ_j max_k |(cᵀAᵏ)_j| |d_j|` keeps `U` inside the window with a margin of 1e-9 of
//! the voltages involved; otherwise the call ticks (and tries the form again before every tick).
//! It is exact in real arithmetic: the difference from ticking is rounding, ≤ 1e-12 of the
//! torques involved (test `the_closed_form_matches_the_tick_by_tick_loop`, which saturates the
//! voltage, current and speed limits). A 1 s call (1000 ticks) costs ≈ 440 instructions, about
//! seven ticks. A tick that leaves the state bit-for-bit unchanged (held in a limit with the
//! integrator frozen) ends a ticking call exactly: every later tick would repeat it.
//!
//! # Table 7 and eq. 96–97
//! | | |
//! |---|---|
//! | `R` | 2.05 Ω |
//! | `K_m` | 5.88 mN m/A |
//! | `K_e` | 5.89 mV/(rad/s) |
//! | `I_max` | 1.31 A |
//! | `J` | 861.37 g cm² = 8.6137e-5 kg m² |
//! | `ω_max` | 9000 rpm ("max momentum (9000 rpm)") |
//! | `C_c`, `C_d` | 0.1 mN m, 4.085e-4 mN m s/rad (eq. 97) |
//!
//! Eq. 96 states `C_d ω_max + C_c = K_m(6 V − K_e ω_max)/R ≈ 0.50 mN m`; with table 7's values at
//! the 9350 rpm no-load speed the right side is 0.67 mN m. Eq. 97 (0.1 mN m and
//! 4.085e-4 mN m s/rad, i.e. 0.5 mN m at 9350 rpm split 20/80) is used as printed, which puts
//! the model's own no-load speed at ≈ 9440 rpm. Table 7's "83.9 mN m s at 9000 rpm" does not
//! match `J ω = 81.2 mN m s`; `J` and 9000 rpm are used.
//!
//! # Failure modes ([`WheelHealth`])
//! - `Unpowered`: no voltage, no current; the rotor only feels friction (spin-down).
//! - `Stuck`: the rotor is seized; [`MotorOutput::rotor_locked`] tells the plant to hold its
//!   speed at zero; the driver cuts the motor (zero current and torque).
//! - `Removed`: the wheel is gone; everything is zero.
//!
//! # Sign convention
//! `motor_torque_nm` is the torque on the rotor about its spin axis, electromagnetic minus
//! friction; positive accelerates the rotor positively. The body feels its negative.

use serde::{Deserialize, Serialize};

use crate::{ActuatorError, RAD_S_PER_RPM, check_finite, check_non_negative, check_positive};

/// Electrical, mechanical and limit parameters of one wheel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelParams {
    /// Supply voltage limit `|U| ≤` \[V\].
    pub voltage_limit_v: f64,
    /// Winding resistance `R` \[Ω\].
    pub resistance_ohm: f64,
    /// Torque constant `K_m` [N m/A].
    pub torque_constant_nm_per_a: f64,
    /// Back-EMF constant `K_e` [V s/rad].
    pub back_emf_v_s_per_rad: f64,
    /// Current limit `|I| ≤` \[A\].
    pub current_limit_a: f64,
    /// Coulomb friction `C_c` [N m].
    pub coulomb_friction_nm: f64,
    /// Viscous friction `C_d` [N m s/rad].
    pub viscous_friction_nm_s_per_rad: f64,
    /// Half-width `ω_ε` of the linear band that regularises `sgn(ω)` [rad/s].
    pub coulomb_smoothing_rad_s: f64,
    /// Rotor inertia about the spin axis `J` [kg m²].
    pub rotor_inertia_kg_m2: f64,
    /// Speed limit `|ω| ≤` [rad/s].
    pub max_speed_rad_s: f64,
}

impl WheelParams {
    /// Tekever wheel on a Maxon EC20 flat motor (table 7, eq. 97).
    pub fn tekever_ec20() -> Self {
        Self {
            voltage_limit_v: 6.0,
            resistance_ohm: 2.05,
            torque_constant_nm_per_a: 5.88e-3,
            back_emf_v_s_per_rad: 5.89e-3,
            current_limit_a: 1.31,
            coulomb_friction_nm: 0.1e-3,
            viscous_friction_nm_s_per_rad: 4.085e-7,
            coulomb_smoothing_rad_s: 0.1,
            rotor_inertia_kg_m2: 861.37e-3 * 1e-4,
            max_speed_rad_s: 9000.0 * RAD_S_PER_RPM,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// The first field out of its domain.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        check_positive("voltage_limit_v", self.voltage_limit_v)?;
        check_positive("resistance_ohm", self.resistance_ohm)?;
        check_positive("torque_constant_nm_per_a", self.torque_constant_nm_per_a)?;
        check_non_negative("back_emf_v_s_per_rad", self.back_emf_v_s_per_rad)?;
        check_positive("current_limit_a", self.current_limit_a)?;
        check_non_negative("coulomb_friction_nm", self.coulomb_friction_nm)?;
        check_non_negative(
            "viscous_friction_nm_s_per_rad",
            self.viscous_friction_nm_s_per_rad,
        )?;
        check_positive("coulomb_smoothing_rad_s", self.coulomb_smoothing_rad_s)?;
        check_positive("rotor_inertia_kg_m2", self.rotor_inertia_kg_m2)?;
        check_positive("max_speed_rad_s", self.max_speed_rad_s)
    }

    /// Friction torque opposing the rotation [N m]: `C_c clamp(ω/ω_ε, −1, 1) + C_d ω`
    /// (subtract it from the electromagnetic torque).
    pub fn friction_torque_nm(&self, omega_rad_s: f64) -> f64 {
        self.coulomb_friction_nm * (omega_rad_s / self.coulomb_smoothing_rad_s).clamp(-1.0, 1.0)
            + self.viscous_friction_nm_s_per_rad * omega_rad_s
    }

    /// Maximum angular momentum `J ω_max` [N m s].
    pub fn max_momentum_nms(&self) -> f64 {
        self.rotor_inertia_kg_m2 * self.max_speed_rad_s
    }

    /// Voltage window `[lo, hi]` that respects both the voltage and the current limit at speed
    /// `ω`. When the two are disjoint (only above ≈ 1470 rad/s with table 7) it collapses to the
    /// admissible voltage closest to zero current.
    pub fn voltage_window_v(&self, omega_rad_s: f64) -> (f64, f64) {
        let emf = self.back_emf_v_s_per_rad * omega_rad_s;
        let di = self.resistance_ohm * self.current_limit_a;
        let lo = (emf - di).max(-self.voltage_limit_v);
        let hi = (emf + di).min(self.voltage_limit_v);
        if lo <= hi {
            (lo, hi)
        } else {
            let u = emf.clamp(-self.voltage_limit_v, self.voltage_limit_v);
            (u, u)
        }
    }
}

/// Gains and rate of the driver's torque loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueLoopParams {
    /// Proportional gain [V/(N m)].
    pub kp_v_per_nm: f64,
    /// Integral gain [V/(N m s)].
    pub ki_v_per_nm_s: f64,
    /// Derivative gain [V s/(N m)].
    pub kd_v_s_per_nm: f64,
    /// Use the model-based feed-forward `R L_cmd/K_m + K_e ω`.
    pub feedforward: bool,
    /// Loop period \[s\]; each call is split into `ceil(dt/period)` equal ticks.
    pub pid_period_s: f64,
}

impl TorqueLoopParams {
    /// Our tuning for table 7: feed-forward plus an integrator with `(K_m/R) K_i T = 0.2`
    /// (real closed-loop poles 0.72 and 0.28 per tick with the one-tick delay: settles in
    /// ≈ 5 ms, no overshoot), 1 kHz.
    pub fn default_for(params: &WheelParams) -> Self {
        let period = 1e-3;
        let g = params.torque_constant_nm_per_a / params.resistance_ohm;
        Self {
            kp_v_per_nm: 0.0,
            ki_v_per_nm_s: 0.2 / (g * period),
            kd_v_s_per_nm: 0.0,
            feedforward: true,
            pid_period_s: period,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// The first field out of its domain.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        check_non_negative("kp_v_per_nm", self.kp_v_per_nm)?;
        check_non_negative("ki_v_per_nm_s", self.ki_v_per_nm_s)?;
        check_non_negative("kd_v_s_per_nm", self.kd_v_s_per_nm)?;
        check_positive("pid_period_s", self.pid_period_s)
    }
}

/// Health of a wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum WheelHealth {
    /// Driven normally.
    Nominal,
    /// No power: friction spin-down only.
    Unpowered,
    /// Rotor seized: the plant holds its speed at zero.
    Stuck,
    /// Wheel removed: no torque, no power.
    Removed,
}

/// What one driver call produces, averaged over the call.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotorOutput {
    /// Torque on the rotor about its spin axis, electromagnetic minus friction [N m]; the body
    /// feels the opposite.
    pub motor_torque_nm: f64,
    /// Winding current \[A\].
    pub current_a: f64,
    /// Terminal voltage \[V\].
    pub voltage_v: f64,
    /// Electrical input power `U I` \[W\] (negative while braking regeneratively).
    pub power_w: f64,
    /// The plant must hold the rotor speed at zero (stuck wheel).
    pub rotor_locked: bool,
    /// A voltage, current or speed limit was active during the call.
    pub limited: bool,
}

/// The driver state that a snapshot must carry to resume bit-identically.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WheelDriverState {
    /// Integrator output \[V\].
    pub integrator_v: f64,
    /// Net torque measured at the last tick [N m].
    pub measured_torque_nm: f64,
    /// Torque error at the last tick [N m] (for the derivative term).
    pub last_error_nm: f64,
}

/// Relative torque error below which the driver's loop counts as settled for the rest of a call
/// (far below any physical effect: 1e-14 of 1 mN m is 1e-17 N m).
const SETTLED_REL: f64 = 1e-14;

/// The closed form's tables stop at the first `k` with `‖Aᵏ‖∞` below this: every term dropped
/// beyond is smaller than this times the sum of the kept ones.
const CF_DECAYED: f64 = 1e-20;
/// At most this many ticks are tabulated; a loop that has not decayed by then (gains near
/// instability) is always ticked.
const CF_MAX_TICKS: usize = 20_000;
/// A tick whose voltage may come within this fraction of the voltages involved of a limit
/// counts as possibly clamped (rounding of the tick loop is ≈ 1e-16 of them).
const CF_MARGIN_REL: f64 = 1e-9;

type Mat3 = [[f64; 3]; 3];

/// `σₙ`, `Wₙ` and `Aⁿ` of the module header for one `n`.
#[derive(Debug, Clone, Copy)]
struct CfEntry {
    sigma: [f64; 3],
    w: Mat3,
    a_pow: Mat3,
}

/// The tabulated closed form of the unclamped loop for one tick length.
#[derive(Debug, Clone)]
struct ClosedForm {
    /// `max_k |(cᵀAᵏ)_j|`: how far a unit of `d_j` can move `v` over any tick.
    reach: [f64; 3],
    /// Entries `n = 0..=K`; calls longer than `K` ticks use entry `K`.
    table: Vec<CfEntry>,
}

impl ClosedForm {
    /// The tables for tick length `h_s`, or `None` without an integrator (`K_i = 0`: no unique
    /// fixed point) or when the loop does not decay within `CF_MAX_TICKS`.
    fn build(p: &WheelParams, gains: &TorqueLoopParams, h_s: f64) -> Option<Self> {
        let ki_t = gains.ki_v_per_nm_s * h_s;
        if !(ki_t > 0.0 && ki_t.is_finite()) {
            return None;
        }
        let g = p.torque_constant_nm_per_a / p.resistance_ohm;
        let kd_t = gains.kd_v_s_per_nm / h_s;
        let kpd = gains.kp_v_per_nm + kd_t;
        let a: Mat3 = [
            [1.0, -ki_t, 0.0],
            [g, -g * kpd, -g * kd_t],
            [0.0, -1.0, 0.0],
        ];
        let c = [1.0, -kpd, -kd_t];
        let mut pw: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut sigma = [0.0; 3];
        let mut w = [[0.0; 3]; 3];
        let mut reach = [0.0f64; 3];
        let mut table = Vec::new();
        for _ in 0..=CF_MAX_TICKS {
            table.push(CfEntry {
                sigma,
                w,
                a_pow: pw,
            });
            let norm = pw
                .iter()
                .map(|row| row.iter().map(|x| x.abs()).sum::<f64>())
                .fold(0.0, f64::max);
            if !norm.is_finite() {
                return None;
            }
            if norm <= CF_DECAYED {
                return Some(Self { reach, table });
            }
            // r = cᵀ Aᵏ
            let r: [f64; 3] =
                std::array::from_fn(|j| c[0] * pw[0][j] + c[1] * pw[1][j] + c[2] * pw[2][j]);
            for i in 0..3 {
                sigma[i] += r[i];
                reach[i] = reach[i].max(r[i].abs());
                for j in 0..3 {
                    w[i][j] += r[i] * r[j];
                }
            }
            pw = std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    pw[i][0] * a[0][j] + pw[i][1] * a[1][j] + pw[i][2] * a[2][j]
                })
            });
        }
        None
    }

    /// Adds the remaining `n` ticks of a call to `sums` (torque, current, voltage, power) and
    /// moves the state to their end, when no tick can clamp; `false` (nothing changed) otherwise.
    fn apply(
        &self,
        n: usize,
        k: &CallConstants,
        s: &mut WheelDriverState,
        sums: &mut [f64; 4],
    ) -> bool {
        let v_star = k.resistance_ohm * (k.cmd_nm + k.friction_nm) / k.torque_constant;
        let int_star = v_star - k.w_v;
        let d = [
            s.integrator_v - int_star,
            s.measured_torque_nm - k.cmd_nm,
            s.last_error_nm,
        ];
        let t =
            self.reach[0] * d[0].abs() + self.reach[1] * d[1].abs() + self.reach[2] * d[2].abs();
        let u_star = k.emf_v + v_star;
        let margin =
            CF_MARGIN_REL * (k.u_lo_v.abs().max(k.u_hi_v.abs()) + k.emf_v.abs() + v_star.abs() + t);
        if !(u_star + t + margin <= k.u_hi_v && u_star - t - margin >= k.u_lo_v) {
            return false;
        }
        let e = &self.table[n.min(self.table.len() - 1)];
        let nf = n as f64;
        let sd = e.sigma[0] * d[0] + e.sigma[1] * d[1] + e.sigma[2] * d[2];
        let wd: [f64; 3] =
            std::array::from_fn(|i| e.w[i][0] * d[0] + e.w[i][1] * d[1] + e.w[i][2] * d[2]);
        let dwd = d[0] * wd[0] + d[1] * wd[1] + d[2] * wd[2];
        let sum_v = nf * v_star + sd;
        let sum_v2 = nf * v_star * v_star + 2.0 * v_star * sd + dwd;
        sums[0] += k.torque_constant * (sum_v / k.resistance_ohm) - nf * k.friction_nm;
        sums[1] += sum_v / k.resistance_ohm;
        sums[2] += nf * k.emf_v + sum_v;
        sums[3] += (sum_v2 + k.emf_v * sum_v) / k.resistance_ohm;
        let ad: [f64; 3] = std::array::from_fn(|i| {
            e.a_pow[i][0] * d[0] + e.a_pow[i][1] * d[1] + e.a_pow[i][2] * d[2]
        });
        s.integrator_v = int_star + ad[0];
        s.measured_torque_nm = k.cmd_nm + ad[1];
        s.last_error_nm = ad[2];
        true
    }
}

/// What is constant over one call, for the closed form.
struct CallConstants {
    cmd_nm: f64,
    friction_nm: f64,
    emf_v: f64,
    /// The part of `v = U − K_e ω` that does not depend on the loop state: `U_ff − K_e ω`.
    w_v: f64,
    u_lo_v: f64,
    u_hi_v: f64,
    resistance_ohm: f64,
    torque_constant: f64,
}

/// How a driver's calls were computed (diagnostics).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoopStats {
    /// Nominal calls.
    pub calls: u64,
    /// Calls finished by the closed form (from their first tick or after ticking).
    pub closed_form_calls: u64,
    /// Loop ticks run one by one.
    pub ticks: u64,
}

const ZERO_STATE: WheelDriverState = WheelDriverState {
    integrator_v: 0.0,
    measured_torque_nm: 0.0,
    last_error_nm: 0.0,
};

/// One wheel's motor driver.
#[derive(Debug, Clone)]
pub struct WheelDriver {
    params: WheelParams,
    gains: TorqueLoopParams,
    health: WheelHealth,
    state: WheelDriverState,
    /// The closed form for a tick length, built on first use (`None` inside when the gains
    /// have none).
    closed_form: Option<(f64, Option<ClosedForm>)>,
    stats: LoopStats,
}

impl WheelDriver {
    /// A nominal driver with zeroed loop state.
    ///
    /// # Errors
    /// Invalid parameters or gains.
    pub fn new(params: WheelParams, gains: TorqueLoopParams) -> Result<Self, ActuatorError> {
        params.validate()?;
        gains.validate()?;
        Ok(Self {
            params,
            gains,
            health: WheelHealth::Nominal,
            state: ZERO_STATE,
            closed_form: None,
            stats: LoopStats::default(),
        })
    }

    /// How the calls so far were computed.
    pub fn loop_stats(&self) -> LoopStats {
        self.stats
    }

    /// The wheel parameters.
    pub fn params(&self) -> &WheelParams {
        &self.params
    }

    /// The loop gains.
    pub fn gains(&self) -> &TorqueLoopParams {
        &self.gains
    }

    /// Current health.
    pub fn health(&self) -> WheelHealth {
        self.health
    }

    /// Changes the health; the loop state is reset on every change.
    pub fn set_health(&mut self, health: WheelHealth) {
        if health != self.health {
            self.state = ZERO_STATE;
        }
        self.health = health;
    }

    /// Snapshot of the loop state.
    pub fn state(&self) -> WheelDriverState {
        self.state
    }

    /// Restores a snapshot.
    ///
    /// # Errors
    /// A non-finite field.
    pub fn restore(&mut self, state: WheelDriverState) -> Result<(), ActuatorError> {
        check_finite("integrator_v", state.integrator_v)?;
        check_finite("measured_torque_nm", state.measured_torque_nm)?;
        check_finite("last_error_nm", state.last_error_nm)?;
        self.state = state;
        Ok(())
    }

    /// Runs the driver for `dt_s` at the commanded net rotor torque `commanded_torque_nm` with
    /// the rotor at `rotor_speed_rad_s` (held over the call); returns the averages over the call.
    ///
    /// # Errors
    /// A `dt_s` that is not finite and `> 0`, or a non-finite command or speed.
    pub fn step(
        &mut self,
        dt_s: f64,
        commanded_torque_nm: f64,
        rotor_speed_rad_s: f64,
    ) -> Result<MotorOutput, ActuatorError> {
        check_positive("dt_s", dt_s)?;
        check_finite("commanded_torque_nm", commanded_torque_nm)?;
        check_finite("rotor_speed_rad_s", rotor_speed_rad_s)?;
        let p = &self.params;
        let omega = rotor_speed_rad_s;
        match self.health {
            WheelHealth::Removed | WheelHealth::Stuck => {
                return Ok(MotorOutput {
                    motor_torque_nm: 0.0,
                    current_a: 0.0,
                    voltage_v: 0.0,
                    power_w: 0.0,
                    rotor_locked: self.health == WheelHealth::Stuck,
                    limited: false,
                });
            }
            WheelHealth::Unpowered => {
                return Ok(MotorOutput {
                    motor_torque_nm: -p.friction_torque_nm(omega),
                    current_a: 0.0,
                    voltage_v: 0.0,
                    power_w: 0.0,
                    rotor_locked: false,
                    limited: false,
                });
            }
            WheelHealth::Nominal => {}
        }
        // Speed governor: one call cannot carry the rotor past ±ω_max.
        let j_over_dt = p.rotor_inertia_kg_m2 / dt_s;
        let hi = j_over_dt * (p.max_speed_rad_s - omega);
        let lo = j_over_dt * (-p.max_speed_rad_s - omega);
        let cmd = commanded_torque_nm.clamp(lo.min(hi), hi.max(lo));
        let mut limited = cmd != commanded_torque_nm;

        let ticks = (dt_s / self.gains.pid_period_s - 1e-9).ceil().max(1.0);
        let n = ticks as usize;
        let h = dt_s / ticks;
        let friction = p.friction_torque_nm(omega);
        let emf = p.back_emf_v_s_per_rad * omega;
        let (u_lo, u_hi) = p.voltage_window_v(omega);
        let u_ff = if self.gains.feedforward {
            p.resistance_ohm * cmd / p.torque_constant_nm_per_a + emf
        } else {
            0.0
        };
        if self.closed_form.as_ref().is_none_or(|(h_s, _)| *h_s != h) {
            self.closed_form = Some((h, ClosedForm::build(p, &self.gains, h)));
        }
        let cf = self.closed_form.as_ref().and_then(|(_, cf)| cf.as_ref());
        let constants = CallConstants {
            cmd_nm: cmd,
            friction_nm: friction,
            emf_v: emf,
            w_v: u_ff - emf,
            u_lo_v: u_lo,
            u_hi_v: u_hi,
            resistance_ohm: p.resistance_ohm,
            torque_constant: p.torque_constant_nm_per_a,
        };
        let g = &self.gains;
        self.stats.calls += 1;
        // (torque, current, voltage, power) summed over the ticks.
        let mut sums = [0.0; 4];
        let mut s = self.state;
        for tick in 0..n {
            // Between limits the rest of the call has a closed form (module header).
            if let Some(cf) = cf
                && cf.apply(n - tick, &constants, &mut s, &mut sums)
            {
                self.stats.closed_form_calls += 1;
                break;
            }
            self.stats.ticks += 1;
            let before = s;
            let e = cmd - s.measured_torque_nm;
            let u_raw = u_ff
                + g.kp_v_per_nm * e
                + s.integrator_v
                + g.kd_v_s_per_nm * (e - s.last_error_nm) / h;
            let u = u_raw.clamp(u_lo, u_hi);
            let clamped = u != u_raw;
            limited |= clamped;
            // Conditional integration: freeze while the error drives further into the limit.
            let pushing_out = (u_raw > u_hi && e > 0.0) || (u_raw < u_lo && e < 0.0);
            if !pushing_out {
                s.integrator_v += g.ki_v_per_nm_s * e * h;
            }
            let i = (u - emf) / p.resistance_ohm;
            let torque = p.torque_constant_nm_per_a * i - friction;
            s.measured_torque_nm = torque;
            s.last_error_nm = e;
            sums[0] += torque;
            sums[1] += i;
            sums[2] += u;
            sums[3] += u * i;
            let rest = (n - tick - 1) as f64;
            // A tick that left the state exactly as it found it (held in a limit with the
            // integrator frozen) is repeated exactly by every later tick.
            let repeats = s.integrator_v.to_bits() == before.integrator_v.to_bits()
                && s.measured_torque_nm.to_bits() == before.measured_torque_nm.to_bits()
                && s.last_error_nm.to_bits() == before.last_error_nm.to_bits();
            // Settled loop (gains without the closed form): once the error this tick saw and
            // the error the next tick will see (after this tick's torque, which already reflects
            // this call's speed and friction) are both below `SETTLED_REL` of the torques
            // involved, both real modes (poles 0.72 and 0.28 per tick) have decayed: two
            // consecutive zeros of a·0.72^k + b·0.28^k need a = b = 0. Every remaining tick
            // repeats this one to within that error, so the rest of the call is added at once;
            // the mean torque moves by at most ≈ 2·SETTLED_REL·scale (test
            // `the_settled_loop_shortcut_matches_the_tick_by_tick_loop`).
            let scale = cmd.abs() + friction.abs();
            let settled =
                e.abs() <= SETTLED_REL * scale && (cmd - torque).abs() <= SETTLED_REL * scale;
            if repeats || settled {
                sums[0] += torque * rest;
                sums[1] += i * rest;
                sums[2] += u * rest;
                sums[3] += u * i * rest;
                break;
            }
        }
        self.state = s;
        let nf = n as f64;
        Ok(MotorOutput {
            motor_torque_nm: sums[0] / nf,
            current_a: sums[1] / nf,
            voltage_v: sums[2] / nf,
            power_w: sums[3] / nf,
            rotor_locked: false,
            limited,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The torque loop of the module header, one tick after another with no shortcut, written
    /// out again from the equations: (mean torque, mean current, mean voltage, mean power).
    fn reference_call(
        p: &WheelParams,
        g: &TorqueLoopParams,
        s: &mut WheelDriverState,
        dt_s: f64,
        cmd_nm: f64,
        omega: f64,
    ) -> [f64; 4] {
        let j_dt = p.rotor_inertia_kg_m2 / dt_s;
        let (lo, hi) = (
            j_dt * (-p.max_speed_rad_s - omega),
            j_dt * (p.max_speed_rad_s - omega),
        );
        let cmd = cmd_nm.clamp(lo.min(hi), hi.max(lo));
        let n = (dt_s / g.pid_period_s - 1e-9).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        let emf = p.back_emf_v_s_per_rad * omega;
        let (u_lo, u_hi) = p.voltage_window_v(omega);
        let u_ff = if g.feedforward {
            p.resistance_ohm * cmd / p.torque_constant_nm_per_a + emf
        } else {
            0.0
        };
        let mut acc = [0.0; 4];
        for _ in 0..n {
            let e = cmd - s.measured_torque_nm;
            let u_raw = u_ff
                + g.kp_v_per_nm * e
                + s.integrator_v
                + g.kd_v_s_per_nm * (e - s.last_error_nm) / h;
            let u = u_raw.clamp(u_lo, u_hi);
            if !((u_raw > u_hi && e > 0.0) || (u_raw < u_lo && e < 0.0)) {
                s.integrator_v += g.ki_v_per_nm_s * e * h;
            }
            let i = (u - emf) / p.resistance_ohm;
            let torque = p.torque_constant_nm_per_a * i - p.friction_torque_nm(omega);
            s.measured_torque_nm = torque;
            s.last_error_nm = e;
            acc[0] += torque;
            acc[1] += i;
            acc[2] += u;
            acc[3] += u * i;
        }
        acc.map(|a| a / n as f64)
    }

    /// Relative agreement of the settled-loop shortcut with tick-by-tick addition: the settled
    /// ticks are taken equal to within `SETTLED_REL` (1e-14) and their sum is one multiplication
    /// instead of up to 1000 additions (rounding ≈ n·ε ≈ 2e-13 at worst).
    const SHORTCUT_REL_TOL: f64 = 1e-12;
    /// Loop state at the end of a call: within a few `SETTLED_REL` of the command.
    const STATE_TOL_REL: f64 = 1e-13;

    #[test]
    fn the_settled_loop_shortcut_matches_the_tick_by_tick_loop() {
        let p = WheelParams::tekever_ec20();
        let g = TorqueLoopParams::default_for(&p);
        let mut d = WheelDriver::new(p.clone(), g.clone()).unwrap();
        // Tick by tick: the closed form off, as for gains that have none.
        d.closed_form = Some((1e-3, None));
        let mut s = ZERO_STATE;
        let mut omega = 50.0;
        // 1 s calls (1000 ticks) with commands that change sign, saturate the current and the
        // speed governor, and settle: every branch of the loop.
        let cmds = [2e-3, 2e-3, -1e-3, 5e-2, -5e-2, 1e-5, 0.0, 7e-3, -7e-3, 3e-4];
        for (k, &cmd) in cmds.iter().cycle().take(60).enumerate() {
            let want = reference_call(&p, &g, &mut s, 1.0, cmd, omega);
            let got = d.step(1.0, cmd, omega).unwrap();
            let got = [
                got.motor_torque_nm,
                got.current_a,
                got.voltage_v,
                got.power_w,
            ];
            // Scales of torque, current, voltage and power set by the torques involved.
            let tau = cmd.abs() + p.coulomb_friction_nm;
            let amp = tau / p.torque_constant_nm_per_a;
            let floor = [
                tau,
                amp,
                p.resistance_ohm * amp,
                p.resistance_ohm * amp * amp,
            ];
            for ((a, b), f) in got.iter().zip(want).zip(floor) {
                let scale = b.abs() + f;
                assert!(
                    (a - b).abs() <= SHORTCUT_REL_TOL * scale,
                    "call {k}: {got:?} vs {want:?}"
                );
            }
            // The state carried to the next call agrees to the same order (the loop keeps
            // shrinking an already negligible error in the reference): compared as torque.
            let g_v = p.torque_constant_nm_per_a / p.resistance_ohm;
            let scale = tau;
            let dt = (d.state().measured_torque_nm - s.measured_torque_nm).abs();
            let di = g_v * (d.state().integrator_v - s.integrator_v).abs();
            assert!(
                dt <= STATE_TOL_REL * scale && di <= STATE_TOL_REL * scale,
                "call {k}"
            );
            // Keep the two in step so that each call is compared from the same state.
            s = d.state();
            omega = (omega + want[0] / p.rotor_inertia_kg_m2).clamp(-900.0, 900.0);
        }
        assert_eq!(d.loop_stats().closed_form_calls, 0);
    }

    /// Compares `d` with [`reference_call`] over `calls` of (dt, command, rotor speed): the
    /// means to `SHORTCUT_REL_TOL` and the carried state to `STATE_TOL_REL` of the torques
    /// involved (the transient `d` of the call included: the closed form's rounding scales
    /// with it). Returns which calls were limited.
    fn compare_with_reference(d: &mut WheelDriver, calls: &[(f64, f64, f64)]) -> Vec<bool> {
        let p = d.params().clone();
        let g = d.gains().clone();
        let mut s = d.state();
        let mut limited = Vec::new();
        for (k, &(dt, cmd, omega)) in calls.iter().enumerate() {
            let before = s;
            let want = reference_call(&p, &g, &mut s, dt, cmd, omega);
            let out = d.step(dt, cmd, omega).unwrap();
            limited.push(out.limited);
            let got = [
                out.motor_torque_nm,
                out.current_a,
                out.voltage_v,
                out.power_w,
            ];
            let tau = cmd.abs()
                + p.friction_torque_nm(omega).abs()
                + before.measured_torque_nm.abs()
                + 1e-6;
            let amp = tau / p.torque_constant_nm_per_a;
            let volt = p.resistance_ohm * amp + (p.back_emf_v_s_per_rad * omega).abs();
            let floor = [tau, amp, volt, volt * amp];
            for ((a, b), f) in got.iter().zip(want).zip(floor) {
                assert!(
                    (a - b).abs() <= SHORTCUT_REL_TOL * (b.abs() + f),
                    "call {k} (dt {dt}, cmd {cmd}, ω {omega}): {got:?} vs {want:?}"
                );
            }
            let g_v = p.torque_constant_nm_per_a / p.resistance_ohm;
            let st = d.state();
            let diffs = [
                (st.measured_torque_nm - s.measured_torque_nm).abs(),
                g_v * (st.integrator_v - s.integrator_v).abs(),
                (st.last_error_nm - s.last_error_nm).abs(),
            ];
            assert!(
                diffs.iter().all(|x| *x <= STATE_TOL_REL * tau),
                "call {k}: state {st:?} vs {s:?}"
            );
            s = st;
        }
        limited
    }

    /// Calls that leave every limit alone, then saturate the current, the voltage (high speed:
    /// `K_e ω + R I_max > 6 V`) and the speed governor (near `ω_max`), for 1000, 100, 34 and 10
    /// ticks per call.
    fn limit_calls() -> Vec<(f64, f64, f64)> {
        let mut calls = Vec::new();
        for dt in [1.0, 0.1, 0.0333, 0.01] {
            for (cmd, omega) in [
                (2e-3, 50.0),
                (2.1e-3, 52.0),
                (-1e-3, 55.0),
                (1e-5, 0.05), // inside the Coulomb band
                (0.0, -0.02),
                (5e-2, 100.0), // current limit
                (5e-2, 101.0),
                (-4e-3, 101.0),
                (3e-3, 900.0), // voltage limit: U_hi = 6 V at 900 rad/s
                (3e-3, 900.0),
                (1e-3, 900.0),
                (-2e-3, 900.0),
                (1e-3, 942.4), // speed governor: ω_max − ω = 0.078 rad/s
                (-1e-3, 941.0),
                (7e-3, -300.0),
                (-7.6e-3, -300.0),
                (4e-4, -300.0),
                (4e-4, -300.0),
            ] {
                calls.push((dt, cmd, omega));
            }
        }
        calls
    }

    #[test]
    fn the_closed_form_matches_the_tick_by_tick_loop() {
        let p = WheelParams::tekever_ec20();
        let calls = limit_calls();
        // Our gains; the same with proportional and derivative action; no feed-forward.
        let g0 = TorqueLoopParams::default_for(&p);
        let gain = p.torque_constant_nm_per_a / p.resistance_ohm;
        let gains = [
            g0.clone(),
            TorqueLoopParams {
                kp_v_per_nm: 0.3 / gain,
                kd_v_s_per_nm: 0.05 * g0.pid_period_s / gain,
                ..g0.clone()
            },
            TorqueLoopParams {
                feedforward: false,
                kp_v_per_nm: 0.5 / gain,
                ..g0.clone()
            },
        ];
        for g in gains {
            let mut d = WheelDriver::new(p.clone(), g.clone()).unwrap();
            let limited = compare_with_reference(&mut d, &calls);
            let stats = d.loop_stats();
            // Every limit was hit at every call length (current: call 5, voltage: 8, speed
            // governor: 12 of each block of 18), and the closed form carried most calls.
            for block in limited.chunks(18) {
                assert!(block[5] && block[8] && block[12], "{g:?}: {limited:?}");
            }
            assert!(
                stats.closed_form_calls * 2 >= stats.calls,
                "{g:?}: {stats:?}"
            );
            assert!(stats.ticks > 0);
        }
        // The bench wheel (no friction, 7.59 mN m current limit) held at its torque limit.
        let mut q = p.clone();
        q.coulomb_friction_nm = 0.0;
        q.viscous_friction_nm_s_per_rad = 0.0;
        q.current_limit_a = 7.59e-3 / q.torque_constant_nm_per_a;
        let mut d = WheelDriver::new(q.clone(), TorqueLoopParams::default_for(&q)).unwrap();
        let held: Vec<_> = (0..20)
            .map(|k| (1.0, if k < 10 { 7.59e-3 } else { -1e-3 }, 10.0 * k as f64))
            .collect();
        compare_with_reference(&mut d, &held);
    }

    /// A 1 s call costs a handful of ticks once the closed form applies (the reason for it).
    #[test]
    fn the_closed_form_replaces_the_ticks_of_an_unlimited_call() {
        let mut d = driver();
        for k in 0..100 {
            d.step(1.0, 1e-3 * (k as f64 * 0.1).sin(), 50.0 + k as f64)
                .unwrap();
        }
        let stats = d.loop_stats();
        assert_eq!(stats.closed_form_calls, 100, "{stats:?}");
        assert_eq!(stats.ticks, 0, "{stats:?}");
    }

    fn driver() -> WheelDriver {
        let p = WheelParams::tekever_ec20();
        let g = TorqueLoopParams::default_for(&p);
        WheelDriver::new(p, g).unwrap()
    }

    #[test]
    fn table_7_conversions() {
        let p = WheelParams::tekever_ec20();
        assert!((p.rotor_inertia_kg_m2 - 8.6137e-5).abs() < 1e-12);
        assert!((p.max_speed_rad_s - 942.477_796).abs() < 1e-5);
        // eq. 97 is 20 % / 80 % of 0.5 mN m at the 9350 rpm no-load speed.
        let w_nl = 9350.0 * RAD_S_PER_RPM;
        assert!((p.viscous_friction_nm_s_per_rad * w_nl - 0.4e-3).abs() < 1e-6);
        assert!((p.friction_torque_nm(w_nl) - 0.5e-3).abs() < 1e-6);
    }

    /// With no load the steady state of `K_m(U − K_e ω)/R = C_c + C_d ω` at U = 6 V is the
    /// closed-form no-load speed of the model.
    #[test]
    fn no_load_speed_closed_form() {
        let p = WheelParams::tekever_ec20();
        let g = p.torque_constant_nm_per_a / p.resistance_ohm;
        let w = (g * p.voltage_limit_v - p.coulomb_friction_nm)
            / (g * p.back_emf_v_s_per_rad + p.viscous_friction_nm_s_per_rad);
        let u = p.voltage_limit_v;
        let i = (u - p.back_emf_v_s_per_rad * w) / p.resistance_ohm;
        assert!((p.torque_constant_nm_per_a * i - p.friction_torque_nm(w)).abs() < 1e-15);
        println!("model no-load speed {:.1} rpm", w / RAD_S_PER_RPM);
        assert!((w / RAD_S_PER_RPM - 9443.0).abs() < 5.0);
    }

    #[test]
    fn failure_modes() {
        let mut d = driver();
        d.set_health(WheelHealth::Unpowered);
        let o = d.step(0.01, 5e-3, 300.0).unwrap();
        assert_eq!(o.current_a, 0.0);
        assert_eq!(o.motor_torque_nm, -d.params().friction_torque_nm(300.0));
        d.set_health(WheelHealth::Stuck);
        let o = d.step(0.01, 5e-3, 0.0).unwrap();
        assert!(o.rotor_locked);
        assert_eq!(o.motor_torque_nm, 0.0);
        d.set_health(WheelHealth::Removed);
        let o = d.step(0.01, 5e-3, 0.0).unwrap();
        assert!(!o.rotor_locked && o.motor_torque_nm == 0.0 && o.power_w == 0.0);
        d.set_health(WheelHealth::Nominal);
        assert_eq!(d.state(), ZERO_STATE);
        assert!(d.step(0.0, 1e-3, 0.0).is_err());
        assert!(d.step(0.01, f64::NAN, 0.0).is_err());
    }

    #[test]
    fn params_roundtrip_and_reject_unknown_fields() {
        let p = WheelParams::tekever_ec20();
        let json = serde_json::to_string(&p).unwrap();
        let mut back = serde_json::from_str::<WheelParams>(&json).unwrap();
        // serde_json's default float parser may be one ulp off on the round trip.
        assert!((back.max_speed_rad_s / p.max_speed_rad_s - 1.0).abs() < 1e-15);
        back.max_speed_rad_s = p.max_speed_rad_s;
        assert_eq!(back, p);
        assert!(
            serde_json::from_str::<WheelParams>(&json.replacen('{', "{\"inductance_h\":1,", 1))
                .is_err()
        );
        let g = TorqueLoopParams::default_for(&p);
        let json = serde_json::to_string(&g).unwrap();
        assert_eq!(serde_json::from_str::<TorqueLoopParams>(&json).unwrap(), g);
    }

    /// Snapshot and restore resume bit-identically.
    #[test]
    fn snapshot_restore_is_bit_identical() {
        let mut a = driver();
        for k in 0..50 {
            a.step(0.01, 2e-3, k as f64).unwrap();
        }
        let mut b = driver();
        b.restore(a.state()).unwrap();
        for k in 0..50 {
            assert_eq!(
                a.step(0.01, -3e-3, 50.0 - k as f64).unwrap(),
                b.step(0.01, -3e-3, 50.0 - k as f64).unwrap()
            );
        }
    }
}
