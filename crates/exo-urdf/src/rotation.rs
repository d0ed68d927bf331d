//! URDF's roll-pitch-yaw convention: R = Rz(yaw)·Ry(pitch)·Rx(roll), fixed axes.

use exo_core::{Matrix3, Vector3};

/// R = Rz(yaw)·Ry(pitch)·Rx(roll) for rpy = (roll, pitch, yaw), rad.
pub fn rpy_to_matrix(rpy: &Vector3<f64>) -> Matrix3<f64> {
    let (sr, cr) = rpy.x.sin_cos();
    let (sp, cp) = rpy.y.sin_cos();
    let (sy, cy) = rpy.z.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// (roll, pitch, yaw) with R = Rz(yaw)·Ry(pitch)·Rx(roll), pitch in [−π/2, π/2].
///
/// Robust at and near gimbal lock: yaw first, then roll and pitch from Rz(yaw)ᵀ·R, so that the
/// rebuilt matrix matches R to rounding even when yaw and roll are not separately determined.
pub fn matrix_to_rpy(rot: &Matrix3<f64>) -> Vector3<f64> {
    let yaw = rot.m21.atan2(rot.m11);
    let rest = rpy_to_matrix(&Vector3::new(0.0, 0.0, yaw)).transpose() * rot; // Ry(pitch)·Rx(roll)
    let pitch = (-rest.m31).atan2(rest.m11);
    let roll = (-rest.m23).atan2(rest.m22);
    Vector3::new(roll, pitch, yaw)
}

/// Rotation by `angle` (rad) about the unit vector `axis` (Rodrigues' formula).
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = Matrix3::new(0.0, -axis.z, axis.y, axis.z, 0.0, -axis.x, -axis.y, axis.x, 0.0);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trips_also_at_gimbal_lock() {
        for rpy in [
            Vector3::new(0.3, -0.4, 2.5),
            Vector3::new(0.3, core::f64::consts::FRAC_PI_2, -0.2),
            Vector3::new(1.0, -core::f64::consts::FRAC_PI_2, 0.5),
        ] {
            let r = rpy_to_matrix(&rpy);
            assert!((rpy_to_matrix(&matrix_to_rpy(&r)) - r).amax() < 1e-15);
        }
    }

    #[test]
    fn axis_angle_is_the_rpy_rotation_about_a_frame_axis() {
        let z = Vector3::new(0.0, 0.0, 1.0);
        let r = axis_angle(&z, 0.7) - rpy_to_matrix(&Vector3::new(0.0, 0.0, 0.7));
        assert!(r.amax() < 1e-15);
    }
}
