//! Camera and the per-frame view: world → view space → screen.
//!
//! View space: x right, y up, z forward. Screen: x right, y down, pixel centres at `i + 0.5`.
//! `sx = cx + f·x/z`, `sy = cy − f·y/z`, with `f = (width / 2) / tan(hfov / 2)`.

use glam::DVec3;

use crate::geom::{Aabb, Plane};

/// Where the eye is and where it looks. Angles in degrees: yaw 0 = +X, counterclockwise;
/// pitch positive looks up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: DVec3,
    pub yaw: f64,
    pub pitch: f64,
    /// Horizontal field of view.
    pub hfov: f64,
}

impl Camera {
    #[must_use]
    pub fn new(position: DVec3, yaw: f64, pitch: f64) -> Self {
        Self { position, yaw, pitch, hfov: 90.0 }
    }

    #[must_use]
    pub fn forward(&self) -> DVec3 {
        let (sy, cy) = self.yaw.to_radians().sin_cos();
        let (sp, cp) = self.pitch.to_radians().sin_cos();
        DVec3::new(cp * cy, cp * sy, sp)
    }

    #[must_use]
    pub fn right(&self) -> DVec3 {
        let (sy, cy) = self.yaw.to_radians().sin_cos();
        DVec3::new(sy, -cy, 0.0)
    }

    #[must_use]
    pub fn up(&self) -> DVec3 {
        self.right().cross(self.forward())
    }
}

/// Everything derived from a camera and a screen size for one frame.
#[derive(Clone, Copy, Debug)]
pub struct View {
    pub origin: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub forward: DVec3,
    pub width: usize,
    pub height: usize,
    pub focal: f64,
    pub cx: f64,
    pub cy: f64,
    /// Near clip distance along the view axis.
    pub near: f64,
    /// World-space frustum planes (left, right, top, bottom, near), normals pointing inside.
    pub frustum: [Plane; 5],
}

impl View {
    #[must_use]
    pub fn new(camera: &Camera, width: usize, height: usize, near: f64) -> Self {
        let forward = camera.forward();
        let right = camera.right();
        let up = camera.up();
        let hfov = camera.hfov.clamp(1.0, 179.0).to_radians();
        let focal = (width as f64 * 0.5) / (hfov * 0.5).tan();
        let cx = width as f64 * 0.5;
        let cy = height as f64 * 0.5;
        // Side planes through the eye, one pixel outside the screen edges (conservative).
        let hx = (cx + 1.0) / focal;
        let hy = (cy + 1.0) / focal;
        let o = camera.position;
        let mk = |n: DVec3| Plane::from_point_normal(o, n).unwrap_or(Plane::new(forward, forward.dot(o)));
        let frustum = [
            mk(right + forward * hx),  // left: points with x/z > -hx
            mk(-right + forward * hx), // right
            mk(-up + forward * hy),    // top
            mk(up + forward * hy),     // bottom
            Plane::new(forward, forward.dot(o) + near),
        ];
        Self { origin: o, right, up, forward, width, height, focal, cx, cy, near, frustum }
    }

    /// World point to view space.
    #[inline]
    #[must_use]
    pub fn to_view(&self, p: DVec3) -> DVec3 {
        let d = p - self.origin;
        DVec3::new(d.dot(self.right), d.dot(self.up), d.dot(self.forward))
    }

    /// View-space point (z > 0) to screen coordinates.
    #[inline]
    #[must_use]
    pub fn project(&self, v: DVec3) -> (f64, f64) {
        let iz = 1.0 / v.z;
        (self.cx + self.focal * v.x * iz, self.cy - self.focal * v.y * iz)
    }

    /// World-space direction of the ray through screen point `(sx, sy)`.
    #[inline]
    #[must_use]
    pub fn ray_direction(&self, sx: f64, sy: f64) -> DVec3 {
        self.forward + self.right * ((sx - self.cx) / self.focal) + self.up * ((self.cy - sy) / self.focal)
    }

    /// Screen-space inverse depth `w = 1/z = a·sx + b·sy + c` of a world plane, or `None` if
    /// the eye lies on the plane.
    #[must_use]
    pub fn inverse_depth_gradient(&self, plane: &Plane) -> Option<(f64, f64, f64)> {
        let n = DVec3::new(plane.normal.dot(self.right), plane.normal.dot(self.up), plane.normal.dot(self.forward));
        let d = plane.dist - plane.normal.dot(self.origin);
        if d == 0.0 {
            return None;
        }
        let f = self.focal;
        Some((n.x / (f * d), -n.y / (f * d), (n.z - n.x * self.cx / f + n.y * self.cy / f) / d))
    }

    /// Frustum test of a box against the planes still in `mask` (bit i = plane i).
    /// Returns `None` if the box is outside, else the planes it still straddles.
    #[inline]
    #[must_use]
    pub fn cull_box(&self, b: &Aabb, mask: u8) -> Option<u8> {
        let mut out = mask;
        for (i, p) in self.frustum.iter().enumerate() {
            let bit = 1u8 << i;
            if mask & bit == 0 {
                continue;
            }
            let n = p.normal;
            // The corner farthest along the normal and the nearest one.
            let far = DVec3::new(
                if n.x >= 0.0 { b.max.x } else { b.min.x },
                if n.y >= 0.0 { b.max.y } else { b.min.y },
                if n.z >= 0.0 { b.max.z } else { b.min.z },
            );
            if p.distance(far) < 0.0 {
                return None;
            }
            let near = DVec3::new(
                if n.x >= 0.0 { b.min.x } else { b.max.x },
                if n.y >= 0.0 { b.min.y } else { b.max.y },
                if n.z >= 0.0 { b.min.z } else { b.max.z },
            );
            if p.distance(near) >= 0.0 {
                out &= !bit;
            }
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_zero_looks_along_x_and_right_is_minus_y() {
        let c = Camera::new(DVec3::ZERO, 0.0, 0.0);
        assert!(c.forward().abs_diff_eq(DVec3::X, 1e-12));
        assert!(c.right().abs_diff_eq(-DVec3::Y, 1e-12));
        assert!(c.up().abs_diff_eq(DVec3::Z, 1e-12));
        let c = Camera::new(DVec3::ZERO, 90.0, 0.0);
        assert!(c.forward().abs_diff_eq(DVec3::Y, 1e-12));
    }

    #[test]
    fn inverse_depth_gradient_matches_projection() {
        let cam = Camera { position: DVec3::new(1.0, 2.0, 3.0), yaw: 30.0, pitch: -10.0, hfov: 90.0 };
        let view = View::new(&cam, 320, 200, 0.5);
        let plane =
            Plane::from_points(DVec3::new(50.0, 0.0, 0.0), DVec3::new(50.0, 10.0, 0.0), DVec3::new(50.0, 0.0, 10.0))
                .unwrap();
        let p = DVec3::new(50.0, 20.0, 7.0);
        let v = view.to_view(p);
        let (sx, sy) = view.project(v);
        let (a, b, c) = view.inverse_depth_gradient(&plane).unwrap();
        assert!(((a * sx + b * sy + c) - 1.0 / v.z).abs() < 1e-12);
    }
}
