//! Tessellation levels, the CPU mirror of the Vulkan spec's rules, and the per-draw bound.
//!
//! # Clamping and rounding (Vulkan spec, "Tessellator Spacing")
//! * `equal`: clamp to `[1, max]`, round up to an integer.
//! * `fractional_even`: clamp to `[2, max]`, round up to an even integer.
//! * `fractional_odd`: clamp to `[1, max − 1]` (the largest odd level when `max` is even), round up
//!   to an odd integer.
//! * An outer level `≤ 0` or NaN discards the patch (this is how the hull stage culls).
//! * Quads: if both clamped inner levels and all four clamped outer levels are exactly 1, the patch
//!   is one triangle pair. Otherwise an inner level of 1 counts as `1 + ε`: 2 segments under
//!   equal spacing, 3 under fractional odd. Triangles follow the same rule with one inner level.
//!
//! # What the CPU does with user-given levels
//! Scene levels are checked here before they reach the GPU ([`sanitize_level`]):
//! * NaN or infinite: an error naming the key.
//! * Below 1, including 0 and negatives: raised to 1 with a warning. (0 would silently discard
//!   every patch; culling is the hull stage's job, not the scene's.)
//! * Above `maxTessellationGenerationLevel`: lowered to it with a warning.
//! * Fractional values are kept: fractional spacings use them as they are, and equal spacing
//!   rounds them up as the spec says.
//!
//! # One draw's size (lavapipe defect)
//! On Mesa 22.3's lavapipe a draw whose tessellation yields 65,536 or more evaluation-shader
//! invocations runs about 10× slower, and beyond that corrupts geometry. Tessera bounds every
//! tessellated draw on every driver: a patch at rounded level `L` yields at most `(L + 1)²`
//! evaluation invocations (quads: `(L+1)²` exactly; triangles: fewer), so a draw holds at most
//! `⌊65,535 / (L + 1)²⌋` patches ([`patches_per_draw`]).

/// Tessellator spacing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Spacing {
    Equal,
    FractionalOdd,
    FractionalEven,
}

impl Spacing {
    pub const ALL: [Spacing; 3] = [Spacing::Equal, Spacing::FractionalOdd, Spacing::FractionalEven];

    /// The name used in scene files and shader variants.
    pub fn name(self) -> &'static str {
        match self {
            Spacing::Equal => "equal",
            Spacing::FractionalOdd => "fractional_odd",
            Spacing::FractionalEven => "fractional_even",
        }
    }
}

/// Patch domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Domain {
    /// Four control points, a bilinear patch.
    Quads,
    /// Three control points, barycentric.
    Triangles,
}

impl Domain {
    pub fn name(self) -> &'static str {
        match self {
            Domain::Quads => "quads",
            Domain::Triangles => "triangles",
        }
    }
    pub fn control_points(self) -> u32 {
        match self {
            Domain::Quads => 4,
            Domain::Triangles => 3,
        }
    }
}

/// Control points at the ends of the edge each outer level controls (same table as `patch.tesc`).
pub const EDGE_TABLE_QUADS: [[usize; 2]; 4] = [[0, 3], [0, 1], [1, 2], [3, 2]];
/// As [`EDGE_TABLE_QUADS`], for triangle patches.
pub const EDGE_TABLE_TRIANGLES: [[usize; 2]; 3] = [[1, 2], [0, 2], [0, 1]];

/// The level after the spec's clamping and rounding; `None` when an outer level this low
/// discards the patch (`≤ 0` or NaN). Use `is_outer = false` for inner levels, which are
/// clamped instead.
pub fn effective_level(level: f32, spacing: Spacing, max: u32, is_outer: bool) -> Option<u32> {
    if is_outer && (level.is_nan() || level <= 0.0) {
        return None;
    }
    let level = if level.is_nan() { 1.0 } else { level };
    let clamped = clamp_level(level, spacing, max);
    Some(round_level(clamped, spacing))
}

/// The spec's clamp for a spacing.
pub fn clamp_level(level: f32, spacing: Spacing, max: u32) -> f32 {
    let max = max.max(2) as f32;
    match spacing {
        Spacing::Equal => level.clamp(1.0, max),
        Spacing::FractionalEven => level.clamp(2.0, max),
        Spacing::FractionalOdd => level.clamp(1.0, largest_odd(max as u32) as f32),
    }
}

fn largest_odd(max: u32) -> u32 {
    if max % 2 == 1 {
        max
    } else {
        max - 1
    }
}

/// The spec's rounding of an already clamped level.
pub fn round_level(clamped: f32, spacing: Spacing) -> u32 {
    let up = clamped.ceil() as u32;
    match spacing {
        Spacing::Equal => up.max(1),
        Spacing::FractionalEven => up.max(2).div_ceil(2) * 2,
        Spacing::FractionalOdd => {
            if up % 2 == 1 {
                up
            } else {
                up + 1
            }
        }
    }
}

/// The rounded level an inner level of exactly 1 is treated as (`1 + ε`).
fn one_plus_epsilon(spacing: Spacing) -> u32 {
    match spacing {
        Spacing::Equal | Spacing::FractionalEven => 2,
        Spacing::FractionalOdd => 3,
    }
}

/// Triangles the tessellator makes from one quad patch with these levels (0 if discarded).
/// With rounded inner levels `m, n ≥ 2` and outer levels `o₀…o₃` it is
/// `2(m−2)(n−2) + 2(m−2) + 2(n−2) + o₀ + o₁ + o₂ + o₃` (VK-GL-CTS `vktTessellationUtil.cpp`).
pub fn quad_triangles(outer: [f32; 4], inner: [f32; 2], spacing: Spacing, max: u32) -> u64 {
    let mut o = [0u64; 4];
    for i in 0..4 {
        match effective_level(outer[i], spacing, max, true) {
            Some(l) => o[i] = l as u64,
            None => return 0,
        }
    }
    let ci = inner.map(|l| clamp_level(if l.is_nan() { 1.0 } else { l }, spacing, max));
    let co = outer.map(|l| clamp_level(l, spacing, max));
    if ci.iter().all(|&l| l == 1.0) && co.iter().all(|&l| l == 1.0) {
        return 2;
    }
    let [m, n] = ci.map(|l| {
        if l == 1.0 {
            one_plus_epsilon(spacing) as u64
        } else {
            round_level(l, spacing) as u64
        }
    });
    2 * (m - 2) * (n - 2) + 2 * (m - 2) + 2 * (n - 2) + o.iter().sum::<u64>()
}

/// Triangles the tessellator makes from one triangle patch (0 if discarded). For all levels
/// `N` this is `(3N² − (N mod 2)) / 2` (VK-GL-CTS); in general each concentric ring adds its band.
pub fn triangle_triangles(outer: [f32; 3], inner: f32, spacing: Spacing, max: u32) -> u64 {
    let mut o = [0u64; 3];
    for i in 0..3 {
        match effective_level(outer[i], spacing, max, true) {
            Some(l) => o[i] = l as u64,
            None => return 0,
        }
    }
    let ci = clamp_level(if inner.is_nan() { 1.0 } else { inner }, spacing, max);
    let co = outer.map(|l| clamp_level(l, spacing, max));
    if ci == 1.0 && co.iter().all(|&l| l == 1.0) {
        return 1;
    }
    let n = if ci == 1.0 {
        one_plus_epsilon(spacing) as u64
    } else {
        round_level(ci, spacing) as u64
    };
    // Outer band: each outer segment and each segment of the first inner ring makes a triangle.
    let mut s = n - 2;
    let mut total = o.iter().sum::<u64>() + 3 * s;
    while s >= 2 {
        let next = s - 2;
        total += 3 * (s + next);
        s = next;
    }
    if s == 1 {
        total += 1;
    }
    total
}

/// Upper bound on evaluation-shader invocations for one patch whose levels round to at most
/// `max_rounded`.
pub fn max_evaluations_per_patch(max_rounded: u32) -> u64 {
    (max_rounded as u64 + 1).pow(2)
}

/// The largest level a patch can reach under `spacing` when no level exceeds `cap`.
pub fn max_rounded_level(cap: f32, spacing: Spacing, max: u32) -> u32 {
    round_level(clamp_level(cap, spacing, max), spacing)
}

/// Patches one draw may hold so that it stays under `limit` evaluation invocations (at least 1).
pub fn patches_per_draw(max_rounded: u32, limit: u64) -> u32 {
    (limit / max_evaluations_per_patch(max_rounded)).clamp(1, u32::MAX as u64) as u32
}

/// Splits `patch_count` patches into `(first_patch, count)` draws of at most `per_draw`.
pub fn split_draws(patch_count: u32, per_draw: u32) -> Vec<(u32, u32)> {
    let per = per_draw.max(1);
    (0..patch_count.div_ceil(per))
        .map(|i| (i * per, per.min(patch_count - i * per)))
        .collect()
}

/// The default limit: one below lavapipe's 65,536 threshold.
pub const MAX_EVALUATIONS_PER_DRAW: u64 = 65_535;

/// Checks one level from a scene. Returns the value to use and a warning if it was changed.
pub fn sanitize_level(key: &str, value: f64, max: u32) -> Result<(f32, Option<String>), crate::Error> {
    if !value.is_finite() {
        return Err(crate::Error::InvalidLevel {
            key: key.into(),
            why: format!("{value} is not a finite level; use a number between 1 and {max}"),
        });
    }
    if value < 1.0 {
        return Ok((
            1.0,
            Some(format!(
                "{key} = {value} is below 1 and was raised to 1 (a level of 0 would discard every patch)"
            )),
        ));
    }
    if value > max as f64 {
        return Ok((
            max as f32,
            Some(format!(
                "{key} = {value} exceeds this device's maxTessellationGenerationLevel and was lowered to {max}"
            )),
        ));
    }
    Ok((value as f32, None))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_follows_the_spec() {
        assert_eq!(effective_level(3.2, Spacing::Equal, 64, true), Some(4));
        assert_eq!(effective_level(3.2, Spacing::FractionalEven, 64, true), Some(4));
        assert_eq!(effective_level(3.2, Spacing::FractionalOdd, 64, true), Some(5));
        assert_eq!(effective_level(5.0, Spacing::FractionalOdd, 64, true), Some(5));
        assert_eq!(effective_level(1.0, Spacing::FractionalEven, 64, true), Some(2));
        assert_eq!(effective_level(100.0, Spacing::Equal, 64, true), Some(64));
        assert_eq!(effective_level(100.0, Spacing::FractionalOdd, 64, true), Some(63));
        assert_eq!(effective_level(100.0, Spacing::FractionalEven, 64, true), Some(64));
        assert_eq!(effective_level(0.0, Spacing::Equal, 64, true), None);
        assert_eq!(effective_level(-3.0, Spacing::Equal, 64, true), None);
        assert_eq!(effective_level(f32::NAN, Spacing::Equal, 64, true), None);
        assert_eq!(effective_level(0.0, Spacing::Equal, 64, false), Some(1));
    }

    #[test]
    fn counts_match_cts_formulas() {
        // The lecture's paved-ground patch: level 19 everywhere gives 722 triangles.
        assert_eq!(quad_triangles([19.0; 4], [19.0; 2], Spacing::Equal, 64), 722);
        assert_eq!(quad_triangles([1.0; 4], [1.0; 2], Spacing::Equal, 64), 2);
        // Inner 1 with an outer above 1: inner becomes 1 + ε → 2 segments.
        assert_eq!(quad_triangles([1.0, 1.0, 1.0, 2.0], [1.0, 1.0], Spacing::Equal, 64), 5);
        assert_eq!(quad_triangles([0.0, 1.0, 1.0, 1.0], [4.0, 4.0], Spacing::Equal, 64), 0);
        for n in 1..=20u64 {
            let nf = n as f32;
            assert_eq!(
                triangle_triangles([nf; 3], nf, Spacing::Equal, 64),
                (3 * n * n - n % 2) / 2,
                "N = {n}"
            );
        }
    }

    #[test]
    fn draw_split_respects_the_bound() {
        // Level 64: 65² = 4225 evaluations a patch, so 15 patches a draw.
        assert_eq!(patches_per_draw(64, MAX_EVALUATIONS_PER_DRAW), 15);
        assert_eq!(patches_per_draw(19, MAX_EVALUATIONS_PER_DRAW), 163);
        assert_eq!(split_draws(16, 15), vec![(0, 15), (15, 1)]);
        assert_eq!(split_draws(30, 15), vec![(0, 15), (15, 15)]);
        assert_eq!(split_draws(0, 15), vec![]);
        for (l, s) in [
            (64.0, Spacing::FractionalOdd),
            (63.5, Spacing::FractionalEven),
            (7.2, Spacing::Equal),
        ] {
            let r = max_rounded_level(l, s, 64);
            let per = patches_per_draw(r, MAX_EVALUATIONS_PER_DRAW);
            assert!(per as u64 * max_evaluations_per_patch(r) <= MAX_EVALUATIONS_PER_DRAW);
        }
    }

    #[test]
    fn scene_levels_are_checked() {
        assert!(sanitize_level("t.outer[0]", f64::NAN, 64).is_err());
        assert!(sanitize_level("t.outer[0]", f64::INFINITY, 64).is_err());
        assert_eq!(sanitize_level("k", 0.0, 64).unwrap().0, 1.0);
        assert_eq!(sanitize_level("k", -5.0, 64).unwrap().0, 1.0);
        assert_eq!(sanitize_level("k", 500.0, 64).unwrap().0, 64.0);
        assert_eq!(sanitize_level("k", 7.5, 64).unwrap(), (7.5, None));
        assert!(sanitize_level("k", -5.0, 64).unwrap().1.unwrap().contains("k = -5"));
    }
}
