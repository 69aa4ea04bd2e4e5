//! Ray-traced exposure of the panels to a parallel beam (air flow or sunlight): the Ray Tracing
//! Panel method the thesis takes from Mostaza Prieto (2017) and applies by hand in eq. 66–73.
//!
//! # Method
//! Each panel facing the beam (`n · d > 0`, `d` the unit vector pointing *upstream*, towards
//! where the molecules or photons come from) is sampled on a regular `N × N` grid of cell
//! centres. From every sample a ray is cast upstream, `p + t d` with `t > 0`; the sample is
//! shadowed if the ray crosses any other plate (either face — a plate blocks from both sides).
//! The lit area is `A × (lit samples) / N²` and the centre of pressure of the lit part is the
//! mean of the lit sample points. The method is deterministic: same inputs, same bits.
//!
//! Eq. 69–73 are the special case of the right wing shadowed by the body; the unit tests check
//! the ray tracer against them.
//!
//! # Two implementations of the same sampling
//! - [`exposures_sampled`] casts the `N²` rays one by one against every occluding plate
//!   (`N² × plates` ray–plate tests per panel): the reference.
//! - [`exposures`] (used by the simulator) decides the same samples row by row. On a panel,
//!   the sample point is affine in its grid coordinates `(a, b)` ∈ (−1, 1)², `p = c + a u + b v`;
//!   the ray parameter `t` at which `p + t d` meets an occluder's plane, and the in-plane
//!   coordinates of that crossing, are affine in `p`, so also in `(a, b)`. For one row (fixed `a`)
//!   the three hit conditions (`t > ε`, `|α| ≤ 1`, `|β| ≤ 1`) are each an interval of `b`, the
//!   shadow of one occluder on the row is their intersection, and the samples it covers are a
//!   range of column indices found in closed form. The lit count and the sum of the lit sample
//!   points follow from the union of those ranges (arithmetic series): at most `N × plates`
//!   interval computations per panel instead of `N² × plates` ray casts (24× fewer at
//!   `N` = 24). The shadow of one occluder on the panel's square is a convex polygon (the square
//!   clipped by the five half-planes of the conditions); rows outside its extent in `a` are
//!   skipped, and an occluder whose polygon is empty is dropped (most pairs, in most attitudes).
//!   The polygon is widened by 1e-9 (half-lengths; metres for `t`) so that rounding in the
//!   clipping cannot skip a row the intervals would have shadowed.
//!
//!   Both decide every sample by the same exact inequalities; they differ only in rounding
//!   (the affine coefficients are formed once instead of per ray), so a sample can come out
//!   differently only when it lies within rounding (~1e-15 m) of a shadow edge, a plate edge or
//!   the `ε` plane. The lit area then differs by one cell, `A/N²`; the centroid of the lit part
//!   differs by the rounding of its sum otherwise (≲ 1e-15 m). The unit test
//!   `row_interval_exposures_match_the_ray_by_ray_reference` checks identical lit counts and
//!   centroids to 1e-12 m against [`exposures_sampled`] over 2000 pseudo-random directions,
//!   stowed and deployed, at three resolutions.
//!
//! # Limitations
//! - Each cell is either lit or dark; a shadow edge that crosses a cell is resolved to the cell
//!   size (`edge / N`), so the lit area error is at most one cell per crossed cell along the edge.
//! - Rays that start on a plate's plane (the wing faces are coplanar with the bottom face) only
//!   count crossings at `t > RAY_EPSILON_M`; rays grazing a plane (`|d · n| < 1e-12`) never hit.
//! - No multiple reflections: re-emitted molecules and reflected photons do not hit other panels.
use nalgebra::{Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::DisturbanceError;
use crate::geometry::Panel;

/// Ray parameters below this are the starting plane itself (the spacecraft is metre-sized, so
/// one nanometre is far below any geometric feature and far above rounding of ~1e-16 m).
const RAY_EPSILON_M: f64 = 1e-9;
/// `|d · n|` below this means the ray runs along the plate's plane and cannot cross it.
const GRAZING_COSINE: f64 = 1e-12;

/// Sampling resolution of the ray tracer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Samples along each edge of every panel (`N`; N² samples per panel).
    pub samples_per_edge: usize,
}

impl Default for Resolution {
    /// 24 × 24 per panel: 37 mm cells on the wings, 12 × 10 mm on the front face.
    fn default() -> Self {
        Resolution {
            samples_per_edge: 24,
        }
    }
}

/// How much of one panel the beam reaches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exposure {
    /// Cosine between the outward normal and the upstream direction (the thesis' `sin θ_i`,
    /// eq. 67); the panel faces the beam when positive.
    pub cos_incidence: f64,
    /// Lit (unshadowed) area \[m²\]; zero when the panel faces away.
    pub lit_area_m2: f64,
    /// Centroid of the lit area relative to the centre of mass, body axes \[m\]; the panel
    /// centroid when nothing is lit.
    pub lit_centroid_b_m: Vector3<f64>,
}

/// Precomputed occluding plate.
struct Plate {
    centre: Vector3<f64>,
    normal: Vector3<f64>,
    half_u: Vector3<f64>,
    half_v: Vector3<f64>,
    inv_u2: f64,
    inv_v2: f64,
    convex_solid: Option<usize>,
}

fn ray_hits(p: &Vector3<f64>, d: &Vector3<f64>, plate: &Plate) -> bool {
    let denom = d.dot(&plate.normal);
    if denom.abs() < GRAZING_COSINE {
        return false;
    }
    let t = (plate.centre - p).dot(&plate.normal) / denom;
    if t <= RAY_EPSILON_M {
        return false;
    }
    let q = p + d * t - plate.centre;
    (q.dot(&plate.half_u) * plate.inv_u2).abs() <= 1.0
        && (q.dot(&plate.half_v) * plate.inv_v2).abs() <= 1.0
}

/// The samples per edge, refusing zero.
fn check_resolution(resolution: Resolution) -> Result<usize, DisturbanceError> {
    let n = resolution.samples_per_edge;
    if n == 0 {
        return Err(DisturbanceError::InvalidCount {
            field: "resolution.samples_per_edge",
            value: n,
            expected: "at least 1 sample per edge",
        });
    }
    Ok(n)
}

/// One occluder per plate: the two faces of a wing share a plate index.
fn occluding_plates(panels: &[Panel]) -> Vec<(usize, Plate)> {
    let mut plates: Vec<(usize, Plate)> = Vec::with_capacity(panels.len());
    for p in panels {
        if plates.iter().all(|(idx, _)| *idx != p.plate) {
            plates.push((
                p.plate,
                Plate {
                    centre: p.centroid_b_m,
                    normal: p.normal_b.into_inner(),
                    half_u: p.half_u_b_m,
                    half_v: p.half_v_b_m,
                    inv_u2: 1.0 / p.half_u_b_m.norm_squared(),
                    inv_v2: 1.0 / p.half_v_b_m.norm_squared(),
                    convex_solid: p.convex_solid,
                },
            ));
        }
    }
    plates
}

/// Whether `plate` can shadow `panel`: not itself, not a face of the same convex solid.
fn can_shadow(panel: &Panel, plate_index: usize, plate: &Plate) -> bool {
    plate_index != panel.plate
        && (plate.convex_solid.is_none() || plate.convex_solid != panel.convex_solid)
}

/// The exposure of a panel facing away from the beam.
fn unlit(panel: &Panel, cos_incidence: f64) -> Exposure {
    Exposure {
        cos_incidence,
        lit_area_m2: 0.0,
        lit_centroid_b_m: panel.centroid_b_m,
    }
}

/// Exposure of every panel to a parallel beam arriving from `upstream_b` (unit vector from the
/// spacecraft towards the source, body axes), one [`Exposure`] per panel in the same order:
/// the reference implementation, one ray per sample against every occluding plate.
///
/// # Errors
/// `samples_per_edge` of zero.
pub fn exposures_sampled(
    panels: &[Panel],
    upstream_b: &Unit<Vector3<f64>>,
    resolution: Resolution,
) -> Result<Vec<Exposure>, DisturbanceError> {
    let n = check_resolution(resolution)?;
    let plates = occluding_plates(panels);
    let d = upstream_b.into_inner();
    let inv_n = 1.0 / n as f64;
    let out = panels
        .iter()
        .map(|panel| {
            let cos_incidence = panel.normal_b.dot(&d);
            if cos_incidence <= 0.0 {
                return unlit(panel, cos_incidence);
            }
            let occluders: Vec<&Plate> = plates
                .iter()
                .filter(|(idx, pl)| can_shadow(panel, *idx, pl))
                .map(|(_, pl)| pl)
                .collect();
            let mut lit = 0usize;
            let mut sum = Vector3::zeros();
            for i in 0..n {
                let a = (2.0 * i as f64 + 1.0) * inv_n - 1.0;
                for j in 0..n {
                    let b = (2.0 * j as f64 + 1.0) * inv_n - 1.0;
                    let p = panel.centroid_b_m + panel.half_u_b_m * a + panel.half_v_b_m * b;
                    if !occluders.iter().any(|pl| ray_hits(&p, &d, pl)) {
                        lit += 1;
                        sum += p;
                    }
                }
            }
            let fraction = lit as f64 * inv_n * inv_n;
            Exposure {
                cos_incidence,
                lit_area_m2: panel.area_m2 * fraction,
                lit_centroid_b_m: if lit > 0 {
                    sum / lit as f64
                } else {
                    panel.centroid_b_m
                },
            }
        })
        .collect();
    Ok(out)
}

/// The three quantities of the hit conditions of one occluder on one panel, as affine functions
/// `[c0, ca, cb]` ↦ `c0 + ca a + cb b` of the panel's grid coordinates `(a, b)`.
struct ShadowCoefficients {
    /// Ray parameter `t` of the crossing with the occluder's plane \[m\].
    t: [f64; 3],
    /// In-plane coordinate along the occluder's `half_u`, in half-lengths.
    alpha: [f64; 3],
    /// In-plane coordinate along the occluder's `half_v`, in half-lengths.
    beta: [f64; 3],
    /// Extent of the shadow in `a` (widened by [`SHADOW_MARGIN`]).
    a_range: (f64, f64),
}

/// Widening of the shadow polygon used only to skip rows \[half-lengths; metres for `t`\]:
/// far above rounding, far below a sample spacing.
const SHADOW_MARGIN: f64 = 1e-9;

/// A convex polygon in the panel's (a, b) square, at most 4 + 5 vertices (the square clipped by
/// five half-planes), on the stack.
struct ConvexPolygon {
    v: [(f64, f64); 12],
    len: usize,
}

impl ConvexPolygon {
    fn square() -> Self {
        let mut v = [(0.0, 0.0); 12];
        v[..4].copy_from_slice(&[(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]);
        Self { v, len: 4 }
    }

    /// Keeps the part where `h0 + ha a + hb b ≥ 0` (Sutherland–Hodgman, one edge).
    fn clip(&mut self, h: &[f64; 3]) {
        let f = |p: (f64, f64)| h[0] + h[1] * p.0 + h[2] * p.1;
        let mut out = [(0.0, 0.0); 12];
        let mut len = 0;
        for i in 0..self.len {
            let (p, q) = (self.v[i], self.v[(i + 1) % self.len]);
            let (fp, fq) = (f(p), f(q));
            if fp >= 0.0 && len < out.len() {
                out[len] = p;
                len += 1;
            }
            if (fp >= 0.0) != (fq >= 0.0) && len < out.len() {
                let w = fp / (fp - fq);
                out[len] = (p.0 + (q.0 - p.0) * w, p.1 + (q.1 - p.1) * w);
                len += 1;
            }
        }
        self.v = out;
        self.len = len;
    }

    /// Smallest and largest `a` of the vertices, widened by [`SHADOW_MARGIN`].
    fn a_range(&self) -> (f64, f64) {
        let a = self.v[..self.len].iter().map(|p| p.0);
        let lo = a.clone().fold(f64::INFINITY, f64::min);
        let hi = a.fold(f64::NEG_INFINITY, f64::max);
        (lo - SHADOW_MARGIN, hi + SHADOW_MARGIN)
    }
}

impl ShadowCoefficients {
    /// `None` when the beam grazes the occluder's plane (no sample is ever hit, as in
    /// [`ray_hits`]) or when the occluder's shadow cannot reach the panel.
    fn new(panel: &Panel, plate: &Plate, d: &Vector3<f64>) -> Option<Self> {
        let denom = d.dot(&plate.normal);
        if denom.abs() < GRAZING_COSINE {
            return None;
        }
        let n = &plate.normal;
        let (c, u, v) = (&panel.centroid_b_m, &panel.half_u_b_m, &panel.half_v_b_m);
        // p = c + a u + b v;  t = (centre − p)·n / denom;  q = p + t d − centre.
        let t = [
            (plate.centre - c).dot(n) / denom,
            -u.dot(n) / denom,
            -v.dot(n) / denom,
        ];
        let q0 = c - plate.centre + d * t[0];
        let qa = u + d * t[1];
        let qb = v + d * t[2];
        let along = |axis: &Vector3<f64>, inv2: f64| {
            [
                q0.dot(axis) * inv2,
                qa.dot(axis) * inv2,
                qb.dot(axis) * inv2,
            ]
        };
        let mut s = Self {
            t,
            alpha: along(&plate.half_u, plate.inv_u2),
            beta: along(&plate.half_v, plate.inv_v2),
            a_range: (-1.0, 1.0),
        };
        // The shadow on the panel's square (a, b) ∈ [−1, 1]² is the convex polygon where all
        // three conditions hold. Clip the square by them, each widened by SHADOW_MARGIN (so a
        // rounding-level sliver is never lost), and keep the polygon's extent in `a`: rows
        // outside it need no interval, and an empty polygon (most pairs, in most attitudes)
        // removes the occluder altogether.
        let [t0, ta, tb] = s.t;
        let (alpha, beta) = (s.alpha, s.beta);
        // First the cheap test: each quantity is affine on the square, so its extremes are
        // c0 ± (|ca| + |cb|); an occluder whose crossing stays behind the panel or outside the
        // plate over the whole square shadows nothing.
        let range = |c: &[f64; 3]| {
            (
                c[0] - c[1].abs() - c[2].abs(),
                c[0] + c[1].abs() + c[2].abs(),
            )
        };
        let (_, t_max) = range(&s.t);
        let (a_min, a_max) = range(&alpha);
        let (b_min, b_max) = range(&beta);
        if t_max <= RAY_EPSILON_M || a_min > 1.0 || a_max < -1.0 || b_min > 1.0 || b_max < -1.0 {
            return None;
        }
        let half_planes = [
            [t0 - RAY_EPSILON_M + SHADOW_MARGIN, ta, tb],
            [1.0 + SHADOW_MARGIN - alpha[0], -alpha[1], -alpha[2]],
            [1.0 + SHADOW_MARGIN + alpha[0], alpha[1], alpha[2]],
            [1.0 + SHADOW_MARGIN - beta[0], -beta[1], -beta[2]],
            [1.0 + SHADOW_MARGIN + beta[0], beta[1], beta[2]],
        ];
        let mut polygon = ConvexPolygon::square();
        for h in &half_planes {
            polygon.clip(h);
            if polygon.len == 0 {
                return None;
            }
        }
        s.a_range = polygon.a_range();
        Some(s)
    }

    /// Whether row `a` can meet the shadow at all.
    fn reaches_row(&self, a: f64) -> bool {
        (self.a_range.0..=self.a_range.1).contains(&a)
    }

    /// The column indices `j` (sample `b_j = (2j + 1)/N − 1`) of row `a` that the occluder
    /// shadows, as an inclusive range, or `None`.
    fn shadowed_columns(&self, a: f64, n: usize) -> Option<(usize, usize)> {
        let (mut lo, mut hi) = (-1.0_f64, 1.0_f64);
        // t > ε.
        let kt = self.t[0] + self.t[1] * a;
        let mt = self.t[2];
        if mt > 0.0 {
            lo = lo.max((RAY_EPSILON_M - kt) / mt);
        } else if mt < 0.0 {
            hi = hi.min((RAY_EPSILON_M - kt) / mt);
        } else if kt <= RAY_EPSILON_M {
            return None;
        }
        // |k + m b| ≤ 1 for both in-plane coordinates.
        for c in [&self.alpha, &self.beta] {
            let k = c[0] + c[1] * a;
            let m = c[2];
            if m != 0.0 {
                let (b1, b2) = ((-1.0 - k) / m, (1.0 - k) / m);
                lo = lo.max(b1.min(b2));
                hi = hi.min(b1.max(b2));
            } else if k.abs() > 1.0 {
                return None;
            }
        }
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return None;
        }
        // b_j ≥ lo ⇔ j ≥ ((lo + 1) N − 1)/2, and likewise for hi; lo, hi are within [−1, 1].
        let half_n = 0.5 * n as f64;
        let j_lo = ((lo + 1.0) * half_n - 0.5).ceil().max(0.0);
        let j_hi = ((hi + 1.0) * half_n - 0.5).floor().min(n as f64 - 1.0);
        (j_lo <= j_hi).then_some((j_lo as usize, j_hi as usize))
    }
}

/// Exposure of every panel to a parallel beam arriving from `upstream_b` (unit vector from the
/// spacecraft towards the source, body axes), one [`Exposure`] per panel in the same order.
///
/// The same samples as [`exposures_sampled`], decided row by row in closed form (see the
/// module documentation for the method and how far the two can differ).
///
/// # Errors
/// `samples_per_edge` of zero.
pub fn exposures(
    panels: &[Panel],
    upstream_b: &Unit<Vector3<f64>>,
    resolution: Resolution,
) -> Result<Vec<Exposure>, DisturbanceError> {
    let n = check_resolution(resolution)?;
    let plates = occluding_plates(panels);
    let d = upstream_b.into_inner();
    let inv_n = 1.0 / n as f64;
    // Σ_{j=0}^{N−1} (2j + 1) = N².
    let n_u64 = n as u64;
    let mut shadows: Vec<ShadowCoefficients> = Vec::with_capacity(plates.len());
    let mut covered: Vec<(usize, usize)> = Vec::with_capacity(plates.len());
    let out = panels
        .iter()
        .map(|panel| {
            let cos_incidence = panel.normal_b.dot(&d);
            if cos_incidence <= 0.0 {
                return unlit(panel, cos_incidence);
            }
            shadows.clear();
            shadows.extend(
                plates
                    .iter()
                    .filter(|(idx, pl)| can_shadow(panel, *idx, pl))
                    .filter_map(|(_, pl)| ShadowCoefficients::new(panel, pl, &d)),
            );
            // Lit count, Σ a over lit samples, Σ (2j + 1) over lit samples (exact integers).
            let mut lit = 0u64;
            let mut sum_a = 0.0;
            let mut sum_odd = 0u64;
            for i in 0..n {
                let a = (2.0 * i as f64 + 1.0) * inv_n - 1.0;
                covered.clear();
                covered.extend(
                    shadows
                        .iter()
                        .filter(|s| s.reaches_row(a))
                        .filter_map(|s| s.shadowed_columns(a, n)),
                );
                covered.sort_unstable();
                // Union of the shadowed ranges, in ascending start order.
                let (mut row_dark, mut row_dark_odd) = (0u64, 0u64);
                let mut next = 0usize; // first column not yet counted as dark
                for &(j0, j1) in covered.iter() {
                    let start = j0.max(next);
                    if start > j1 {
                        continue;
                    }
                    let (s, e) = (start as u64, j1 as u64 + 1);
                    row_dark += e - s;
                    row_dark_odd += e * e - s * s;
                    next = j1 + 1;
                }
                let row_lit = n_u64 - row_dark;
                lit += row_lit;
                sum_a += row_lit as f64 * a;
                sum_odd += n_u64 * n_u64 - row_dark_odd;
            }
            let fraction = lit as f64 * inv_n * inv_n;
            let lit_centroid_b_m = if lit > 0 {
                // Σ b_j = Σ (2j + 1)/N − count.
                let mean_a = sum_a / lit as f64;
                let mean_b = (sum_odd as f64 * inv_n - lit as f64) / lit as f64;
                panel.centroid_b_m + panel.half_u_b_m * mean_a + panel.half_v_b_m * mean_b
            } else {
                panel.centroid_b_m
            };
            Exposure {
                cos_incidence,
                lit_area_m2: panel.area_m2 * fraction,
                lit_centroid_b_m,
            }
        })
        .collect();
    Ok(out)
}
