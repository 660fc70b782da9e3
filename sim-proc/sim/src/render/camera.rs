//! Hood-camera geometry: where the camera sits on the car and how world points
//! land on the image. The renderer and the tests share this code, so a test can
//! project a lane-marking point and look at the pixel the GPU drew there.

use nalgebra::{Matrix4, Point3, Rotation3, Vector3, Vector4};

/// Pose of the vehicle in the world: x east, y north, z up (metres), yaw in
/// radians counter-clockwise from +x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehiclePose {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub yaw: f64,
}

impl VehiclePose {
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, z: 0.0, yaw }
    }
}

/// Mounting and optics of the hood camera. Defaults follow the thesis setup
/// (fig. 3.6): on the hood, pitched down so the road fills the lower part of
/// the frame, with CARLA's default 90° horizontal field of view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraParams {
    /// Metres ahead of the vehicle origin (the centre of the car).
    pub forward: f64,
    /// Metres above the vehicle origin (which sits on the ground).
    pub height: f64,
    /// Downward pitch in radians (positive looks down).
    pub pitch: f64,
    /// Horizontal field of view in radians.
    pub hfov: f64,
    /// Near plane in metres (the far plane is at infinity: reversed-Z).
    pub near: f64,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self { forward: 1.6, height: 1.5, pitch: 8f64.to_radians(), hfov: 90f64.to_radians(), near: 0.1 }
    }
}

/// A camera ready to project: eye, orientation and image size.
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    pub eye: Point3<f64>,
    view: Matrix4<f64>,
    proj: Matrix4<f64>,
    width: u32,
    height: u32,
}

impl Camera {
    /// The hood camera of a vehicle at `pose`, for a `width` x `height` image.
    pub fn hood(pose: &VehiclePose, params: &CameraParams, width: u32, height: u32) -> Self {
        let (s, c) = pose.yaw.sin_cos();
        let eye = Point3::new(pose.x + c * params.forward, pose.y + s * params.forward, pose.z + params.height);
        let (sp, cp) = params.pitch.sin_cos();
        let dir = Vector3::new(c * cp, s * cp, -sp);
        let view = Self::look_dir(&eye, &dir);
        let aspect = width as f64 / height as f64;
        let sx = 1.0 / (params.hfov * 0.5).tan();
        let sy = sx * aspect;
        // Reversed-Z, infinite far plane: depth = near / distance, so 1 at the
        // near plane and towards 0 at the horizon; keeps lane markings a few
        // centimetres above the asphalt free of z-fighting far away.
        #[rustfmt::skip]
        let proj = Matrix4::new(
            sx,  0.0, 0.0,  0.0,
            0.0, sy,  0.0,  0.0,
            0.0, 0.0, 0.0,  params.near,
            0.0, 0.0, -1.0, 0.0,
        );
        Self { eye, view, proj, width, height }
    }

    /// Right-handed view matrix looking along `dir` with +z as up.
    fn look_dir(eye: &Point3<f64>, dir: &Vector3<f64>) -> Matrix4<f64> {
        let rot = Rotation3::look_at_rh(dir, &Vector3::z());
        let t = rot * eye.coords;
        let mut m = rot.to_homogeneous();
        m[(0, 3)] = -t.x;
        m[(1, 3)] = -t.y;
        m[(2, 3)] = -t.z;
        m
    }

    /// World -> clip space, as uploaded to the shader.
    pub fn view_proj(&self) -> Matrix4<f64> {
        self.proj * self.view
    }

    /// Pixel coordinates (column, row from the top; continuous, pixel centres
    /// at +0.5) of a world point, or `None` if it is behind the camera or
    /// outside the image.
    pub fn project(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        let clip = self.view_proj() * Vector4::new(p.x, p.y, p.z, 1.0);
        if clip.w <= 1e-9 {
            return None;
        }
        let nx = clip.x / clip.w;
        let ny = clip.y / clip.w;
        let px = (nx + 1.0) * 0.5 * self.width as f64;
        let py = (1.0 - ny) * 0.5 * self.height as f64;
        let inside = (0.0..self.width as f64).contains(&px) && (0.0..self.height as f64).contains(&py);
        inside.then_some((px, py))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_straight_ahead_on_the_axis_projects_to_the_centre_column() {
        let pose = VehiclePose::new(10.0, -5.0, 1.0);
        let cam = Camera::hood(&pose, &CameraParams::default(), 500, 350);
        let (s, c) = pose.yaw.sin_cos();
        let ahead = Point3::new(pose.x + 8.0 * c, pose.y + 8.0 * s, 0.0);
        let (px, py) = cam.project(&ahead).expect("visible");
        assert!((px - 250.0).abs() < 1e-6, "px {px}");
        assert!(py > 175.0, "ground ahead is below the centre row: {py}");
        // A point to the left (CCW of heading) lands left of the centre.
        let left = Point3::new(ahead.x - 3.0 * s, ahead.y + 3.0 * c, 0.0);
        assert!(cam.project(&left).expect("visible").0 < 250.0);
    }

    #[test]
    fn horizontal_field_of_view_is_the_configured_one() {
        let params = CameraParams { pitch: 0.0, ..CameraParams::default() };
        let pose = VehiclePose::new(0.0, 0.0, 0.0);
        let cam = Camera::hood(&pose, &params, 500, 350);
        // 44° right of the axis at eye height is just inside, 46° just outside.
        let eye = cam.eye;
        let at = |deg: f64| {
            let a = -deg.to_radians();
            Point3::new(eye.x + 10.0 * a.cos(), eye.y + 10.0 * a.sin(), eye.z)
        };
        assert!(cam.project(&at(44.0)).is_some());
        assert!(cam.project(&at(46.0)).is_none());
        assert!(cam.project(&Point3::new(eye.x - 5.0, eye.y, eye.z)).is_none(), "behind");
    }
}
