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
