//! Boxes and spheres, and the two tests the planner needs: how deep a sphere enters a box, and
//! whether two boxes overlap (the separating-axis test over their 15 axes).

use nalgebra::{Isometry3, Point3, Vector3};

/// An oriented box: its centre's pose and its half extents.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obb {
    pub pose: Isometry3<f64>,
    pub half: Vector3<f64>,
}

impl Obb {
    pub fn new(pose: Isometry3<f64>, half: Vector3<f64>) -> Self {
        Obb { pose, half }
    }
    /// The box grown by `m` on every side.
    pub fn inflated(&self, m: f64) -> Obb {
        Obb {
            pose: self.pose,
            half: self.half.add_scalar(m),
        }
    }
    /// The radius of the sphere about its centre that holds it.
    pub fn radius(&self) -> f64 {
        self.half.norm()
    }
    pub fn centre(&self) -> Point3<f64> {
        Point3::from(self.pose.translation.vector)
    }
    /// How far a sphere enters the box: its radius less the distance from its centre to the
    /// box (positive: they overlap).
    pub fn sphere_depth(&self, c: &Point3<f64>, r: f64) -> f64 {
        let p = self.pose.inverse_transform_point(c);
        let q = Vector3::new(
            p.x.clamp(-self.half.x, self.half.x),
            p.y.clamp(-self.half.y, self.half.y),
            p.z.clamp(-self.half.z, self.half.z),
        );
        r - (p.coords - q).norm()
    }
    /// Whether the boxes overlap by more than `tol` along every separating axis (boxes that
    /// touch, as a block resting on a table, do not).
    pub fn overlaps(&self, o: &Obb, tol: f64) -> bool {
        let d = o.centre() - self.centre();
        if d.norm() > self.radius() + o.radius() {
            return false;
        }
        let ra = self.pose.rotation.to_rotation_matrix();
        let rb = o.pose.rotation.to_rotation_matrix();
        let a = [
            ra.matrix().column(0),
            ra.matrix().column(1),
            ra.matrix().column(2),
        ];
        let b = [
            rb.matrix().column(0),
            rb.matrix().column(1),
            rb.matrix().column(2),
        ];
        let mut axes: Vec<Vector3<f64>> = Vec::with_capacity(15);
        axes.extend(a.iter().map(|v| v.into_owned()));
        axes.extend(b.iter().map(|v| v.into_owned()));
        for u in &a {
            for v in &b {
                let c = u.cross(v);
                let n = c.norm();
                if n > 1e-9 {
                    axes.push(c / n);
                }
            }
        }
        for l in &axes {
            let pa: f64 = (0..3).map(|k| self.half[k] * a[k].dot(l).abs()).sum();
            let pb: f64 = (0..3).map(|k| o.half[k] * b[k].dot(l).abs()).sum();
            if d.dot(l).abs() >= pa + pb - tol {
                return false;
            }
        }
        true
    }
}

/// A sphere in some frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub centre: Point3<f64>,
    pub radius: f64,
}

/// The distance from a point to the segment `pq`.
pub fn point_segment(c: &Point3<f64>, p: &Point3<f64>, q: &Point3<f64>) -> f64 {
    let d = q - p;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 {
        ((c - p).dot(&d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (c - (p + d * t)).norm()
}

/// The distance between the segments `p1q1` and `p2q2` (the closest points by clamped
/// parameters, as in Ericson's Real-Time Collision Detection, 5.1.9).
pub fn segment_segment(
    p1: &Point3<f64>,
    q1: &Point3<f64>,
    p2: &Point3<f64>,
    q2: &Point3<f64>,
) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let eps = 1e-12;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > eps {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}
