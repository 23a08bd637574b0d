//! The desired path p(s) and velocity v(s) of a flight, parameterised by arclength s (m).
//!
//! Geometry is a chain of cubic segments p_k(u) = c0 + c1·u + c2·u² + c3·u³, u ∈ [0, 1]; the
//! global curve parameter is U = k + u. [`Path::natural_spline`] builds them as a natural cubic
//! spline (C², zero curvature at both ends) through control points with chord-length knots.
//! Arclength: a dense table of s(U) (64 samples per segment, 5-point Gauss–Legendre per
//! sample interval), inverted by table lookup plus Newton steps on the exact s(U), so that
//! position(s) is accurate to about 1e-12 of the path length. The desired speed is given per
//! control point and interpolated linearly in s; v(s) = speed(s)·tangent(s).
//!
//! Frame: world coordinates, m and m/s.

use nalgebra::Vector3;

/// Samples of the arclength table per cubic segment.
const SAMPLES_PER_SEGMENT: usize = 64;

/// 5-point Gauss–Legendre nodes and weights on [−1, 1].
const GL_X: [f64; 5] = [
    0.0,
    -0.538_469_310_105_683,
    0.538_469_310_105_683,
    -0.906_179_845_938_664,
    0.906_179_845_938_664,
];
const GL_W: [f64; 5] = [
    0.568_888_888_888_889,
    0.478_628_670_499_366,
    0.478_628_670_499_366,
    0.236_926_885_056_189,
    0.236_926_885_056_189,
];

/// A path that cannot be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PathError {
    #[error("a path needs at least 2 control points, got {0}")]
    TooFewPoints(usize),
    #[error("path: {points} control points but {speeds} speeds")]
    SpeedCount { points: usize, speeds: usize },
    #[error("path control points {0} and {1} coincide")]
    Coincident(usize, usize),
    #[error("path control point {0} or its speed is not finite, or the speed is negative")]
    NotFinite(usize),
}

/// One cubic segment p(u) = c[0] + c[1]u + c[2]u² + c[3]u³, u ∈ [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cubic {
    pub c: [Vector3<f64>; 4],
}

impl Cubic {
    /// Cubic Hermite segment from p0 to p1 with end derivatives (d/du) m0, m1.
    pub fn hermite(p0: Vector3<f64>, m0: Vector3<f64>, p1: Vector3<f64>, m1: Vector3<f64>) -> Self {
        Self {
            c: [
                p0,
                m0,
                (p1 - p0) * 3.0 - m0 * 2.0 - m1,
                (p0 - p1) * 2.0 + m0 + m1,
            ],
        }
    }

    #[inline]
    pub fn pos(&self, u: f64) -> Vector3<f64> {
        let c = &self.c;
        c[0] + (c[1] + (c[2] + c[3] * u) * u) * u
    }

    /// dp/du.
    #[inline]
    pub fn d1(&self, u: f64) -> Vector3<f64> {
        let c = &self.c;
        c[1] + (c[2] * 2.0 + c[3] * (3.0 * u)) * u
    }

    /// d²p/du².
    #[inline]
    pub fn d2(&self, u: f64) -> Vector3<f64> {
        self.c[2] * 2.0 + self.c[3] * (6.0 * u)
    }

    /// The part u ∈ [a, 1] reparameterised to [0, 1]: q(w) = p(a + (1 − a)w).
    pub fn tail_from(&self, a: f64) -> Self {
        let l = 1.0 - a;
        let c = &self.c;
        // p(a + l w) expanded in w
        Self {
            c: [
                self.pos(a),
                self.d1(a) * l,
                (c[2] + c[3] * (3.0 * a)) * (l * l),
                c[3] * (l * l * l),
            ],
        }
    }

    /// Arclength between u = a and u = b (5-point Gauss–Legendre).
    fn arclength(&self, a: f64, b: f64) -> f64 {
        let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
        let mut s = 0.0;
        for k in 0..5 {
            s += GL_W[k] * self.d1(m + r * GL_X[k]).norm();
        }
        s * r
    }
}

/// One entry of the arclength table.
#[derive(Clone, Copy, Debug)]
struct Sample {
    /// Global curve parameter U = segment + u.
    u: f64,
    /// Arclength from the start of the path, m.
    s: f64,
    pos: Vector3<f64>,
}

/// A 3D path by arclength with a desired speed profile.
#[derive(Clone, Debug)]
pub struct Path {
    segments: Vec<Cubic>,
    table: Vec<Sample>,
    /// (s, speed) knots, s increasing; speed in m/s, linear between knots, constant outside.
    speed_knots: Vec<(f64, f64)>,
}

impl Path {
    /// Natural cubic spline through `points` (world, m) with chord-length knots; `speeds` (m/s,
    /// ≥ 0) are the desired speeds at the points, interpolated linearly in arclength.
    pub fn natural_spline(points: &[Vector3<f64>], speeds: &[f64]) -> Result<Self, PathError> {
        let n = points.len();
        if n < 2 {
            return Err(PathError::TooFewPoints(n));
        }
        if speeds.len() != n {
            return Err(PathError::SpeedCount {
                points: n,
                speeds: speeds.len(),
            });
        }
        for (i, (p, v)) in points.iter().zip(speeds).enumerate() {
            if !(p.iter().all(|x| x.is_finite()) && v.is_finite() && *v >= 0.0) {
                return Err(PathError::NotFinite(i));
            }
        }
        let h: Vec<f64> = points.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        if let Some(i) = h.iter().position(|&x| x <= 1e-12) {
            return Err(PathError::Coincident(i, i + 1));
        }
        // Second derivatives M_k (in chord parameter t) of the natural spline: M_0 = M_{n−1} = 0,
        // h_{k−1} M_{k−1} + 2(h_{k−1} + h_k) M_k + h_k M_{k+1} = 6(δ_k − δ_{k−1}) (Thomas algorithm).
        let mut m = vec![Vector3::zeros(); n];
        if n > 2 {
            let k_in = n - 2;
            let mut diag = vec![0.0; k_in];
            let mut rhs = vec![Vector3::zeros(); k_in];
            for i in 0..k_in {
                let k = i + 1;
                let d_prev = (points[k] - points[k - 1]) / h[k - 1];
                let d_next = (points[k + 1] - points[k]) / h[k];
                diag[i] = 2.0 * (h[k - 1] + h[k]);
                rhs[i] = (d_next - d_prev) * 6.0;
            }
            for i in 1..k_in {
                let w = h[i] / diag[i - 1]; // sub-diagonal h_{k−1} with k = i + 1
                diag[i] -= w * h[i];
                let r = rhs[i - 1] * w;
                rhs[i] -= r;
            }
            for i in (0..k_in).rev() {
                let next = if i + 1 < k_in {
                    m[i + 2] * h[i + 1]
                } else {
                    Vector3::zeros()
                };
                m[i + 1] = (rhs[i] - next) / diag[i];
            }
        }
        let segments = (0..n - 1)
            .map(|k| {
                let hk = h[k];
                let b = (points[k + 1] - points[k]) / hk - (m[k] * 2.0 + m[k + 1]) * (hk / 6.0);
                Cubic {
                    c: [
                        points[k],
                        b * hk,
                        m[k] * (0.5 * hk * hk),
                        (m[k + 1] - m[k]) * (hk * hk / 6.0),
                    ],
                }
            })
            .collect::<Vec<_>>();
        let mut path = Self::from_segments(segments, Vec::new());
        path.speed_knots = (0..n)
            .map(|k| (path.table[k * SAMPLES_PER_SEGMENT].s, speeds[k]))
            .collect();
        Ok(path)
    }

    /// A path from cubic segments (joined end to start) and (s, speed) knots with s increasing.
    pub fn from_segments(segments: Vec<Cubic>, speed_knots: Vec<(f64, f64)>) -> Self {
        assert!(!segments.is_empty(), "a path needs at least one segment");
        let mut table = Vec::with_capacity(segments.len() * SAMPLES_PER_SEGMENT + 1);
        let mut s = 0.0;
        for (k, seg) in segments.iter().enumerate() {
            for i in 0..SAMPLES_PER_SEGMENT {
                let u = i as f64 / SAMPLES_PER_SEGMENT as f64;
                if i > 0 {
                    s += seg.arclength((i - 1) as f64 / SAMPLES_PER_SEGMENT as f64, u);
                }
                table.push(Sample {
                    u: k as f64 + u,
                    s,
                    pos: seg.pos(u),
                });
            }
            s += seg.arclength(
                (SAMPLES_PER_SEGMENT - 1) as f64 / SAMPLES_PER_SEGMENT as f64,
                1.0,
            );
        }
        let last = segments.last().unwrap();
        table.push(Sample {
            u: segments.len() as f64,
            s,
            pos: last.pos(1.0),
        });
        Self {
            segments,
            table,
            speed_knots,
        }
    }

    /// The cubic segments.
    pub fn segments(&self) -> &[Cubic] {
        &self.segments
    }

    /// Replaces the desired-speed knots: (s, speed) pairs, s increasing, speed in m/s.
    pub fn set_speed_knots(&mut self, knots: Vec<(f64, f64)>) {
        self.speed_knots = knots;
    }

    /// The (s, speed) knots of the desired speed.
    pub fn speed_knots(&self) -> &[(f64, f64)] {
        &self.speed_knots
    }

    /// Total arclength, m.
    pub fn length(&self) -> f64 {
        self.table.last().unwrap().s
    }

    /// Segment index and local u of a global parameter U ∈ [0, n_segments].
    #[inline]
    fn split(&self, u: f64) -> (usize, f64) {
        let n = self.segments.len();
        let k = (u.floor().max(0.0) as usize).min(n - 1);
        (k, u - k as f64)
    }

    fn pos_u(&self, u: f64) -> Vector3<f64> {
        let (k, w) = self.split(u);
        self.segments[k].pos(w)
    }

    fn d1_u(&self, u: f64) -> Vector3<f64> {
        let (k, w) = self.split(u);
        self.segments[k].d1(w)
    }

    fn d2_u(&self, u: f64) -> Vector3<f64> {
        let (k, w) = self.split(u);
        self.segments[k].d2(w)
    }

    /// Index of the table sample at or before U.
    fn sample_at_u(&self, u: f64) -> usize {
        let i = (u * SAMPLES_PER_SEGMENT as f64).floor().max(0.0) as usize;
        i.min(self.table.len() - 2)
    }

    /// Arclength at the global parameter U.
    pub fn s_of_u(&self, u: f64) -> f64 {
        let i = self.sample_at_u(u);
        let a = &self.table[i];
        let (k, w0) = self.split(a.u);
        // the sample interval never crosses a segment boundary
        let w1 = (u - k as f64).min(1.0);
        a.s + self.segments[k].arclength(w0, w1)
    }

    /// Global parameter U at arclength s (clamped to [0, length]).
    pub fn u_of_s(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length());
        let i = self
            .table
            .partition_point(|x| x.s <= s)
            .clamp(1, self.table.len() - 1)
            - 1;
        let (a, b) = (&self.table[i], &self.table[i + 1]);
        let mut u = if b.s > a.s {
            a.u + (b.u - a.u) * (s - a.s) / (b.s - a.s)
        } else {
            a.u
        };
        let (k, w0) = self.split(a.u);
        for _ in 0..3 {
            let w = (u - k as f64).clamp(w0, w0 + 1.0 / SAMPLES_PER_SEGMENT as f64);
            let f = a.s + self.segments[k].arclength(w0, w) - s;
            let speed = self.segments[k].d1(w).norm();
            if speed <= 0.0 {
                break;
            }
            u = (k as f64 + w - f / speed).clamp(a.u, b.u);
        }
        u
    }

    /// Point p(s), m.
    pub fn position(&self, s: f64) -> Vector3<f64> {
        self.pos_u(self.u_of_s(s))
    }

    /// Unit tangent dp/ds.
    pub fn tangent(&self, s: f64) -> Vector3<f64> {
        self.d1_u(self.u_of_s(s)).normalize()
    }

    /// Curvature κ = 1/r (1/m) and unit principal normal n at s (n = 0 where κ < 1e-12).
    pub fn curvature(&self, s: f64) -> (f64, Vector3<f64>) {
        let u = self.u_of_s(s);
        let (d1, d2) = (self.d1_u(u), self.d2_u(u));
        let sp = d1.norm();
        let t = d1 / sp;
        let kappa = d1.cross(&d2).norm() / (sp * sp * sp);
        let perp = d2 - t * d2.dot(&t);
        let n = if kappa > 1e-12 {
            perp.normalize()
        } else {
            Vector3::zeros()
        };
        (kappa, n)
    }

    /// Desired speed at s, m/s (linear between knots, constant beyond the end knots).
    pub fn speed(&self, s: f64) -> f64 {
        let k = &self.speed_knots;
        if k.is_empty() {
            return 0.0;
        }
        let i = k.partition_point(|x| x.0 <= s);
        if i == 0 {
            return k[0].1;
        }
        if i == k.len() {
            return k[i - 1].1;
        }
        let ((s0, v0), (s1, v1)) = (k[i - 1], k[i]);
        if s1 > s0 {
            v0 + (v1 - v0) * (s - s0) / (s1 - s0)
        } else {
            v1
        }
    }

    /// Time to fly from s = `a` to `b` (a ≤ b) at the desired speed, T = ∫_a^b ds / speed(s), s:
    /// exact for the speed profile, linear between knots (each piece's length over the
    /// logarithmic mean of its end speeds); speeds are floored at 1 nm/s.
    pub fn travel_time(&self, a: f64, b: f64) -> f64 {
        let inner = self
            .speed_knots
            .iter()
            .map(|k| k.0)
            .filter(|&s| a < s && s < b);
        let ends: Vec<f64> = std::iter::once(a)
            .chain(inner)
            .chain(std::iter::once(b))
            .collect();
        ends.windows(2)
            .map(|w| {
                let (va, vb) = (self.speed(w[0]).max(1e-9), self.speed(w[1]).max(1e-9));
                let mean = if (vb - va).abs() <= 1e-9 * va.max(vb) {
                    0.5 * (va + vb)
                } else {
                    (vb - va) / (vb / va).ln()
                };
                (w[1] - w[0]) / mean
            })
            .sum()
    }

    /// Desired velocity v(s) = speed(s)·tangent(s), m/s.
    pub fn velocity(&self, s: f64) -> Vector3<f64> {
        self.tangent(s) * self.speed(s)
    }

    /// Arclength of the point of the path closest to `point`.
    ///
    /// Without a hint the whole path is searched. With a hint s_h, only the part within
    /// |s − s_h| ≤ 2·|point − p(s_h)| (plus two table samples) is searched: any point of the path
    /// closer to `point` than p(s_h) lies within 2·|point − p(s_h)| of p(s_h), so this finds the
    /// closest point among those not reached by the path folding back on itself. The search
    /// scans the arclength table, then solves (p(U) − x)·p′(U) = 0 by bisection around the best
    /// sample.
    pub fn closest_s(&self, point: &Vector3<f64>, hint: Option<f64>) -> f64 {
        let n = self.table.len();
        let (mut i0, mut i1) = (0, n - 1);
        if let Some(h) = hint {
            let h = h.clamp(0.0, self.length());
            let r = 2.0 * (point - self.position(h)).norm();
            i0 = self
                .table
                .partition_point(|x| x.s < h - r)
                .saturating_sub(2);
            i1 = (self.table.partition_point(|x| x.s <= h + r) + 1).min(n - 1);
        }
        let d2 = |u: f64| (self.pos_u(u) - point).norm_squared();
        let best = (i0..=i1)
            .min_by(|&a, &b| {
                let da = (self.table[a].pos - point).norm_squared();
                let db = (self.table[b].pos - point).norm_squared();
                da.total_cmp(&db)
            })
            .unwrap();
        let lo = self.table[best.saturating_sub(1).max(i0)].u;
        let hi = self.table[(best + 1).min(i1)].u;
        let g = |u: f64| (self.pos_u(u) - point).dot(&self.d1_u(u));
        let mut cands = [lo, self.table[best].u, hi];
        let (mut a, mut b) = (lo, hi);
        if g(a) < 0.0 && g(b) > 0.0 {
            for _ in 0..80 {
                let m = 0.5 * (a + b);
                if g(m) < 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
            cands[1] = 0.5 * (a + b);
        }
        let u = cands
            .into_iter()
            .min_by(|&a, &b| d2(a).total_cmp(&d2(b)))
            .unwrap();
        self.s_of_u(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wiggly() -> Path {
        let pts: Vec<Vector3<f64>> = (0..7)
            .map(|k| {
                let x = k as f64;
                Vector3::new(3.0 * x, (1.3 * x).sin() * 2.0, 0.5 * x * x)
            })
            .collect();
        Path::natural_spline(&pts, &[1.0; 7]).unwrap()
    }

    #[test]
    fn travel_time_over_a_linear_speed_profile() {
        // speed 10 → 14 m/s over s ∈ [0, 20], then 14: T(a, b) = ∫ ds / v(s) in closed form.
        let pts = [Vector3::zeros(), Vector3::new(40.0, 0.0, 0.0)];
        let mut path = Path::natural_spline(&pts, &[10.0, 10.0]).unwrap();
        path.set_speed_knots(vec![(0.0, 10.0), (20.0, 14.0)]);
        let exact = 20.0 * (14.0f64 / 10.0).ln() / 4.0 + 10.0 / 14.0;
        assert!((path.travel_time(0.0, 30.0) - exact).abs() < 1e-12 * exact);
        // s ∈ [5, 15]: v from 11 to 13
        let part = 10.0 * (13.0f64 / 11.0).ln() / 2.0;
        assert!((path.travel_time(5.0, 15.0) - part).abs() < 1e-12 * part);
        assert!((path.travel_time(25.0, 32.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn arclength_against_a_fine_polyline() {
        let path = wiggly();
        let mut len = 0.0;
        for seg in path.segments() {
            let n = 20_000;
            for i in 0..n {
                len += (seg.pos((i + 1) as f64 / n as f64) - seg.pos(i as f64 / n as f64)).norm();
            }
        }
        assert!(
            (path.length() - len).abs() < 1e-7 * len,
            "{} vs {len}",
            path.length()
        );
    }

    #[test]
    fn arclength_inverse_and_unit_speed() {
        let path = wiggly();
        let l = path.length();
        for k in 0..=200 {
            let s = l * k as f64 / 200.0;
            let u = path.u_of_s(s);
            assert!((path.s_of_u(u) - s).abs() < 1e-12 * l, "s(u(s)) at {s}");
            let e = 1e-4;
            if s > e && s < l - e {
                let d = (path.position(s + e) - path.position(s - e)).norm() / (2.0 * e);
                assert!((d - 1.0).abs() < 1e-6, "|dp/ds| = {d} at {s}");
            }
        }
    }

    #[test]
    fn natural_spline_interpolates_and_is_c2() {
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 2.0, 0.5),
            Vector3::new(3.0, 2.5, 1.0),
            Vector3::new(4.0, 0.0, 2.0),
        ];
        let path = Path::natural_spline(&pts, &[1.0; 4]).unwrap();
        let seg = path.segments();
        for k in 0..3 {
            assert!((seg[k].pos(0.0) - pts[k]).norm() < 1e-12);
            assert!((seg[k].pos(1.0) - pts[k + 1]).norm() < 1e-12);
        }
        // derivatives in the chord parameter t (u = t/h_k) match across knots
        let h: Vec<f64> = pts.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        for k in 0..2 {
            let d1 = seg[k].d1(1.0) / h[k] - seg[k + 1].d1(0.0) / h[k + 1];
            let d2 = seg[k].d2(1.0) / (h[k] * h[k]) - seg[k + 1].d2(0.0) / (h[k + 1] * h[k + 1]);
            assert!(
                d1.norm() < 1e-12 && d2.norm() < 1e-10,
                "C² at knot {}",
                k + 1
            );
        }
        assert!(
            seg[0].d2(0.0).norm() < 1e-12 && seg[2].d2(1.0).norm() < 1e-12,
            "natural ends"
        );
        // tail_from reparameterises exactly
        let t = seg[1].tail_from(0.3);
        for w in [0.0, 0.4, 1.0] {
            assert!((t.pos(w) - seg[1].pos(0.3 + 0.7 * w)).norm() < 1e-12);
        }
    }
}
