//! The design geometry of a route: a sequence of segments (straight, clothoid transition,
//! circular curve to the left or right), each with an optional grade change (a parabolic
//! vertical curve) and an optional cant change, evaluated at any station in O(1).
//!
//! # Geometry
//! The station s (m) is the horizontal arc length along the centreline from the route's
//! start (as in alignment design). In a horizontal plane with X east-like and Y to the left of
//! the start direction, the heading ψ(s) and the horizontal curvature κ(s) = dψ/ds (1/m,
//! positive turning left) are
//! - straight: κ = 0;
//! - circular curve of radius R: κ = ±1/R (+ left);
//! - transition (clothoid, Euler spiral): κ linear in s from the incoming curvature to the
//!   end curvature, so the heading is quadratic in s.
//!
//! The centreline is X(s) = ∫cos ψ, Y(s) = ∫sin ψ. The vertical profile is Z(s) with the grade
//! g = dZ/ds linear along each segment from the incoming grade to `grade_end` (constant when
//! omitted), so Z is piecewise quadratic: a gradient is a segment at constant grade, a vertical
//! curve one whose grade changes (its vertical curvature is dg/ds). The cant φ (rotation of
//! the cross-section about the tangent, positive raising the right side, i.e. banking into a
//! left curve) changes linearly along a segment.
//!
//! # Continuity
//! Validation makes the curvature continuous at every joint (a curve must be reached through
//! a transition unless its curvature equals the incoming one), and grade and cant are
//! continuous by construction. So position and heading are C² (C¹ with a continuous
//! derivative of the heading, the curvature), the curvature and the grade are C⁰ with a
//! piecewise-constant derivative (the defining property of a clothoid and of a parabolic
//! vertical curve), and a vehicle meets no force step at a joint.
//!
//! # Evaluation
//! Heading, curvature, grade, height and cant are the segment's exact polynomials; the segment
//! is found in O(1) through a uniform bucket table of spacing ≤ the shortest segment. X, Y,
//! cos ψ and sin ψ are cubic Hermite interpolants on a uniform grid of [`ROUTE_SPACING_M`]
//! with the exact node derivatives (cos ψ, sin ψ, −κ sin ψ, κ cos ψ), the node positions
//! integrated by 5-point Gauss–Legendre on every piece between grid points and joints. The
//! interpolant is C¹ and its error is below h⁴/384 · max|f⁗| (about 10⁻¹³ m on R ≥ 25 m).
//! Outside [0, length] the route continues straight and at constant grade and cant along its
//! end tangent.

use crate::error::TrackError;

/// Grid spacing of the tabulated centreline, m.
pub const ROUTE_SPACING_M: f64 = 0.5;

/// Horizontal kind of a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SegmentKind {
    /// Zero curvature.
    Straight,
    /// Clothoid: curvature linear from the incoming to the end curvature.
    Transition,
    /// Circular arc of constant curvature.
    Curve,
}

impl SegmentKind {
    /// `"straight"`, `"transition"` or `"curve"`.
    pub fn name(self) -> &'static str {
        match self {
            SegmentKind::Straight => "straight",
            SegmentKind::Transition => "transition",
            SegmentKind::Curve => "curve",
        }
    }
}

/// Which way a curve turns, seen in the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Turn {
    /// Towards +y (positive curvature).
    Left,
    /// Towards −y (negative curvature).
    Right,
}

impl Turn {
    /// +1 for left, −1 for right.
    pub fn sign(self) -> f64 {
        match self {
            Turn::Left => 1.0,
            Turn::Right => -1.0,
        }
    }

    /// The other way.
    pub fn mirrored(self) -> Turn {
        match self {
            Turn::Left => Turn::Right,
            Turn::Right => Turn::Left,
        }
    }
}

/// One segment of a [`RouteSpec`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentSpec {
    /// Horizontal kind.
    pub kind: SegmentKind,
    /// Horizontal length, m.
    pub length_m: f64,
    /// Curve: its radius, m. Transition: the radius it ends on (`None`: it ends straight).
    /// Straight: `None`.
    pub radius_m: Option<f64>,
    /// Curve, and a transition that ends on a curve: which way it turns.
    pub turn: Option<Turn>,
    /// Grade dZ/ds at the segment's end (m/m, + rising); it changes linearly along the
    /// segment from the incoming grade. `None` keeps the incoming grade.
    pub grade_end: Option<f64>,
    /// Cant at the segment's end, rad (+ right side raised); linear change. `None` keeps the
    /// incoming cant.
    pub cant_end_rad: Option<f64>,
}

impl SegmentSpec {
    /// A straight of `length_m`.
    pub fn straight(length_m: f64) -> SegmentSpec {
        SegmentSpec {
            kind: SegmentKind::Straight,
            length_m,
            radius_m: None,
            turn: None,
            grade_end: None,
            cant_end_rad: None,
        }
    }

    /// A circular curve of `radius_m` turning `turn`.
    pub fn curve(length_m: f64, radius_m: f64, turn: Turn) -> SegmentSpec {
        SegmentSpec {
            kind: SegmentKind::Curve,
            radius_m: Some(radius_m),
            turn: Some(turn),
            ..SegmentSpec::straight(length_m)
        }
    }

    /// A transition ending on a curve of `radius_m` turning `turn`, or straight (`None`).
    pub fn transition(length_m: f64, end: Option<(f64, Turn)>) -> SegmentSpec {
        SegmentSpec {
            kind: SegmentKind::Transition,
            radius_m: end.map(|e| e.0),
            turn: end.map(|e| e.1),
            ..SegmentSpec::straight(length_m)
        }
    }

    /// The same segment with a grade change to `grade_end` along it.
    pub fn with_grade_end(mut self, grade_end: f64) -> SegmentSpec {
        self.grade_end = Some(grade_end);
        self
    }

    /// The same segment with a cant change to `cant_end_rad` along it.
    pub fn with_cant_end(mut self, cant_end_rad: f64) -> SegmentSpec {
        self.cant_end_rad = Some(cant_end_rad);
        self
    }
}

/// Validation limits of a route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteLimits {
    /// Shortest admissible segment, m (≥ 2 × [`ROUTE_SPACING_M`]).
    pub min_segment_length_m: f64,
    /// Largest admissible |curvature|, 1/m.
    pub max_curvature_per_m: f64,
    /// Largest admissible |grade|, m/m.
    pub max_grade: f64,
    /// Largest admissible |cant|, rad.
    pub max_cant_rad: f64,
}

impl Default for RouteLimits {
    /// 1 m segments, R ≥ 25 m, 10 % grade, 0.2 rad cant: beyond what suspended-monorail
    /// lines use (depot curves of about 30 m radius, gradients up to 6–10 %).
    fn default() -> Self {
        RouteLimits {
            min_segment_length_m: 1.0,
            max_curvature_per_m: 1.0 / 25.0,
            max_grade: 0.1,
            max_cant_rad: 0.2,
        }
    }
}

/// A route as given: segments plus the grade and cant at its start.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteSpec {
    /// The segments, in the direction of travel.
    pub segments: Vec<SegmentSpec>,
    /// Grade at the start, m/m.
    pub start_grade: f64,
    /// Cant at the start, rad.
    pub start_cant_rad: f64,
    /// Validation limits.
    pub limits: RouteLimits,
}

impl RouteSpec {
    /// A level, uncanted route of `segments` with the default limits.
    pub fn new(segments: Vec<SegmentSpec>) -> RouteSpec {
        RouteSpec {
            segments,
            start_grade: 0.0,
            start_cant_rad: 0.0,
            limits: RouteLimits::default(),
        }
    }

    /// The mirror image about the start direction: left and right turns swapped, cant negated.
    pub fn mirrored(&self) -> RouteSpec {
        let mut spec = self.clone();
        spec.start_cant_rad = -spec.start_cant_rad;
        for segment in &mut spec.segments {
            segment.turn = segment.turn.map(Turn::mirrored);
            segment.cant_end_rad = segment.cant_end_rad.map(|c| -c);
        }
        spec
    }
}

/// The design geometry at one station.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RouteSample {
    /// Station s, m.
    pub station_m: f64,
    /// Centreline X, m.
    pub x_m: f64,
    /// Centreline Y, m.
    pub y_m: f64,
    /// Centreline height Z, m.
    pub z_m: f64,
    /// Heading ψ, rad.
    pub heading_rad: f64,
    /// cos ψ.
    pub cos_heading: f64,
    /// sin ψ.
    pub sin_heading: f64,
    /// Horizontal curvature κ = dψ/ds, 1/m (+ left).
    pub curvature_per_m: f64,
    /// dκ/ds, 1/m².
    pub curvature_rate_per_m2: f64,
    /// Grade g = dZ/ds, m/m.
    pub grade: f64,
    /// dg/ds (vertical curvature), 1/m.
    pub grade_rate_per_m: f64,
    /// Cant φ, rad.
    pub cant_rad: f64,
    /// dφ/ds, rad/m.
    pub cant_rate_per_m: f64,
    /// 0-based index of the segment the station lies on (clamped at the ends).
    pub segment: usize,
}

/// One validated segment with its start values.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    s_start: f64,
    length: f64,
    kappa0: f64,
    kappa_rate: f64,
    psi0: f64,
    z0: f64,
    grade0: f64,
    grade_rate: f64,
    cant0: f64,
    cant_rate: f64,
}

impl Piece {
    #[inline]
    fn heading(&self, sigma: f64) -> f64 {
        self.psi0 + sigma * (self.kappa0 + 0.5 * self.kappa_rate * sigma)
    }
}

/// A validated route, evaluated in O(1) (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    spec: RouteSpec,
    pieces: Vec<Piece>,
    length_m: f64,
    inv_spacing_per_m: f64,
    /// Per grid node: X, Y, cos ψ, sin ψ, κ.
    nodes: Vec<[f64; 5]>,
    /// Per bucket of one grid spacing: the piece holding the bucket's start.
    bucket_piece: Vec<u32>,
    straight_level: bool,
}

fn segment_error(
    index: usize,
    segment: &SegmentSpec,
    field: &'static str,
    value: f64,
    reason: impl Into<String>,
) -> TrackError {
    TrackError::RouteSegment {
        segment: index + 1,
        kind: segment.kind.name(),
        field,
        value,
        reason: reason.into(),
    }
}

/// Relative tolerance of the curvature continuity check at a joint.
const CURVATURE_JOINT_TOLERANCE: f64 = 1e-9;

impl Route {
    /// Validates `spec` and builds the route. Errors name the segment (1-based) and field:
    /// a missing, non-finite or too short length; a radius that is missing, non-positive or
    /// beyond the curvature limit; a missing turn; a radius on a straight; a curvature that
    /// jumps at a joint (a curve reached without a transition); a grade or cant beyond its
    /// limit.
    pub fn new(spec: &RouteSpec) -> Result<Route, TrackError> {
        let limits = spec.limits;
        if spec.segments.is_empty() {
            return Err(TrackError::Route {
                field: "segments",
                value: 0.0,
                reason: "a route needs at least one segment".to_owned(),
            });
        }
        if !(limits.min_segment_length_m >= 2.0 * ROUTE_SPACING_M
            && limits.min_segment_length_m.is_finite())
        {
            return Err(TrackError::Route {
                field: "min_segment_length_m",
                value: limits.min_segment_length_m,
                reason: format!("must be at least {} m", 2.0 * ROUTE_SPACING_M),
            });
        }
        for (field, value) in [
            ("max_curvature_per_m", limits.max_curvature_per_m),
            ("max_grade", limits.max_grade),
            ("max_cant_rad", limits.max_cant_rad),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(TrackError::Route {
                    field,
                    value,
                    reason: "must be positive and finite".to_owned(),
                });
            }
        }
        let check_grade = |field: &'static str, value: f64| -> Result<(), String> {
            if !(value.is_finite() && value.abs() <= limits.max_grade) {
                return Err(format!("must be finite and within ±{} ({field})", limits.max_grade));
            }
            Ok(())
        };
        let check_cant = |value: f64| -> Result<(), String> {
            if !(value.is_finite() && value.abs() <= limits.max_cant_rad) {
                return Err(format!("must be finite and within ±{} rad", limits.max_cant_rad));
            }
            Ok(())
        };
        check_grade("start_grade", spec.start_grade).map_err(|reason| TrackError::Route {
            field: "start_grade",
            value: spec.start_grade,
            reason,
        })?;
        check_cant(spec.start_cant_rad).map_err(|reason| TrackError::Route {
            field: "start_cant_rad",
            value: spec.start_cant_rad,
            reason,
        })?;
        let mut pieces = Vec::with_capacity(spec.segments.len());
        let (mut s, mut psi, mut z) = (0.0, 0.0, 0.0);
        let (mut grade, mut cant) = (spec.start_grade, spec.start_cant_rad);
        let mut kappa_in: Option<f64> = None;
        for (k, seg) in spec.segments.iter().enumerate() {
            let err = |field, value, reason: String| segment_error(k, seg, field, value, reason);
            if !(seg.length_m.is_finite() && seg.length_m >= limits.min_segment_length_m) {
                return Err(err(
                    "length_m",
                    seg.length_m,
                    format!("must be finite and at least {} m", limits.min_segment_length_m),
                ));
            }
            let curvature_of = |radius: Option<f64>, required: bool| -> Result<f64, TrackError> {
                let Some(radius) = radius else {
                    if required {
                        return Err(err("radius_m", f64::NAN, "is required".to_owned()));
                    }
                    return Ok(0.0);
                };
                if !(radius.is_finite() && radius > 0.0) {
                    return Err(err("radius_m", radius, "must be positive and finite".to_owned()));
                }
                if 1.0 / radius > limits.max_curvature_per_m {
                    return Err(err(
                        "radius_m",
                        radius,
                        format!(
                            "is below the smallest admissible radius {} m",
                            1.0 / limits.max_curvature_per_m
                        ),
                    ));
                }
                let Some(turn) = seg.turn else {
                    return Err(err("turn", f64::NAN, "is required (left or right)".to_owned()));
                };
                Ok(turn.sign() / radius)
            };
            let (kappa_start, kappa_end) = match seg.kind {
                SegmentKind::Straight => {
                    if let Some(radius) = seg.radius_m {
                        return Err(err("radius_m", radius, "a straight has no radius".to_owned()));
                    }
                    (0.0, 0.0)
                }
                SegmentKind::Curve => {
                    let kappa = curvature_of(seg.radius_m, true)?;
                    (kappa, kappa)
                }
                SegmentKind::Transition => {
                    let kappa_end = curvature_of(seg.radius_m, false)?;
                    (kappa_in.unwrap_or(0.0), kappa_end)
                }
            };
            if let Some(previous) = kappa_in {
                let scale = previous.abs().max(kappa_start.abs()).max(1e-6);
                if (kappa_start - previous).abs() > CURVATURE_JOINT_TOLERANCE * scale {
                    return Err(err(
                        "radius_m",
                        seg.radius_m.unwrap_or(f64::INFINITY),
                        format!(
                            "the curvature jumps from {previous} to {kappa_start} 1/m at the \
                             segment's start: reach it through a transition"
                        ),
                    ));
                }
            }
            let grade_end = seg.grade_end.unwrap_or(grade);
            check_grade("grade_end", grade_end).map_err(|r| err("grade_end", grade_end, r))?;
            let cant_end = seg.cant_end_rad.unwrap_or(cant);
            check_cant(cant_end).map_err(|r| err("cant_end_rad", cant_end, r))?;
            let length = seg.length_m;
            let piece = Piece {
                s_start: s,
                length,
                kappa0: kappa_start,
                kappa_rate: (kappa_end - kappa_start) / length,
                psi0: psi,
                z0: z,
                grade0: grade,
                grade_rate: (grade_end - grade) / length,
                cant0: cant,
                cant_rate: (cant_end - cant) / length,
            };
            psi = piece.heading(length);
            z += length * (grade + 0.5 * piece.grade_rate * length);
            s += length;
            grade = grade_end;
            cant = cant_end;
            kappa_in = Some(kappa_end);
            pieces.push(piece);
        }
        let length_m = s;
        let straight_level = pieces.iter().all(|p| {
            p.kappa0 == 0.0
                && p.kappa_rate == 0.0
                && p.grade0 == 0.0
                && p.grade_rate == 0.0
                && p.cant0 == 0.0
                && p.cant_rate == 0.0
        });
        // Buckets of one spacing: a segment is at least two spacings long, so a bucket meets at
        // most two pieces.
        let n_cells = ((length_m / ROUTE_SPACING_M).ceil() as usize).max(1);
        let mut bucket_piece = Vec::with_capacity(n_cells + 1);
        let mut p = 0usize;
        for k in 0..=n_cells {
            let s_k = k as f64 * ROUTE_SPACING_M;
            while p + 1 < pieces.len() && s_k >= pieces[p + 1].s_start {
                p += 1;
            }
            bucket_piece.push(p as u32);
        }
        let mut route = Route {
            spec: spec.clone(),
            pieces,
            length_m,
            inv_spacing_per_m: 1.0 / ROUTE_SPACING_M,
            nodes: Vec::with_capacity(n_cells + 1),
            bucket_piece,
            straight_level,
        };
        route.tabulate(n_cells);
        Ok(route)
    }

    /// Integrates the centreline to the grid nodes (Gauss–Legendre on every piece between
    /// nodes and joints) and stores X, Y, cos ψ, sin ψ, κ per node.
    fn tabulate(&mut self, n_cells: usize) {
        // 5-point Gauss–Legendre on [−1, 1].
        const GL_X: [f64; 5] = [
            0.0,
            -0.538_469_310_105_683_1,
            0.538_469_310_105_683_1,
            -0.906_179_845_938_664,
            0.906_179_845_938_664,
        ];
        const GL_W: [f64; 5] = [
            0.568_888_888_888_888_9,
            0.478_628_670_499_366_5,
            0.478_628_670_499_366_5,
            0.236_926_885_056_189_1,
            0.236_926_885_056_189_1,
        ];
        let node = |route: &Route, s: f64, x: f64, y: f64| {
            let (piece, sigma) = route.piece_at(s);
            let psi = piece.heading(sigma);
            [x, y, psi.cos(), psi.sin(), piece.kappa0 + piece.kappa_rate * sigma]
        };
        let (mut x, mut y) = (0.0, 0.0);
        let first = node(self, 0.0, 0.0, 0.0);
        self.nodes.push(first);
        for j in 0..n_cells {
            let (a, b) = (j as f64 * ROUTE_SPACING_M, (j + 1) as f64 * ROUTE_SPACING_M);
            // Break points: the joints inside (a, b).
            let mut breaks = vec![a];
            breaks.extend(self.pieces.iter().map(|p| p.s_start).filter(|&s0| s0 > a && s0 < b));
            breaks.push(b);
            for w in breaks.windows(2) {
                let (lo, hi) = (w[0], w[1]);
                let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
                // The piece of the sub-interval (its midpoint decides; extended past the end).
                let (piece, _) = self.piece_at(mid);
                for (xi, wi) in GL_X.iter().zip(GL_W) {
                    let s = mid + half * xi;
                    let psi = piece.heading(s - piece.s_start);
                    x += half * wi * psi.cos();
                    y += half * wi * psi.sin();
                }
            }
            let next = node(self, b, x, y);
            self.nodes.push(next);
        }
    }

    /// The piece holding station `s` (clamped to the route) and the local coordinate in it
    /// (not clamped: the last piece extends past the end, the first before the start).
    #[inline]
    fn piece_at(&self, s: f64) -> (&Piece, f64) {
        let k = ((s * self.inv_spacing_per_m).max(0.0) as usize).min(self.bucket_piece.len() - 1);
        let mut p = self.bucket_piece[k] as usize;
        if p + 1 < self.pieces.len() && s >= self.pieces[p + 1].s_start {
            p += 1;
        }
        let piece = &self.pieces[p];
        (piece, s - piece.s_start)
    }

    /// Index of the piece holding `s` (clamped).
    fn piece_index(&self, s: f64) -> usize {
        let (piece, _) = self.piece_at(s);
        self.pieces.iter().position(|p| std::ptr::eq(p, piece)).unwrap_or(0)
    }

    /// The design geometry at station `s_m`. O(1), no allocation; outside [0, length] the
    /// route continues straight along its end tangent (module docs).
    #[inline]
    pub fn sample(&self, s_m: f64) -> RouteSample {
        let s_in = s_m.clamp(0.0, self.length_m);
        let beyond = s_m - s_in;
        let k = ((s_in * self.inv_spacing_per_m) as usize).min(self.nodes.len() - 2);
        let mut p = self.bucket_piece[k] as usize;
        if p + 1 < self.pieces.len() && s_in >= self.pieces[p + 1].s_start {
            p += 1;
        }
        let piece = &self.pieces[p];
        let sigma = s_in - piece.s_start;
        let u = (s_in - k as f64 * ROUTE_SPACING_M) * self.inv_spacing_per_m;
        let (n0, n1) = (&self.nodes[k], &self.nodes[k + 1]);
        let u2 = u * u;
        let u3 = u2 * u;
        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h10 = (u3 - 2.0 * u2 + u) * ROUTE_SPACING_M;
        let h01 = -2.0 * u3 + 3.0 * u2;
        let h11 = (u3 - u2) * ROUTE_SPACING_M;
        // Node derivatives: X' = cos ψ, Y' = sin ψ, (cos ψ)' = −κ sin ψ, (sin ψ)' = κ cos ψ.
        let x = h00 * n0[0] + h10 * n0[2] + h01 * n1[0] + h11 * n1[2];
        let y = h00 * n0[1] + h10 * n0[3] + h01 * n1[1] + h11 * n1[3];
        let c = h00 * n0[2] - h10 * n0[4] * n0[3] + h01 * n1[2] - h11 * n1[4] * n1[3];
        let sn = h00 * n0[3] + h10 * n0[4] * n0[2] + h01 * n1[3] + h11 * n1[4] * n1[2];
        let grade = piece.grade0 + piece.grade_rate * sigma;
        let z = piece.z0 + sigma * (piece.grade0 + 0.5 * piece.grade_rate * sigma);
        let mut sample = RouteSample {
            station_m: s_m,
            x_m: x,
            y_m: y,
            z_m: z,
            heading_rad: piece.heading(sigma),
            cos_heading: c,
            sin_heading: sn,
            curvature_per_m: piece.kappa0 + piece.kappa_rate * sigma,
            curvature_rate_per_m2: piece.kappa_rate,
            grade,
            grade_rate_per_m: piece.grade_rate,
            cant_rad: piece.cant0 + piece.cant_rate * sigma,
            cant_rate_per_m: piece.cant_rate,
            segment: p,
        };
        if beyond != 0.0 {
            sample.x_m += c * beyond;
            sample.y_m += sn * beyond;
            sample.z_m += grade * beyond;
            sample.curvature_per_m = 0.0;
            sample.curvature_rate_per_m2 = 0.0;
            sample.grade_rate_per_m = 0.0;
            sample.cant_rate_per_m = 0.0;
        }
        sample
    }

    /// Total horizontal length, m.
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// The specification the route was built from.
    pub fn spec(&self) -> &RouteSpec {
        &self.spec
    }

    /// Station of the start of segment `index` (0-based), m (`None` past the last).
    pub fn segment_start_m(&self, index: usize) -> Option<f64> {
        self.pieces.get(index).map(|p| p.s_start)
    }

    /// 0-based index of the segment holding station `s_m` (clamped to the route).
    pub fn segment_at(&self, s_m: f64) -> usize {
        self.piece_index(s_m.clamp(0.0, self.length_m))
    }

    /// True when every segment is straight, level and uncanted: the geometry is that of
    /// straight track (a vehicle may then take its straight-track path).
    pub fn is_straight_level(&self) -> bool {
        self.straight_level
    }

    /// Largest |curvature| anywhere on the route, 1/m.
    pub fn max_abs_curvature_per_m(&self) -> f64 {
        self.pieces
            .iter()
            .map(|p| p.kappa0.abs().max((p.kappa0 + p.kappa_rate * p.length).abs()))
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s_curve() -> RouteSpec {
        RouteSpec::new(vec![
            SegmentSpec::straight(50.0),
            SegmentSpec::transition(40.0, Some((200.0, Turn::Left))),
            SegmentSpec::curve(60.0, 200.0, Turn::Left),
            SegmentSpec::transition(40.0, None),
            SegmentSpec::transition(40.0, Some((200.0, Turn::Right))),
            SegmentSpec::curve(60.0, 200.0, Turn::Right),
            SegmentSpec::transition(40.0, None),
            SegmentSpec::straight(50.0),
        ])
    }

    #[test]
    fn a_full_circle_closes_on_itself() {
        let radius = 100.0;
        let length = std::f64::consts::TAU * radius;
        let route =
            Route::new(&RouteSpec::new(vec![SegmentSpec::curve(length, radius, Turn::Left)]))
                .expect("valid");
        let end = route.sample(length);
        // Gauss–Legendre and Hermite errors are ~1e-13 m per cell; 1e-9 m over 1257 cells.
        assert!(end.x_m.abs() < 1e-9 && end.y_m.abs() < 1e-9, "{end:?}");
        assert!((end.heading_rad - std::f64::consts::TAU).abs() < 1e-12);
        // A quarter circle ends at (R, R).
        let quarter = route.sample(0.25 * length);
        assert!((quarter.x_m - radius).abs() < 1e-9 && (quarter.y_m - radius).abs() < 1e-9);
        // Between nodes too: the angle 1 rad lies at a non-grid station.
        let one = route.sample(radius);
        assert!((one.x_m - radius * 1f64.sin()).abs() < 1e-10);
        assert!((one.y_m - radius * (1.0 - 1f64.cos())).abs() < 1e-10);
        assert!((one.cos_heading - 1f64.cos()).abs() < 1e-12);
    }

    #[test]
    fn a_clothoid_follows_the_fresnel_series() {
        // Clothoid from straight to R over L: κ = s/A², A² = R·L, heading ψ = s²/(2A²). The
        // Fresnel integrals as their power series, summed until the terms vanish:
        // x = Σ (−1)ⁿ s^(4n+1) / ((4n+1)·(2n)!·(2A²)^(2n)),
        // y = Σ (−1)ⁿ s^(4n+3) / ((4n+3)·(2n+1)!·(2A²)^(2n+1)).
        let (radius, length) = (150.0, 60.0);
        let route = Route::new(&RouteSpec::new(vec![SegmentSpec::transition(
            length,
            Some((radius, Turn::Left)),
        )]))
        .expect("valid");
        let a2 = radius * length;
        let fresnel = |s: f64| -> (f64, f64) {
            let psi = s * s / (2.0 * a2);
            // Term n of x is s·(−ψ²)ⁿ/((4n+1)(2n)!), of y s·ψ·(−ψ²)ⁿ/((4n+3)(2n+1)!).
            let (mut x, mut y, mut power, mut factorial) = (0.0, 0.0, 1.0, 1.0);
            for n in 0..12 {
                let k = f64::from(n);
                x += s * power / ((4.0 * k + 1.0) * factorial);
                y += s * psi * power / ((4.0 * k + 3.0) * factorial * (2.0 * k + 1.0));
                power *= -psi * psi;
                factorial *= (2.0 * k + 1.0) * (2.0 * k + 2.0);
            }
            (x, y)
        };
        for s in [7.3_f64, 33.0, 60.0] {
            let (x, y) = fresnel(s);
            let sample = route.sample(s);
            // The series is summed to round-off; the centreline between its nodes is a
            // cubic Hermite interpolant, whose error is at most h⁴/384·max|X⁗| (h the node
            // spacing) with X' = (cos ψ, sin ψ), so |X⁗| ≤ κ³ + 3κκ' (κ' = 1/A²): 4e-10 m at
            // the end of this transition. Twice the bound allows the round-off of the nodes.
            let (kappa, kappa_rate) = (s / a2, 1.0 / a2);
            let hermite =
                ROUTE_SPACING_M.powi(4) / 384.0 * (kappa.powi(3) + 3.0 * kappa * kappa_rate);
            let tol = 2.0 * hermite + 1e-12;
            assert!((sample.x_m - x).abs() < tol, "{s}: {} vs {x} (tol {tol:e})", sample.x_m);
            assert!((sample.y_m - y).abs() < tol, "{s}: {} vs {y} (tol {tol:e})", sample.y_m);
            assert!((sample.curvature_per_m - s / a2).abs() < 1e-15);
            assert!((sample.heading_rad - s * s / (2.0 * a2)).abs() < 1e-14);
        }
    }

    #[test]
    fn position_heading_curvature_grade_and_cant_are_continuous_at_every_joint() {
        let mut spec = s_curve();
        spec.segments[1] = spec.segments[1].with_grade_end(0.03).with_cant_end(0.05);
        spec.segments[3] = spec.segments[3].with_grade_end(0.0).with_cant_end(0.0);
        let route = Route::new(&spec).expect("valid");
        let eps = 1e-9;
        for k in 1..spec.segments.len() {
            let s = route.segment_start_m(k).expect("segment");
            let (a, b) = (route.sample(s - eps), route.sample(s + eps));
            // Values continuous: differences O(eps·slope) ≤ 1e-8.
            for (name, va, vb) in [
                ("x", a.x_m, b.x_m),
                ("y", a.y_m, b.y_m),
                ("z", a.z_m, b.z_m),
                ("heading", a.heading_rad, b.heading_rad),
                ("cos", a.cos_heading, b.cos_heading),
                ("curvature", a.curvature_per_m, b.curvature_per_m),
                ("grade", a.grade, b.grade),
                ("cant", a.cant_rad, b.cant_rad),
            ] {
                assert!((va - vb).abs() < 1e-8, "joint {k}: {name} {va} vs {vb}");
            }
            assert_eq!((a.segment, b.segment), (k - 1, k));
        }
        // Derivatives agree with the analytic rates (C¹ interpolant): central differences at
        // interior stations of the straight, the transitions and the arcs (across a joint the
        // difference quotient carries O(h·Δκ') from the jump in κ', so joints are checked for
        // continuity above instead).
        let h = 1e-4;
        for s in [10.0, 51.3, 89.3, 120.7, 170.0, 333.3] {
            let (m, p, c) = (route.sample(s - h), route.sample(s + h), route.sample(s));
            // Central-difference error h²/6·f‴ ≈ 1e-9 · κ²; round-off 1e-12/h.
            assert!(((p.x_m - m.x_m) / (2.0 * h) - c.cos_heading).abs() < 1e-7);
            assert!(((p.y_m - m.y_m) / (2.0 * h) - c.sin_heading).abs() < 1e-7);
            assert!(((p.heading_rad - m.heading_rad) / (2.0 * h) - c.curvature_per_m).abs() < 1e-9);
            assert!(((p.z_m - m.z_m) / (2.0 * h) - c.grade).abs() < 1e-9);
            // cos ψ and sin ψ are cubic Hermite interpolants between the nodes (exact at them):
            // error ≤ h⁴/384·max|(cos ψ)⁗| ≤ h⁴/384·(κ⁴ + 6κ²κ' + 3κ'²) on a clothoid, with
            // κ ≤ 1/200 m and κ' = 1/(200 m · 40 m) here, 1.1e-11 for each of the two.
            let (kappa, kappa_rate) = (1.0 / 200.0_f64, 1.0 / (200.0_f64 * 40.0));
            let bound = ROUTE_SPACING_M.powi(4) / 384.0
                * (kappa.powi(4) + 6.0 * kappa * kappa * kappa_rate + 3.0 * kappa_rate.powi(2));
            let unit = c.cos_heading.hypot(c.sin_heading);
            assert!((unit - 1.0).abs() < 2.0 * bound + 1e-15, "{s}: |t| = {unit}");
        }
    }

    #[test]
    fn the_mirrored_route_mirrors_the_geometry() {
        let route = Route::new(&s_curve()).expect("valid");
        let mirror = Route::new(&s_curve().mirrored()).expect("valid");
        for s in [0.0, 45.0, 77.7, 150.0, 260.0, 380.0] {
            let (a, b) = (route.sample(s), mirror.sample(s));
            assert_eq!(a.x_m, b.x_m);
            assert_eq!(a.y_m, -b.y_m);
            assert_eq!(a.heading_rad, -b.heading_rad);
            assert_eq!(a.curvature_per_m, -b.curvature_per_m);
        }
        assert!(!route.is_straight_level());
        let straight = Route::new(&RouteSpec::new(vec![SegmentSpec::straight(100.0)]));
        assert!(straight.expect("valid").is_straight_level());
    }

    #[test]
    fn bad_segments_are_rejected_with_their_index_and_field() {
        let check = |segments: Vec<SegmentSpec>, segment: usize, field: &str| match Route::new(
            &RouteSpec::new(segments),
        ) {
            Err(TrackError::RouteSegment { segment: s, field: f, .. }) => {
                assert_eq!((s, f), (segment, field));
            }
            other => panic!("expected segment {segment} {field}, got {other:?}"),
        };
        check(vec![SegmentSpec::straight(10.0), SegmentSpec::straight(0.0)], 2, "length_m");
        check(vec![SegmentSpec::straight(f64::NAN)], 1, "length_m");
        // A curve straight after a straight: the radius jumps without a transition.
        check(
            vec![SegmentSpec::straight(10.0), SegmentSpec::curve(20.0, 300.0, Turn::Left)],
            2,
            "radius_m",
        );
        // A straight after a curve.
        check(
            vec![SegmentSpec::curve(20.0, 300.0, Turn::Left), SegmentSpec::straight(10.0)],
            2,
            "radius_m",
        );
        // Beyond the curvature limit (R < 25 m).
        check(vec![SegmentSpec::curve(20.0, 20.0, Turn::Right)], 1, "radius_m");
        check(vec![SegmentSpec::curve(20.0, -5.0, Turn::Right)], 1, "radius_m");
        let mut no_turn = SegmentSpec::curve(20.0, 100.0, Turn::Left);
        no_turn.turn = None;
        check(vec![no_turn], 1, "turn");
        let mut straight_radius = SegmentSpec::straight(20.0);
        straight_radius.radius_m = Some(100.0);
        check(vec![straight_radius], 1, "radius_m");
        check(vec![SegmentSpec::straight(20.0).with_grade_end(0.2)], 1, "grade_end");
        check(vec![SegmentSpec::straight(20.0).with_cant_end(0.5)], 1, "cant_end_rad");
        assert!(matches!(
            Route::new(&RouteSpec::new(Vec::new())),
            Err(TrackError::Route { field: "segments", .. })
        ));
        // The message names the segment.
        let err = Route::new(&RouteSpec::new(vec![
            SegmentSpec::straight(10.0),
            SegmentSpec::curve(20.0, 300.0, Turn::Left),
        ]))
        .expect_err("jump");
        assert!(err.to_string().starts_with("route segment 2 (curve): radius_m"), "{err}");
    }

    #[test]
    fn beyond_the_ends_the_route_continues_along_its_tangent() {
        let route = Route::new(&RouteSpec::new(vec![
            SegmentSpec::straight(20.0),
            SegmentSpec::transition(30.0, Some((100.0, Turn::Left))),
        ]))
        .expect("valid");
        let end = route.sample(route.length_m());
        let past = route.sample(route.length_m() + 2.0);
        assert!((past.x_m - end.x_m - 2.0 * end.cos_heading).abs() < 1e-12);
        assert!((past.y_m - end.y_m - 2.0 * end.sin_heading).abs() < 1e-12);
        let before = route.sample(-3.0);
        assert_eq!((before.x_m, before.y_m), (-3.0, 0.0));
    }
}
