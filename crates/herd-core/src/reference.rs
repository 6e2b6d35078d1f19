//! The reference path Γ and its time law (MATH.md §2.3).
//!
//! A planner's polyline is fitted by a natural cubic spline (C²) in the cumulative chord
//! length `u`, then re-parameterised by arc length σ with a dense table refined by Newton's
//! method, so that `‖Γ'(σ)‖ = 1` to round-off. A symmetric trapezoidal speed profile
//! σ = s(t) gives Γ(t), Γ̇(t), Γ̈(t) and the unit tangent τ(t).

use crate::geom::Vec2;

/// Why a spline could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SplineError {
    /// Fewer than two distinct knots.
    #[error("a path needs at least 2 distinct points, got {0}")]
    TooFewPoints(usize),
    /// A knot with a non-finite coordinate.
    #[error("path point {0} is not finite")]
    NonFinite(usize),
}

/// A natural cubic spline through knots `p_i` at parameters `u_i` (chord length).
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSpline {
    u: Vec<f64>,
    p: Vec<Vec2>,
    /// Second derivatives at the knots.
    m: Vec<Vec2>,
}

impl CubicSpline {
    /// Fits the spline through `points`, parameterised by cumulative chord length.
    /// Consecutive duplicates (closer than 1e-9 m) are dropped.
    pub fn through(points: &[Vec2]) -> Result<Self, SplineError> {
        let (u, p) = Self::knots_of(points)?;
        let m = natural_second_derivatives(&u, &p);
        Ok(Self { u, p, m })
    }

    /// Fits the spline through `points` with its first derivative at the first knot equal to
    /// `start_tangent` (a unit vector: with chord-length parameters the derivative is the unit
    /// tangent there) and a natural end. This is how a replanned reference is spliced onto
    /// the one being followed with Γ and the direction of Γ̇ continuous (MATH.md §10.6).
    pub fn through_with_start_tangent(points: &[Vec2], start_tangent: Vec2) -> Result<Self, SplineError> {
        if !(start_tangent.x.is_finite() && start_tangent.y.is_finite()) {
            return Err(SplineError::NonFinite(0));
        }
        let (u, p) = Self::knots_of(points)?;
        let m = clamped_start_second_derivatives(&u, &p, start_tangent);
        Ok(Self { u, p, m })
    }

    /// The knots without consecutive duplicates and their chord-length parameters.
    fn knots_of(points: &[Vec2]) -> Result<(Vec<f64>, Vec<Vec2>), SplineError> {
        if let Some(i) = points.iter().position(|p| !(p.x.is_finite() && p.y.is_finite())) {
            return Err(SplineError::NonFinite(i));
        }
        let mut p: Vec<Vec2> = Vec::with_capacity(points.len());
        for q in points {
            if p.last().is_none_or(|l| (q - l).norm() > 1e-9) {
                p.push(*q);
            }
        }
        if p.len() < 2 {
            return Err(SplineError::TooFewPoints(p.len()));
        }
        let mut u = Vec::with_capacity(p.len());
        u.push(0.0);
        for i in 1..p.len() {
            u.push(u[i - 1] + (p[i] - p[i - 1]).norm());
        }
        Ok((u, p))
    }

    /// The knots.
    pub fn knots(&self) -> &[Vec2] {
        &self.p
    }

    /// The knot parameters (chord length).
    pub fn knot_parameters(&self) -> &[f64] {
        &self.u
    }

    /// Parameter range end.
    pub fn u_max(&self) -> f64 {
        *self.u.last().expect("at least two knots")
    }

    /// Segment index holding `u` (clamped).
    pub fn segment(&self, u: f64) -> usize {
        let n = self.u.len() - 1;
        match self.u.binary_search_by(|x| x.total_cmp(&u)) {
            Ok(i) => i.min(n - 1),
            Err(0) => 0,
            Err(i) => (i - 1).min(n - 1),
        }
    }

    /// Position and its first three derivatives in `u` at `u` (clamped to the range).
    pub fn eval(&self, u: f64) -> [Vec2; 4] {
        let u = u.clamp(0.0, self.u_max());
        self.eval_in(self.segment(u), u)
    }

    fn eval_in(&self, i: usize, u: f64) -> [Vec2; 4] {
        let (u0, u1) = (self.u[i], self.u[i + 1]);
        let h = u1 - u0;
        let (a, b) = (u1 - u, u - u0);
        let (m0, m1, p0, p1) = (self.m[i], self.m[i + 1], self.p[i], self.p[i + 1]);
        let c0 = p0 / h - m0 * h / 6.0;
        let c1 = p1 / h - m1 * h / 6.0;
        let pos = m0 * (a * a * a) / (6.0 * h) + m1 * (b * b * b) / (6.0 * h) + c0 * a + c1 * b;
        let d1 = -m0 * (a * a) / (2.0 * h) + m1 * (b * b) / (2.0 * h) - c0 + c1;
        let d2 = m0 * (a / h) + m1 * (b / h);
        let d3 = (m1 - m0) / h;
        [pos, d1, d2, d3]
    }
}

/// Natural-spline second derivatives by the Thomas algorithm (tridiagonal, per coordinate).
fn natural_second_derivatives(u: &[f64], p: &[Vec2]) -> Vec<Vec2> {
    let n = p.len();
    let mut m = vec![Vec2::zeros(); n];
    if n < 3 {
        return m;
    }
    // Interior equations: h_{i-1} M_{i-1} + 2(h_{i-1}+h_i) M_i + h_i M_{i+1} = 6 (Δ_i − Δ_{i−1}).
    let k = n - 2;
    let mut diag = vec![0.0; k];
    let mut upper = vec![0.0; k];
    let mut rhs = vec![Vec2::zeros(); k];
    for j in 0..k {
        let i = j + 1;
        let h0 = u[i] - u[i - 1];
        let h1 = u[i + 1] - u[i];
        diag[j] = 2.0 * (h0 + h1);
        upper[j] = h1;
        rhs[j] = 6.0 * ((p[i + 1] - p[i]) / h1 - (p[i] - p[i - 1]) / h0);
    }
    for j in 1..k {
        let lower = u[j + 1] - u[j];
        let w = lower / diag[j - 1];
        diag[j] -= w * upper[j - 1];
        let prev = rhs[j - 1];
        rhs[j] -= w * prev;
    }
    m[k] = rhs[k - 1] / diag[k - 1];
    for j in (0..k - 1).rev() {
        m[j + 1] = (rhs[j] - upper[j] * m[j + 2]) / diag[j];
    }
    m
}

/// Second derivatives of the spline with S'(u_0) = `d` and a natural end (M_{n−1} = 0): the
/// first row is 2h_0 M_0 + h_0 M_1 = 6 (Δ_0 − d), the others as for the natural spline;
/// Thomas algorithm over M_0 … M_{n−2}.
fn clamped_start_second_derivatives(u: &[f64], p: &[Vec2], d: Vec2) -> Vec<Vec2> {
    let n = p.len();
    let k = n - 1;
    let slope = |i: usize| (p[i + 1] - p[i]) / (u[i + 1] - u[i]);
    let mut diag = vec![0.0; k];
    let mut upper = vec![0.0; k];
    let mut lower = vec![0.0; k];
    let mut rhs = vec![Vec2::zeros(); k];
    let h0 = u[1] - u[0];
    diag[0] = 2.0 * h0;
    upper[0] = h0;
    rhs[0] = 6.0 * (slope(0) - d);
    for (i, ((dg, up), (lo, r))) in
        diag.iter_mut().zip(upper.iter_mut()).zip(lower.iter_mut().zip(rhs.iter_mut())).enumerate().skip(1)
    {
        let (hp, hn) = (u[i] - u[i - 1], u[i + 1] - u[i]);
        *lo = hp;
        *dg = 2.0 * (hp + hn);
        // M_{n−1} = 0: the last row has no upper term.
        *up = if i + 1 < k { hn } else { 0.0 };
        *r = 6.0 * (slope(i) - slope(i - 1));
    }
    for j in 1..k {
        let w = lower[j] / diag[j - 1];
        diag[j] -= w * upper[j - 1];
        let prev = rhs[j - 1];
        rhs[j] -= w * prev;
    }
    let mut m = vec![Vec2::zeros(); n];
    m[k - 1] = rhs[k - 1] / diag[k - 1];
    for j in (0..k - 1).rev() {
        m[j] = (rhs[j] - upper[j] * m[j + 1]) / diag[j];
    }
    m
}

/// Six-point Gauss–Legendre nodes and weights on [−1, 1].
#[allow(clippy::excessive_precision)]
const GL6: [(f64, f64); 6] = [
    (-0.932_469_514_203_152_1, 0.171_324_492_379_170_3),
    (-0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691_0),
    (0.238_619_186_083_196_9, 0.467_913_934_572_691_0),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152_1, 0.171_324_492_379_170_3),
];

/// A C² curve parameterised by arc length σ ∈ [0, L].
#[derive(Clone, Debug, PartialEq)]
pub struct ReferencePath {
    spline: CubicSpline,
    /// Dense table: spline parameter and arc length at each node (node 0 = (0, 0)).
    table_u: Vec<f64>,
    table_s: Vec<f64>,
    /// du/dσ = 1/‖dΓ/du‖ at the table nodes (Hermite slopes of u(σ)).
    table_du: Vec<f64>,
    /// Positions at the table nodes (for nearest-point search).
    table_p: Vec<Vec2>,
}

/// Geometry of the path at one arc length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// Γ(σ)
    pub position: Vec2,
    /// Γ'(σ), unit length.
    pub tangent: Vec2,
    /// Γ''(σ) (curvature vector, normal to the tangent).
    pub curvature: Vec2,
}

impl ReferencePath {
    /// Table spacing in arc length (metres); the table also has ≥ 16 nodes per segment.
    const TABLE_SPACING_M: f64 = 0.02;

    /// Fits the path through `points` (see [`CubicSpline::through`]).
    pub fn through(points: &[Vec2]) -> Result<Self, SplineError> {
        Ok(Self::from_spline(CubicSpline::through(points)?))
    }

    /// Fits the path through `points` leaving the first one along `start_tangent` (unit; see
    /// [`CubicSpline::through_with_start_tangent`]).
    pub fn through_with_start_tangent(points: &[Vec2], start_tangent: Vec2) -> Result<Self, SplineError> {
        Ok(Self::from_spline(CubicSpline::through_with_start_tangent(points, start_tangent)?))
    }

    /// Re-parameterises a spline by arc length.
    pub fn from_spline(spline: CubicSpline) -> Self {
        let mut table_u = vec![0.0];
        let mut table_s = vec![0.0];
        let mut table_p = vec![spline.p[0]];
        let mut table_du = vec![1.0 / spline.eval_in(0, 0.0)[1].norm()];
        let mut s = 0.0;
        for i in 0..spline.u.len() - 1 {
            let (u0, u1) = (spline.u[i], spline.u[i + 1]);
            let sub = (((u1 - u0) / Self::TABLE_SPACING_M).ceil() as usize).max(16);
            for j in 0..sub {
                let a = u0 + (u1 - u0) * j as f64 / sub as f64;
                let b = u0 + (u1 - u0) * (j + 1) as f64 / sub as f64;
                s += speed_integral(&spline, i, a, b);
                table_u.push(b);
                table_s.push(s);
                let [pos, d1, _, _] = spline.eval_in(i, b);
                table_p.push(pos);
                table_du.push(1.0 / d1.norm());
            }
        }
        Self { spline, table_u, table_s, table_du, table_p }
    }

    /// Total arc length L.
    pub fn length(&self) -> f64 {
        *self.table_s.last().expect("non-empty table")
    }

    /// The underlying spline (knots are the shortcut waypoints).
    pub fn spline(&self) -> &CubicSpline {
        &self.spline
    }

    /// First point Γ(0).
    pub fn start(&self) -> Vec2 {
        self.spline.p[0]
    }

    /// Last point Γ(L).
    pub fn end(&self) -> Vec2 {
        *self.spline.p.last().expect("at least two knots")
    }

    /// Spline parameter u at arc length σ (clamped to [0, L]).
    ///
    /// Cubic Hermite interpolation of u(σ) between the table nodes, whose values and slopes
    /// du/dσ = 1/‖dΓ/du‖ are exact; with nodes at most 2 cm apart the error is O(h⁴) — below
    /// 1e-9 m along the curve for the paths a planner produces (tested against Newton on the
    /// exact arc-length integral). One lookup, no quadrature: this runs every simulation step.
    pub fn u_at(&self, sigma: f64) -> f64 {
        let sigma = sigma.clamp(0.0, self.length());
        let j = match self.table_s.binary_search_by(|x| x.total_cmp(&sigma)) {
            Ok(j) => return self.table_u[j],
            Err(j) => j.saturating_sub(1).min(self.table_s.len() - 2),
        };
        let (s0, s1) = (self.table_s[j], self.table_s[j + 1]);
        let (u0, u1) = (self.table_u[j], self.table_u[j + 1]);
        let h = s1 - s0;
        if h <= 0.0 {
            return u0;
        }
        let t = (sigma - s0) / h;
        let (t2, t3) = (t * t, t * t * t);
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        (h00 * u0 + h10 * h * self.table_du[j] + h01 * u1 + h11 * h * self.table_du[j + 1]).clamp(u0, u1)
    }

    /// u(σ) by Newton's method on the exact arc-length integral (the reference that
    /// [`ReferencePath::u_at`] is tested against).
    pub fn u_at_exact(&self, sigma: f64) -> f64 {
        let sigma = sigma.clamp(0.0, self.length());
        let j = match self.table_s.binary_search_by(|x| x.total_cmp(&sigma)) {
            Ok(j) => return self.table_u[j],
            Err(j) => j.saturating_sub(1).min(self.table_s.len() - 2),
        };
        let (u0, s0) = (self.table_u[j], self.table_s[j]);
        let u1 = self.table_u[j + 1];
        let seg = self.spline.segment(0.5 * (u0 + u1));
        let mut u = self.u_at(sigma);
        for _ in 0..6 {
            let f = s0 + speed_integral(&self.spline, seg, u0, u) - sigma;
            let speed = self.spline.eval_in(seg, u)[1].norm();
            u = (u - f / speed).clamp(u0, u1);
        }
        u
    }

    /// Γ(σ), Γ'(σ) and Γ''(σ).
    pub fn at(&self, sigma: f64) -> PathPoint {
        let u = self.u_at(sigma);
        let seg = self.spline.segment(u);
        let [pos, d1, d2, _] = self.spline.eval_in(seg, u);
        let speed = d1.norm();
        let tangent = d1 / speed;
        let curvature = (d2 - d2.dot(&tangent) * tangent) / (speed * speed);
        PathPoint { position: pos, tangent, curvature }
    }

    /// Γ(σ).
    pub fn position(&self, sigma: f64) -> Vec2 {
        self.at(sigma).position
    }

    /// Points at arc-length spacing at most `max_spacing_m`, both ends included: `(σ, Γ(σ))`.
    pub fn sample(&self, max_spacing_m: f64) -> Vec<(f64, Vec2)> {
        let l = self.length();
        let n = ((l / max_spacing_m).ceil() as usize).max(1);
        (0..=n).map(|i| l * i as f64 / n as f64).map(|s| (s, self.position(s))).collect()
    }

    /// The nearest point of the path (as a set) to `q`: `(σ*, ‖q − Γ(σ*)‖)`.
    /// This is E_Γ when `q` is the head centre (MATH.md §6).
    pub fn nearest(&self, q: Vec2) -> (f64, f64) {
        // Coarse: the closest table chord.
        let mut best = (0.0, f64::INFINITY);
        for j in 0..self.table_p.len() - 1 {
            let (a, b) = (self.table_p[j], self.table_p[j + 1]);
            let ab = b - a;
            let t = ((q - a).dot(&ab) / ab.norm_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
            let d = (a + t * ab - q).norm();
            if d < best.1 {
                best = (self.table_s[j] + t * (self.table_s[j + 1] - self.table_s[j]), d);
            }
        }
        // Fine: Newton on g(σ) = (Γ(σ) − q)·Γ'(σ).
        let mut sigma = best.0;
        for _ in 0..6 {
            let pp = self.at(sigma);
            let r = pp.position - q;
            let g = r.dot(&pp.tangent);
            let dg = 1.0 + r.dot(&pp.curvature);
            if dg <= 1e-9 {
                break;
            }
            let next = (sigma - g / dg).clamp(0.0, self.length());
            if (next - sigma).abs() < 1e-13 {
                sigma = next;
                break;
            }
            sigma = next;
        }
        let d = (self.position(sigma) - q).norm();
        if d <= best.1 { (sigma, d) } else { best }
    }
}

fn speed_integral(spline: &CubicSpline, seg: usize, a: f64, b: f64) -> f64 {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    GL6.iter().map(|(x, w)| w * spline.eval_in(seg, mid + half * x)[1].norm()).sum::<f64>() * half
}

/// A symmetric trapezoidal speed profile σ = s(t) over a path of length L (MATH.md §2.3):
/// acceleration V/t_r, cruise at V, deceleration over the last V·t_r/2 metres. When
/// L < V·t_r the cruise speed drops to √(L·V/t_r) and the profile is a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrapezoidalTimeLaw {
    length_m: f64,
    cruise_mps: f64,
    accel_mps2: f64,
    ramp_s: f64,
    duration_s: f64,
    /// A profile that starts moving ([`TrapezoidalTimeLaw::with_start_speed`]).
    start: Option<StartRamp>,
}

/// The first phase of a profile that starts at speed v₀ > 0: ṡ goes from v₀ to the cruise
/// speed at `accel_mps2` (negative when it slows down) over `ramp_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct StartRamp {
    speed_mps: f64,
    accel_mps2: f64,
    ramp_s: f64,
}

/// s(t), ṡ(t), s̈(t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeLawSample {
    /// Arc length s(t), metres.
    pub s_m: f64,
    /// ṡ, m/s.
    pub speed_mps: f64,
    /// s̈, m/s².
    pub accel_mps2: f64,
}

impl TrapezoidalTimeLaw {
    /// A profile for a path of `length_m` with cruise speed `speed_mps` and ramp time
    /// `ramp_time_s` (a ramp time of 0 means instant start and stop).
    pub fn new(length_m: f64, speed_mps: f64, ramp_time_s: f64) -> Self {
        assert!(length_m >= 0.0 && speed_mps > 0.0 && ramp_time_s >= 0.0, "validated by the planner config");
        if ramp_time_s == 0.0 {
            return Self {
                length_m,
                cruise_mps: speed_mps,
                accel_mps2: f64::INFINITY,
                ramp_s: 0.0,
                duration_s: length_m / speed_mps,
                start: None,
            };
        }
        let accel = speed_mps / ramp_time_s;
        let (cruise, ramp) = if length_m < speed_mps * ramp_time_s {
            let v = (length_m * speed_mps / ramp_time_s).sqrt();
            (v, v / accel)
        } else {
            (speed_mps, ramp_time_s)
        };
        let duration = if cruise > 0.0 { ramp + length_m / cruise } else { 0.0 };
        Self { length_m, cruise_mps: cruise, accel_mps2: accel, ramp_s: ramp, duration_s: duration, start: None }
    }

    /// A profile that starts at speed `start_mps` ≥ 0 instead of at rest (a replanned
    /// reference taking over from the one being followed, MATH.md §10.6): ṡ ramps from
    /// `start_mps` to the cruise speed at V/t_r, cruises, and stops as [`Self::new`]'s does.
    /// On a path too short for that the cruise speed is lowered; on one shorter than the
    /// stopping distance v₀ t_r/(2V)·v₀ it decelerates at once, harder, to stop at the end.
    /// `start_mps = 0` (or a ramp time of 0) is [`Self::new`].
    pub fn with_start_speed(length_m: f64, start_mps: f64, speed_mps: f64, ramp_time_s: f64) -> Self {
        assert!(start_mps.is_finite() && start_mps >= 0.0, "a start speed is finite and >= 0");
        let rest = Self::new(length_m, speed_mps, ramp_time_s);
        if start_mps == 0.0 || ramp_time_s == 0.0 || length_m == 0.0 {
            return rest;
        }
        let (l, v0, a) = (length_m, start_mps, speed_mps / ramp_time_s);
        let stop_m = v0 * v0 / (2.0 * a);
        if l <= stop_m {
            // Slow down from v₀ to 0 over L exactly.
            let decel = v0 * v0 / (2.0 * l);
            let t = v0 / decel;
            let start = StartRamp { speed_mps: v0, accel_mps2: -decel, ramp_s: t };
            return Self {
                length_m: l,
                cruise_mps: 0.0,
                accel_mps2: decel,
                ramp_s: 0.0,
                duration_s: t,
                start: Some(start),
            };
        }
        let full_m = (speed_mps * speed_mps - v0 * v0).abs() / (2.0 * a) + speed_mps * speed_mps / (2.0 * a);
        let cruise = if full_m <= l || v0 > speed_mps { speed_mps } else { ((2.0 * a * l + v0 * v0) / 2.0).sqrt() };
        let up_accel = if cruise >= v0 { a } else { -a };
        let up_s = (cruise - v0).abs() / a;
        let down_s = cruise / a;
        let up_m = 0.5 * (v0 + cruise) * up_s;
        let down_m = 0.5 * cruise * down_s;
        let cruise_s = ((l - up_m - down_m) / cruise).max(0.0);
        let start = StartRamp { speed_mps: v0, accel_mps2: up_accel, ramp_s: up_s };
        Self {
            length_m: l,
            cruise_mps: cruise,
            accel_mps2: a,
            ramp_s: down_s,
            duration_s: up_s + cruise_s + down_s,
            start: Some(start),
        }
    }

    /// Time at which s reaches L.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The (possibly lowered) cruise speed.
    pub fn cruise_mps(&self) -> f64 {
        self.cruise_mps
    }

    /// s, ṡ, s̈ at time `t_s` (s = 0 before 0, s = L after the end).
    pub fn sample(&self, t_s: f64) -> TimeLawSample {
        if let Some(start) = self.start {
            return self.sample_from_speed(start, t_s);
        }
        let (l, v, a, tr, tt) = (self.length_m, self.cruise_mps, self.accel_mps2, self.ramp_s, self.duration_s);
        if t_s <= 0.0 || l == 0.0 {
            return TimeLawSample { s_m: 0.0, speed_mps: 0.0, accel_mps2: 0.0 };
        }
        if t_s >= tt {
            return TimeLawSample { s_m: l, speed_mps: 0.0, accel_mps2: 0.0 };
        }
        if tr == 0.0 {
            return TimeLawSample { s_m: v * t_s, speed_mps: v, accel_mps2: 0.0 };
        }
        if t_s < tr {
            TimeLawSample { s_m: 0.5 * a * t_s * t_s, speed_mps: a * t_s, accel_mps2: a }
        } else if t_s <= tt - tr {
            TimeLawSample { s_m: 0.5 * v * tr + v * (t_s - tr), speed_mps: v, accel_mps2: 0.0 }
        } else {
            let rem = tt - t_s;
            TimeLawSample { s_m: l - 0.5 * a * rem * rem, speed_mps: a * rem, accel_mps2: -a }
        }
    }

    /// [`Self::sample`] of a profile that starts at speed v₀ (at t ≤ 0: s = 0, ṡ = v₀).
    fn sample_from_speed(&self, start: StartRamp, t_s: f64) -> TimeLawSample {
        let (l, v, a, down_s, tt) = (self.length_m, self.cruise_mps, self.accel_mps2, self.ramp_s, self.duration_s);
        let (v0, a0, up_s) = (start.speed_mps, start.accel_mps2, start.ramp_s);
        if t_s >= tt {
            return TimeLawSample { s_m: l, speed_mps: 0.0, accel_mps2: 0.0 };
        }
        let t = t_s.max(0.0);
        if t < up_s {
            return TimeLawSample { s_m: v0 * t + 0.5 * a0 * t * t, speed_mps: v0 + a0 * t, accel_mps2: a0 };
        }
        let rem = tt - t;
        if rem < down_s {
            return TimeLawSample { s_m: l - 0.5 * a * rem * rem, speed_mps: a * rem, accel_mps2: -a };
        }
        let up_m = v0 * up_s + 0.5 * a0 * up_s * up_s;
        TimeLawSample { s_m: up_m + v * (t - up_s), speed_mps: v, accel_mps2: 0.0 }
    }
}

/// The reference as the leader layer consumes it at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSample {
    /// Time, seconds.
    pub t_s: f64,
    /// Arc length s(t).
    pub s_m: f64,
    /// Γ(t), world frame.
    pub position: Vec2,
    /// Γ̇(t) = ṡ Γ'(s).
    pub velocity: Vec2,
    /// Γ̈(t) = s̈ Γ'(s) + ṡ² Γ''(s).
    pub acceleration: Vec2,
    /// τ(t) = Γ'(s(t)), unit.
    pub tangent: Vec2,
}

/// How the reference's path parameter advances (`leaders.reference`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReferenceMode {
    /// Γ(ϑ(t)) on a clock that slows down while the body lags (MATH.md §2.3a): the default.
    #[default]
    Governed,
    /// The paper's Γ(t): the time law runs on regardless of the body.
    Timed,
}

/// The clock of a governed reference (MATH.md §2.3a): Γ_gov(t) = Γ(ϑ(t)) with
/// `ϑ̇ = g(e)`, `g(e) = clamp(2 − e/e₀, 0, 1)`, e = ‖Γ(ϑ) − c_x‖ the reference lag and
/// e₀ = `lag_m`. So the reference runs at its planned pace while the lag is below e₀, slows
/// down linearly beyond, and waits (g = 0) from 2e₀ on until the body catches up. Γ̇_gov =
/// g·Γ̇(ϑ) and Γ̈_gov = g²·Γ̈(ϑ) (ġ is not fed forward).
///
/// ϑ is kept as t − D with the delay D growing by (1 − g)·dt, so while g = 1 the samples are
/// bit for bit those of the timed reference at t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GovernedClock {
    mode: ReferenceMode,
    lag_m: f64,
    delay_s: f64,
    rate: f64,
}

impl GovernedClock {
    /// A clock at ϑ = 0 with rate 1; `lag_m` = e₀ > 0 (unused when `mode` is `Timed`).
    pub fn new(mode: ReferenceMode, lag_m: f64) -> Self {
        Self { mode, lag_m, delay_s: 0.0, rate: 1.0 }
    }

    /// The rate g(e) for a lag `lag_m` (1 in timed mode).
    pub fn rate_for(&self, lag_m: f64) -> f64 {
        match self.mode {
            ReferenceMode::Timed => 1.0,
            ReferenceMode::Governed => (2.0 - lag_m / self.lag_m).clamp(0.0, 1.0),
        }
    }

    /// ϑ at real time `t_s`.
    pub fn theta_s(&self, t_s: f64) -> f64 {
        if self.delay_s == 0.0 { t_s } else { (t_s - self.delay_s).max(0.0) }
    }

    /// The current rate g.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// How far the reference runs behind its plan, seconds (D).
    pub fn delay_s(&self) -> f64 {
        self.delay_s
    }

    /// Restarts ϑ at 0 at real time `t_s` (rate kept): the clock of a reference spliced in
    /// at `t_s`, whose own time starts there.
    pub fn restart_at(&mut self, t_s: f64) {
        self.delay_s = t_s;
    }

    /// Γ_gov, Γ̇_gov, Γ̈_gov and τ at real time `t_s` (`t_s` in the sample is the real time).
    pub fn sample(&self, trajectory: &ReferenceTrajectory, t_s: f64) -> ReferenceSample {
        let mut r = trajectory.sample(self.theta_s(t_s));
        r.t_s = t_s;
        if self.rate != 1.0 {
            r.velocity *= self.rate;
            r.acceleration *= self.rate * self.rate;
        }
        r
    }

    /// After a step of `dt_s`: sets the rate from the lag now and lets ϑ advance by g·dt.
    pub fn advance(&mut self, dt_s: f64, lag_m: f64) {
        self.rate = self.rate_for(lag_m);
        if self.rate < 1.0 {
            self.delay_s += (1.0 - self.rate) * dt_s;
        }
    }
}

/// Γ(t): a path with its time law.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceTrajectory {
    path: ReferencePath,
    law: TrapezoidalTimeLaw,
}

impl ReferenceTrajectory {
    /// Γ(t) over `path` with cruise speed `speed_mps` and ramp time `ramp_time_s`.
    pub fn new(path: ReferencePath, speed_mps: f64, ramp_time_s: f64) -> Self {
        let law = TrapezoidalTimeLaw::new(path.length(), speed_mps, ramp_time_s);
        Self { path, law }
    }

    /// Γ(t) over `path` starting at speed `start_mps` (see
    /// [`TrapezoidalTimeLaw::with_start_speed`]).
    pub fn with_start_speed(path: ReferencePath, start_mps: f64, speed_mps: f64, ramp_time_s: f64) -> Self {
        let law = TrapezoidalTimeLaw::with_start_speed(path.length(), start_mps, speed_mps, ramp_time_s);
        Self { path, law }
    }

    /// The geometric path.
    pub fn path(&self) -> &ReferencePath {
        &self.path
    }

    /// The time law.
    pub fn law(&self) -> &TrapezoidalTimeLaw {
        &self.law
    }

    /// Time at which the reference reaches the end of the path.
    pub fn duration_s(&self) -> f64 {
        self.law.duration_s()
    }

    /// Γ, Γ̇, Γ̈ and τ at `t_s`.
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        let law = self.law.sample(t_s);
        let pp = self.path.at(law.s_m);
        ReferenceSample {
            t_s,
            s_m: law.s_m,
            position: pp.position,
            velocity: law.speed_mps * pp.tangent,
            acceleration: law.accel_mps2 * pp.tangent + law.speed_mps * law.speed_mps * pp.curvature,
            tangent: pp.tangent,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    use crate::test_util::v;

    fn wiggly() -> Vec<Vec2> {
        vec![v(0.0, 0.0), v(3.0, 1.0), v(6.0, -1.0), v(9.0, 0.5), v(12.0, 0.0), v(14.0, 2.0)]
    }

    #[test]
    fn spline_passes_through_knots_and_is_c2() {
        let s = CubicSpline::through(&wiggly()).unwrap();
        for (u, p) in s.knot_parameters().iter().zip(s.knots()) {
            assert_relative_eq!(s.eval(*u)[0], *p, epsilon = 1e-12);
        }
        // C²: value, first and second derivatives agree from both sides of each interior knot.
        for i in 1..s.knots().len() - 1 {
            let u = s.knot_parameters()[i];
            let left = s.eval_in(i - 1, u);
            let right = s.eval_in(i, u);
            for d in 0..3 {
                assert_relative_eq!(left[d], right[d], epsilon = 1e-9);
            }
        }
        // Natural ends.
        assert_relative_eq!(s.eval(0.0)[2], Vec2::zeros(), epsilon = 1e-12);
        assert_relative_eq!(s.eval(s.u_max())[2], Vec2::zeros(), epsilon = 1e-12);
    }

    #[test]
    fn arc_length_parameterisation_has_unit_speed() {
        let p = ReferencePath::through(&wiggly()).unwrap();
        let l = p.length();
        let h = 1e-5;
        for i in 1..200 {
            let s = l * i as f64 / 200.0;
            let fd = (p.position(s + h) - p.position(s - h)) / (2.0 * h);
            assert_relative_eq!(fd.norm(), 1.0, epsilon = 1e-6);
            assert_relative_eq!(fd, p.at(s).tangent, epsilon = 1e-6);
            let fd2 = (p.at(s + h).tangent - p.at(s - h).tangent) / (2.0 * h);
            assert_relative_eq!(fd2, p.at(s).curvature, epsilon = 1e-4);
        }
    }

    #[test]
    fn hermite_arc_length_inverse_matches_newton() {
        let p = ReferencePath::through(&wiggly()).unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..=5000 {
            let s = p.length() * i as f64 / 5000.0;
            let (a, b) = (p.u_at(s), p.u_at_exact(s));
            let pos_err = (p.spline().eval(a)[0] - p.spline().eval(b)[0]).norm();
            worst = worst.max(pos_err);
        }
        assert!(worst < 1e-9, "Hermite u(σ) off by {worst:e} m along the curve");
    }

    #[test]
    fn straight_line_length_is_exact() {
        let p = ReferencePath::through(&[v(0.0, 0.0), v(3.0, 4.0)]).unwrap();
        assert_relative_eq!(p.length(), 5.0, epsilon = 1e-12);
        assert_relative_eq!(p.position(2.5), v(1.5, 2.0), epsilon = 1e-12);
    }

    #[test]
    fn trapezoid_profile_shape() {
        let law = TrapezoidalTimeLaw::new(20.0, 1.0, 2.0);
        assert_relative_eq!(law.duration_s(), 22.0, epsilon = 1e-12);
        assert_relative_eq!(law.sample(1.0).s_m, 0.25, epsilon = 1e-12);
        assert_relative_eq!(law.sample(11.0).speed_mps, 1.0, epsilon = 1e-12);
        assert_relative_eq!(law.sample(21.0).s_m, 19.75, epsilon = 1e-12);
        assert_eq!(law.sample(30.0).s_m, 20.0);
        // Triangle when the path is shorter than V·t_r.
        let tri = TrapezoidalTimeLaw::new(1.0, 1.0, 2.0);
        assert_relative_eq!(tri.cruise_mps(), 0.5_f64.sqrt(), epsilon = 1e-12);
        assert_relative_eq!(tri.sample(tri.duration_s() - 1e-12).s_m, 1.0, epsilon = 1e-9);
        // Continuity of s and ṡ everywhere.
        let mut prev = law.sample(0.0);
        for i in 1..=25_000 {
            let cur = law.sample(i as f64 * 1e-3);
            assert!((cur.s_m - prev.s_m).abs() <= 1.0001e-3);
            assert!((cur.speed_mps - prev.speed_mps).abs() <= 0.5001e-3);
            prev = cur;
        }
    }

    #[test]
    fn gamma_dot_and_ddot_match_finite_differences() {
        let traj = ReferenceTrajectory::new(ReferencePath::through(&wiggly()).unwrap(), 1.0, 2.0);
        let h = 1e-5;
        for &t in &[0.5, 1.7, 5.0, 9.3, traj.duration_s() - 1.0] {
            let r = traj.sample(t);
            let fd = (traj.sample(t + h).position - traj.sample(t - h).position) / (2.0 * h);
            assert_relative_eq!(fd, r.velocity, epsilon = 1e-7);
            let fd2 = (traj.sample(t + h).velocity - traj.sample(t - h).velocity) / (2.0 * h);
            assert_relative_eq!(fd2, r.acceleration, epsilon = 1e-4);
        }
    }

    #[test]
    fn nearest_point_on_straight_and_curved_paths() {
        let p = ReferencePath::through(&[v(0.0, 0.0), v(10.0, 0.0)]).unwrap();
        let (s, d) = p.nearest(v(4.0, 3.0));
        assert_relative_eq!(s, 4.0, epsilon = 1e-9);
        assert_relative_eq!(d, 3.0, epsilon = 1e-9);
        let (s, d) = p.nearest(v(-3.0, 4.0));
        assert_eq!(s, 0.0);
        assert_relative_eq!(d, 5.0, epsilon = 1e-12);
        let c = ReferencePath::through(&wiggly()).unwrap();
        let q = v(7.3, 2.1);
        let brute = (0..=200_000)
            .map(|i| (c.position(c.length() * i as f64 / 200_000.0) - q).norm())
            .fold(f64::INFINITY, f64::min);
        assert!((c.nearest(q).1 - brute).abs() < 1e-6);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        assert_eq!(CubicSpline::through(&[v(1.0, 1.0), v(1.0, 1.0)]).unwrap_err(), SplineError::TooFewPoints(1));
        assert_eq!(CubicSpline::through(&[v(f64::NAN, 1.0), v(1.0, 1.0)]).unwrap_err(), SplineError::NonFinite(0));
    }

    proptest! {
        #[test]
        fn sampled_points_are_spaced_within_bound(ys in proptest::collection::vec(-3.0..3.0f64, 2..8)) {
            let pts: Vec<Vec2> = ys.iter().enumerate().map(|(i, y)| v(2.0 * i as f64, *y)).collect();
            let p = ReferencePath::through(&pts).unwrap();
            let samples = p.sample(0.05);
            prop_assert!((samples.first().unwrap().1 - pts[0]).norm() < 1e-12);
            for w in samples.windows(2) {
                prop_assert!((w[1].1 - w[0].1).norm() <= 0.05 + 1e-9);
            }
            prop_assert!((samples.last().unwrap().1 - *pts.last().unwrap()).norm() < 1e-9);
        }
    }

    proptest! {
        /// The clamped spline leaves its first knot along the given tangent, passes through
        /// every knot, and is C² at the interior knots with a natural end.
        #[test]
        fn a_spline_with_a_start_tangent_leaves_along_it(
            ys in proptest::collection::vec(-3.0..3.0f64, 2..8),
            angle in -3.0..3.0f64,
        ) {
            let pts: Vec<Vec2> = ys.iter().enumerate().map(|(i, y)| v(1.5 * i as f64, *y)).collect();
            let d = v(angle.cos(), angle.sin());
            let spline = CubicSpline::through_with_start_tangent(&pts, d).unwrap();
            prop_assert!((spline.eval(0.0)[1] - d).norm() < 1e-9, "{:?} vs {d:?}", spline.eval(0.0)[1]);
            let u = spline.knot_parameters().to_vec();
            for (i, p) in pts.iter().enumerate() {
                prop_assert!((spline.eval(u[i])[0] - p).norm() < 1e-9);
            }
            for i in 1..u.len() - 1 {
                let (left, right) = (spline.eval_in(i - 1, u[i]), spline.eval_in(i, u[i]));
                prop_assert!((left[1] - right[1]).norm() < 1e-7 && (left[2] - right[2]).norm() < 1e-6);
            }
            prop_assert!(spline.eval(spline.u_max())[2].norm() < 1e-9);
            let path = ReferencePath::through_with_start_tangent(&pts, d).unwrap();
            prop_assert!((path.at(0.0).tangent - d).norm() < 1e-6);
        }

        /// A profile started at speed v₀: s(0) = 0, ṡ(0) = v₀, s(T) = L with ṡ(T) = 0, ṡ ≥ 0
        /// and continuous, s̈ bounded by the ramps, and ṡ the derivative of s (central
        /// differences).
        #[test]
        fn a_profile_started_at_speed_is_continuous_and_reaches_the_end(
            length in 0.01..60.0f64,
            start_fraction in 0.0..1.3f64,
            speed in 0.1..3.0f64,
            ramp in 0.05..5.0f64,
        ) {
            let v0 = start_fraction * speed;
            let law = TrapezoidalTimeLaw::with_start_speed(length, v0, speed, ramp);
            let t_end = law.duration_s();
            prop_assert!(t_end.is_finite() && t_end > 0.0);
            let first = law.sample(0.0);
            prop_assert!(first.s_m == 0.0 && (first.speed_mps - v0).abs() < 1e-12);
            let last = law.sample(t_end);
            prop_assert!((last.s_m - length).abs() < 1e-12 && last.speed_mps == 0.0);
            let n = 2000;
            let h = t_end / n as f64;
            let bound = (speed / ramp).max(v0 * v0 / (2.0 * length)) * (1.0 + 1e-9);
            let mut prev = law.sample(0.0);
            for k in 1..n {
                let t = k as f64 * h;
                let now = law.sample(t);
                prop_assert!(now.speed_mps >= -1e-12 && now.s_m >= prev.s_m - 1e-12);
                prop_assert!((now.speed_mps - prev.speed_mps).abs() <= bound * h + 1e-9, "ṡ jumps at t = {t}");
                prop_assert!(now.accel_mps2.abs() <= bound);
                let (a, b) = (law.sample(t - 0.25 * h), law.sample(t + 0.25 * h));
                let fd = (b.s_m - a.s_m) / (0.5 * h);
                prop_assert!((fd - now.speed_mps).abs() <= bound * h + 1e-6, "ṡ {} vs {fd} at t = {t}", now.speed_mps);
                prev = now;
            }
            prop_assert!((law.sample(t_end * (1.0 - 1e-12)).s_m - length).abs() < 1e-6);
        }
    }

    #[test]
    fn a_profile_started_at_rest_is_the_rest_profile() {
        assert_eq!(TrapezoidalTimeLaw::with_start_speed(10.0, 0.0, 1.0, 2.0), TrapezoidalTimeLaw::new(10.0, 1.0, 2.0));
    }

    #[test]
    fn a_restarted_clock_samples_the_new_reference_from_its_start() {
        let path = ReferencePath::through(&[v(0.0, 0.0), v(5.0, 0.0)]).unwrap();
        let trajectory = ReferenceTrajectory::with_start_speed(path, 0.8, 1.0, 2.0);
        let mut clock = GovernedClock::new(ReferenceMode::Governed, 1.5);
        clock.restart_at(3.0);
        let r = clock.sample(&trajectory, 3.0);
        assert_eq!(r.s_m, 0.0);
        assert!((r.velocity - v(0.8, 0.0)).norm() < 1e-12);
        assert!(clock.sample(&trajectory, 4.0).s_m > 0.8);
    }
}
