//! Every tolerance the engine uses, in one place with its reason. There is one policy for
//! geometry: a point within [`PLANE_EPSILON`] of a plane or line is *on* it; the others are
//! deliberate widenings of it for one job each (vis keeps more, collision stops short, plane
//! merging joins what a map author meant as one plane).

/// The one epsilon policy: a point within this distance (map units) of a plane or line is *on* it.
///
/// 1/65536 is Doom's fixed-point resolution, far coarser than the f64 rounding of any split point
/// we compute (~1e-11 at |x| = 32768) and far finer than anything an author can draw, so exact
/// intersection points always classify as "on" and distinct features never merge. Where it fails
/// (features closer than this, coordinates beyond ~1e9) is exercised by the stress maps.
pub const PLANE_EPSILON: f64 = 1.0 / 65536.0;

/// Map planes whose normals differ by at most this (per component) and whose distances differ by
/// at most [`PLANE_DIST_EPSILON`] are one plane: brush sides an author placed "on the same
/// plane" with text-file rounding share it, so the BSP does not split between them.
pub const PLANE_NORMAL_EPSILON: f64 = 1e-6;
/// See [`PLANE_NORMAL_EPSILON`].
pub const PLANE_DIST_EPSILON: f64 = 1e-4;

/// Distance (map units) within which vis clipping keeps a point on the kept side.
pub const VIS_EPSILON: f64 = 1.0 / 128.0;

/// "Some part strictly in front": the strict tests that drop measure-zero passages (a portal
/// lying in the plane of the one before it) use this much smaller margin, so that only grazing
/// lines are lost, never a line of positive measure.
pub const FOLLOW_EPSILON: f64 = 1.0e-6;

/// Traces stop this far (map units) in front of the surface they hit, so the box never rests
/// exactly on a plane and the next move starts cleanly outside.
pub const SURFACE_EPSILON: f64 = 1.0 / 32.0;
