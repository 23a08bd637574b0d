//! What a flight batch adds to the model on the device: the feathers as [`FeatherGpu`] records,
//! their polars as curve words, the feather groups and overlap sets (which the generated schedule
//! writes as literal calls), the 15 wingbeat roles' joints and the bird's wingbeat constants, and
//! the per-candidate and per-half-step tables ([`beat_words`], [`timeline_words`]).

use super::layout::{
    BEAT_BLEND, BEAT_D1, BEAT_D2, BEAT_DOWN, BEAT_DURATION, BEAT_STEPS, BEAT_STRIDE, BEAT_UP,
    FeatherGpu, LayoutError, MAX_AERO_WORDS, MAX_FEATHER_SEGMENTS, MAX_FEATHERS, MAX_GROUPS,
    MAX_SETS, TIMELINE_PREV_N, TIMELINE_PREV_ND, TIMELINE_PREV_UP, TIMELINE_STRIDE, TIMELINE_WIND,
};
use crate::aero::{AeroModel, AlphaMode, Curve, Wind};
use crate::model::{Actuation, Model};
use crate::scene::Flyer;
use crate::wingbeat::{
    ActuatedJoint, Beat, Bound, N_ROLES, WingbeatConfig, WingbeatParams, role_joints,
};

/// A group of consecutive feathers sharing body, overlap set, spread rule and segment count.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatherGroupPack {
    pub body: usize,
    pub set: usize,
    /// Index of the spread rule (σ = offset + Σ c·q_i).
    pub group: usize,
    /// Feather range [first, last).
    pub first: usize,
    pub last: usize,
    pub segments: usize,
    /// The first feather's first vane segment: feather j's are `seg_first + (j − first)·segments`
    /// onwards (checked when packed), so the kernels compute them from `j`.
    pub seg_first: usize,
    pub spread_offset: f64,
    pub spread_terms: Vec<(usize, f64)>,
}

/// The flight side of a flyer, packed for the kernels.
#[derive(Clone, Debug)]
pub struct FlightPack {
    pub feathers: Vec<FeatherGpu>,
    /// Polar curves (see [`FeatherGpu::polar`]).
    pub aero_words: Vec<f32>,
    pub groups: Vec<FeatherGroupPack>,
    /// Per overlap set: 1/Σ a_i (1/m²) and whether it has several feathers.
    pub sets: Vec<(f64, bool)>,
    pub n_segments: usize,
    /// ½ρ, kg/m³.
    pub half_rho: f64,
    /// The role joints (indices, limits, gains).
    pub roles: [ActuatedJoint<f64>; N_ROLES],
    pub config: WingbeatConfig,
    /// Feathers' first-order time constants T_c (s), for [`FlightPack::set_dt`].
    time_constants: Vec<f64>,
}

/// Why a flyer cannot be evaluated on the GPU.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    #[error("{0}")]
    Layout(#[from] LayoutError),
    #[error("{0}")]
    Unsupported(String),
}

/// Most lookup cells of one curve.
const MAX_CURVE_CELLS: usize = 1024;

/// Appends curve `c` as the block `curve_eval` reads: header (n, G, 1/Δ, 0), x, y, m0, m1, then
/// G cells of width Δ ≤ half the smallest knot spacing over [−π, π], each the number of interior
/// knots at or before its start. Returns the block's offset.
pub fn curve_words(c: &Curve<f64>, words: &mut Vec<f32>) -> Result<u32, String> {
    let pi = std::f64::consts::PI;
    let n = c.m0.len();
    let min_gap =
        c.x.windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
    let cells = ((2.0 * pi / (0.5 * min_gap)).ceil() as usize).max(1);
    if cells > MAX_CURVE_CELLS {
        return Err(format!(
            "polar knots {:.3}° apart are too close for the GPU lookup ({} cells, at most {MAX_CURVE_CELLS})",
            min_gap.to_degrees(),
            cells
        ));
    }
    let width = 2.0 * pi / cells as f64;
    let offset = words.len() as u32;
    words.extend([n as f32, cells as f32, (1.0 / width) as f32, 0.0]);
    for v in [&c.x, &c.y, &c.m0, &c.m1] {
        words.extend(v.iter().map(|&x| x as f32));
    }
    for cell in 0..cells {
        let start = -pi + cell as f64 * width;
        let k = (1..n).filter(|&j| c.x[j] <= start).count();
        words.push(k as f32);
    }
    Ok(offset)
}

fn v3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Packs `flyer` (feathered aerodynamics, `[wingbeat]`, no rigid surfaces, no prescribed joints)
/// with aerodynamics `aero` (its wind is the batch's timeline, not packed here).
pub fn pack_flight(flyer: &Flyer, aero: &AeroModel<f64>) -> Result<FlightPack, PackError> {
    let model: &Model = &flyer.model;
    let unsupported = |what: &str| {
        Err(PackError::Unsupported(format!(
            "{}: {what} (the GPU flight kernels support feathered Wu & Popović birds)",
            model.name
        )))
    };
    let Some(config) = &flyer.wingbeat else {
        return unsupported("no [wingbeat] section");
    };
    if !aero.segments.is_empty() {
        return unsupported("rigid aerodynamic surfaces");
    }
    if model
        .bodies
        .iter()
        .any(|b| matches!(b.joint.actuation, Actuation::Prescribed(_)))
    {
        return unsupported("prescribed joints");
    }
    let roles = role_joints::<f64>(model)
        .map_err(|e| PackError::Unsupported(format!("{}: {e}", model.name)))?;
    let f = &aero.feathers;
    let too_large = |what, count, max| {
        Err(PackError::Layout(LayoutError::TooLarge {
            name: model.name.clone(),
            what,
            count,
            max,
        }))
    };
    if f.groups.len() > MAX_GROUPS {
        return too_large("feather groups", f.groups.len(), MAX_GROUPS);
    }
    if f.set_names.len() > MAX_SETS {
        return too_large("overlap sets", f.set_names.len(), MAX_SETS);
    }
    if f.feathers.len() > MAX_FEATHERS {
        return too_large("feathers", f.feathers.len(), MAX_FEATHERS);
    }
    let mut words = Vec::new();
    let mut polar_words = std::collections::BTreeMap::new();
    let mut feathers = Vec::new();
    let mut groups: Vec<FeatherGroupPack> = Vec::new();
    for (j, ft) in f.feathers.iter().enumerate() {
        if ft.seg_count > MAX_FEATHER_SEGMENTS {
            return too_large("segments on a feather", ft.seg_count, MAX_FEATHER_SEGMENTS);
        }
        let [lift, drag] = match polar_words.get(&ft.polar) {
            Some(&o) => o,
            None => {
                let p = &aero.polars[ft.polar];
                let o = [
                    curve_words(&p.lift, &mut words).map_err(PackError::Unsupported)?,
                    curve_words(&p.drag, &mut words).map_err(PackError::Unsupported)?,
                ];
                polar_words.insert(ft.polar, o);
                o
            }
        };
        let mut seg_compliance = [0f32; MAX_FEATHER_SEGMENTS];
        for i in 0..ft.seg_count {
            seg_compliance[i] = f.seg_compliance[ft.seg_start + i] as f32;
        }
        feathers.push(FeatherGpu {
            root: v3(&ft.root),
            length: ft.length as f32,
            plane_normal: v3(&ft.plane_normal),
            seg_area: (ft.width * ft.length / ft.seg_count as f64) as f32,
            dir0: v3(&ft.dir0),
            vane_offset: ft.vane_offset as f32,
            perp0: v3(&ft.perp0),
            side: ft.side as f32,
            fan_folded: ft.fan_folded as f32,
            fan_delta: ft.fan_delta as f32,
            twist_folded: ft.twist_folded as f32,
            twist_delta: ft.twist_delta as f32,
            decay: 1.0,
            twist_open: ft.twist_compliance_open as f32,
            twist_closed: ft.twist_compliance_closed as f32,
            _pad: 0.0,
            seg_compliance,
            polar: [lift, drag, 0, 0],
            ids: [
                ft.seg_start as u32,
                ft.seg_count as u32,
                u32::from(ft.alpha_mode == AlphaMode::Chord),
                0,
            ],
        });
        match groups.last_mut() {
            Some(g) if g.group == ft.group && g.last == j => g.last = j + 1,
            _ => {
                if groups.iter().any(|g| g.group == ft.group) {
                    return unsupported("a feather group whose feathers are not consecutive");
                }
                let rule = &f.groups[ft.group];
                groups.push(FeatherGroupPack {
                    body: ft.body,
                    set: ft.set,
                    group: ft.group,
                    first: j,
                    last: j + 1,
                    segments: ft.seg_count,
                    seg_first: ft.seg_start,
                    spread_offset: rule.offset,
                    spread_terms: rule.terms.clone(),
                });
            }
        }
        let g = groups.last().expect("pushed");
        if (g.body, g.set, g.segments) != (ft.body, ft.set, ft.seg_count) {
            return unsupported("a feather group mixing bodies, overlap sets or segment counts");
        }
        if ft.seg_start != g.seg_first + (j - g.first) * g.segments {
            return unsupported("a feather group whose vane segments are not consecutive");
        }
    }
    if words.len() > MAX_AERO_WORDS {
        return too_large("words of polar curves", words.len(), MAX_AERO_WORDS);
    }
    Ok(FlightPack {
        feathers,
        aero_words: words,
        groups,
        sets: (0..f.set_names.len())
            .map(|s| (f.set_inv_area[s], f.set_count[s] > 1))
            .collect(),
        n_segments: f.segment_count(),
        half_rho: 0.5 * aero.air_density,
        roles,
        config: config.clone(),
        time_constants: f.feathers.iter().map(|ft| ft.time_constant).collect(),
    })
}

impl FlightPack {
    /// Sets the feathers' per-step decay exp(−Δt/T_c) for time step `dt` (s).
    pub fn set_dt(&mut self, dt: f64) {
        for (f, &tc) in self.feathers.iter_mut().zip(&self.time_constants) {
            f.decay = (-dt / tc.max(1e-30)).exp() as f32;
        }
    }

    pub fn n_feathers(&self) -> usize {
        self.feathers.len()
    }

    /// 1 − arm_twist_fold_keep, arm_twist_fold_toward, elbow and wrist flipped.
    pub fn wingbeat_constants(&self) -> (f64, f64, bool, bool) {
        let c = &self.config;
        (
            1.0 - c.arm_twist_fold_keep,
            c.arm_twist_fold_toward,
            c.elbow_extended == Bound::Lower,
            c.wrist_extended == Bound::Lower,
        )
    }
}

/// The steps of a candidate wingbeat from `t0` to t1 = t_start + T (as the reference counts
/// them: round((t1 − t0)/Δt), at least 1) and its blend half-width t_b (s).
pub fn beat_steps(
    config: &WingbeatConfig,
    prev: Option<&WingbeatParams>,
    cur: &WingbeatParams,
    t0: f64,
    t_start: f64,
    dt: f64,
) -> (usize, f64) {
    use crate::wingbeat::params::DURATION;
    let t_cur = config.duration(cur[DURATION]);
    let t_b = prev.map_or(0.0, |p| {
        config.blend_fraction * t_cur.min(config.duration(p[DURATION]))
    });
    let steps = ((t_start + t_cur - t0) / dt).round().max(1.0) as usize;
    (steps, t_b)
}

/// One candidate's [`BEAT_STRIDE`] words: T, d1, d2, t_b, steps, u^u, u^d (its own wind
/// [`BEAT_WIND`](super::layout::BEAT_WIND) 0: set it after).
pub fn beat_words(beat: &Beat<f64>, t_b: f64, steps: usize, out: &mut [f32]) {
    out.fill(0.0);
    out[BEAT_DURATION] = beat.duration as f32;
    out[BEAT_D1] = beat.d1 as f32;
    out[BEAT_D2] = beat.d2 as f32;
    out[BEAT_BLEND] = t_b as f32;
    out[BEAT_STEPS] = steps as f32;
    for r in 0..N_ROLES {
        out[BEAT_UP + r] = beat.u_up[r] as f32;
        out[BEAT_DOWN + r] = beat.u_down[r] as f32;
    }
    debug_assert!(out.len() == BEAT_STRIDE);
}

/// The timeline: for half steps h = 0 ..= 2·`steps`, at absolute time t = t0 + h·Δt/2, the
/// wind and (with a previous wingbeat) its normalised targets, rates and upstroke flag at
/// τ = t − t_start. (The blend weight is evaluated per candidate on the device: t_b depends on
/// the candidate's duration.)
pub fn timeline_words(
    wind: &Wind<f64>,
    prev: Option<&Beat<f64>>,
    t0: f64,
    t_start: f64,
    dt: f64,
    steps: usize,
) -> Vec<f32> {
    timeline_words_with(Some(wind), prev, t0, t_start, dt, steps)
}

/// [`timeline_words`] where `wind` `None` writes −0.0 as the wind (the identity of f32
/// addition: the kernel's wind is then exactly each candidate's own, [`BEAT_WIND`](super::layout::BEAT_WIND)).
pub fn timeline_words_with(
    wind: Option<&Wind<f64>>,
    prev: Option<&Beat<f64>>,
    t0: f64,
    t_start: f64,
    dt: f64,
    steps: usize,
) -> Vec<f32> {
    let n = 2 * steps + 1;
    let mut out = vec![0f32; n * TIMELINE_STRIDE];
    for h in 0..n {
        let e = &mut out[h * TIMELINE_STRIDE..(h + 1) * TIMELINE_STRIDE];
        let t = t0 + h as f64 * 0.5 * dt;
        let w = match wind {
            Some(wind) => wind.velocity(t).map(|x| x as f32),
            None => nalgebra::Vector3::repeat(-0.0f32),
        };
        e[TIMELINE_WIND..TIMELINE_WIND + 3].copy_from_slice(&[w.x, w.y, w.z]);
        if let Some(p) = prev {
            let tau = t - t_start;
            let (nn, nd) = p.eval(tau);
            e[TIMELINE_PREV_UP] = if p.is_upstroke(tau) { 1.0 } else { 0.0 };
            for r in 0..N_ROLES {
                e[TIMELINE_PREV_N + r] = nn[r] as f32;
                e[TIMELINE_PREV_ND + r] = nd[r] as f32;
            }
        }
    }
    out
}

/// Compiles the flyer's `[aero]` and packs it ([`pack_flight`]).
pub fn pack_flyer(flyer: &Flyer) -> Result<FlightPack, PackError> {
    let spec = flyer.aero.as_ref().ok_or_else(|| {
        PackError::Unsupported(format!(
            "{}: no [aero] section (the GPU flight kernels need feathered aerodynamics)",
            flyer.model.name
        ))
    })?;
    let aero = spec
        .compile::<f64>(&flyer.model)
        .map_err(|e| PackError::Unsupported(format!("{}: {e}", flyer.model.name)))?;
    pack_flight(flyer, &aero)
}
