//! Inertia tensors of primitive shapes (about the centre of mass, in the shape's axes) and the
//! physical-validity check of an inertia tensor.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::Shape;

/// Solid ellipsoid of mass `m` and semi-axes (a, b, c) along x, y, z:
/// Ixx = m(b² + c²)/5, Iyy = m(a² + c²)/5, Izz = m(a² + b²)/5.
pub fn ellipsoid(m: f64, radii: Vector3<f64>) -> Matrix3<f64> {
    let [a2, b2, c2] = [radii.x * radii.x, radii.y * radii.y, radii.z * radii.z];
    Matrix3::from_diagonal(&Vector3::new(b2 + c2, a2 + c2, a2 + b2)) * (m / 5.0)
}

/// Solid box of mass `m` and full edge lengths (x, y, z): Ixx = m(y² + z²)/12 etc.
pub fn cuboid(m: f64, size: Vector3<f64>) -> Matrix3<f64> {
    let [x2, y2, z2] = [size.x * size.x, size.y * size.y, size.z * size.z];
    Matrix3::from_diagonal(&Vector3::new(y2 + z2, x2 + z2, x2 + y2)) * (m / 12.0)
}

/// Solid capsule of mass `m` (uniform density): a cylinder of radius r and length h along body
/// axis `axis` (0 = x, 1 = y, 2 = z), closed by two hemispheres of radius r.
///
/// With volumes V_cyl = π r² h and V_caps = 4/3 π r³, the masses split m_c = m V_cyl / V,
/// m_s = m V_caps / V. Axial: I_a = m_c r²/2 + m_s 2r²/5. Transverse:
/// I_t = m_c (r²/4 + h²/12) + m_s (2r²/5 + h²/4 + 3hr/8) — each hemisphere's own 83/320 m r²
/// about its centre of mass (3r/8 from its flat face) plus the parallel-axis term to the capsule
/// centre, at h/2 + 3r/8.
pub fn capsule(m: f64, radius: f64, length: f64, axis: usize) -> Matrix3<f64> {
    let (r, h) = (radius, length);
    let v_cyl = h;
    let v_caps = 4.0 / 3.0 * r;
    // Common factor π r² dropped from both volumes.
    let (m_c, m_s) = (m * v_cyl / (v_cyl + v_caps), m * v_caps / (v_cyl + v_caps));
    let axial = m_c * r * r / 2.0 + m_s * 2.0 * r * r / 5.0;
    let transverse = m_c * (r * r / 4.0 + h * h / 12.0)
        + m_s * (2.0 * r * r / 5.0 + h * h / 4.0 + 3.0 * h * r / 8.0);
    let mut d = Vector3::repeat(transverse);
    d[axis.min(2)] = axial;
    Matrix3::from_diagonal(&d)
}

/// Inertia of a shape of mass `m` about its centre, in the body axes.
pub fn of_shape(m: f64, shape: &Shape) -> Matrix3<f64> {
    match *shape {
        Shape::Ellipsoid { radii } => ellipsoid(m, radii),
        Shape::Capsule {
            radius,
            length,
            axis,
        } => capsule(m, radius, length, axis),
        Shape::Box { size } => cuboid(m, size),
    }
}

/// Why an inertia tensor is not that of a physical body.
#[derive(Clone, Debug, PartialEq)]
pub enum InertiaProblem {
    /// Some entry is NaN or infinite.
    NotFinite,
    /// I ≠ Iᵀ (beyond round-off).
    NotSymmetric,
    /// A principal moment is ≤ 0 (principal moments in ascending order).
    NotPositiveDefinite { principal: [f64; 3] },
    /// The largest principal moment exceeds the sum of the other two (principal moments ascending).
    TriangleInequality { principal: [f64; 3] },
}

impl std::fmt::Display for InertiaProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InertiaProblem::NotFinite => write!(f, "inertia has a non-finite entry"),
            InertiaProblem::NotSymmetric => write!(f, "inertia is not symmetric"),
            InertiaProblem::NotPositiveDefinite { principal: p } => write!(
                f,
                "inertia is not positive definite: principal moments {}, {}, {}",
                p[0], p[1], p[2]
            ),
            InertiaProblem::TriangleInequality { principal: p } => write!(
                f,
                "inertia violates the triangle inequality: principal moments {}, {}, {} \
                 (the largest exceeds the sum of the other two)",
                p[0], p[1], p[2]
            ),
        }
    }
}

/// Checks that `i` is the inertia tensor of a physical body about its centre of mass: finite,
/// symmetric, positive definite, and with principal moments obeying I1 + I2 ≥ I3 (for every
/// ordering). Tolerances are relative to the trace (1e-9), so exact degenerate cases (a thin rod,
/// a flat plate: I1 + I2 = I3) pass.
pub fn check_inertia(i: &Matrix3<f64>) -> Result<(), InertiaProblem> {
    if i.iter().any(|x| !x.is_finite()) {
        return Err(InertiaProblem::NotFinite);
    }
    let scale = i
        .iter()
        .fold(0.0f64, |a, x| a.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    let tol = 1e-9 * scale;
    if (i / scale - i.transpose() / scale)
        .iter()
        .any(|x| x.abs() > 1e-9)
    {
        return Err(InertiaProblem::NotSymmetric);
    }
    // Normalised by the largest entry so that no intermediate overflows.
    let sym = (i / scale + i.transpose() / scale) * 0.5;
    let Some(eig) = SymmetricEigen::try_new(sym, f64::EPSILON, 10_000) else {
        return Err(InertiaProblem::NotFinite);
    };
    let mut p: Vec<f64> = eig.eigenvalues.iter().map(|x| x * scale).collect();
    p.sort_by(f64::total_cmp);
    let principal = [p[0], p[1], p[2]];
    if principal[0] <= 0.0 {
        return Err(InertiaProblem::NotPositiveDefinite { principal });
    }
    if principal[0] + principal[1] < principal[2] - tol {
        return Err(InertiaProblem::TriangleInequality { principal });
    }
    Ok(())
}

/// True when [`check_inertia`] accepts `i`.
pub fn is_physical_inertia(i: &Matrix3<f64>) -> bool {
    check_inertia(i).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ellipsoid_with_equal_radii_is_a_sphere() {
        let i = ellipsoid(3.0, Vector3::repeat(0.5));
        assert!((i - Matrix3::identity() * (0.4 * 3.0 * 0.25)).amax() < 1e-15);
    }

    #[test]
    fn capsule_of_zero_length_is_a_sphere() {
        for axis in 0..3 {
            let i = capsule(2.0, 0.3, 0.0, axis);
            assert!((i - Matrix3::identity() * (0.4 * 2.0 * 0.09)).amax() < 1e-15);
        }
    }

    #[test]
    fn long_thin_capsule_tends_to_a_rod() {
        // r → 0: I_t → m h²/12, I_a → 0.
        let (m, h) = (1.5, 2.0);
        let i = capsule(m, 1e-6, h, 2);
        assert_relative_eq!(i[(0, 0)], m * h * h / 12.0, max_relative = 1e-5);
        assert!(i[(2, 2)] < 1e-11);
    }

    #[test]
    fn capsule_matches_cylinder_plus_caps_by_parts() {
        // Integrate the capsule numerically along its axis as a stack of discs.
        let (m, r, h) = (0.7_f64, 0.05_f64, 0.2_f64);
        let n = 200_000;
        let total_len = h + 2.0 * r;
        let dz = total_len / n as f64;
        let (mut vol, mut ia, mut it) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let z = -total_len / 2.0 + (k as f64 + 0.5) * dz;
            let rho = if z.abs() <= h / 2.0 {
                r
            } else {
                let d = z.abs() - h / 2.0;
                (r * r - d * d).max(0.0).sqrt()
            };
            let dv = std::f64::consts::PI * rho * rho * dz;
            vol += dv;
            ia += dv * rho * rho / 2.0;
            it += dv * (rho * rho / 4.0 + z * z);
        }
        let i = capsule(m, r, h, 2);
        assert_relative_eq!(i[(2, 2)], m * ia / vol, max_relative = 1e-6);
        assert_relative_eq!(i[(0, 0)], m * it / vol, max_relative = 1e-6);
    }

    #[test]
    fn cube_box() {
        let i = cuboid(6.0, Vector3::repeat(1.0));
        assert!((i - Matrix3::identity()).amax() < 1e-15);
    }

    #[test]
    fn physical_inertia_checks() {
        assert!(is_physical_inertia(&Matrix3::identity()));
        // Flat plate: Izz = Ixx + Iyy exactly, allowed.
        assert!(is_physical_inertia(&cuboid(
            1.0,
            Vector3::new(1.0, 2.0, 0.0)
        )));
        assert_eq!(
            check_inertia(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0))),
            Err(InertiaProblem::TriangleInequality {
                principal: [1.0, 1.0, 3.0]
            })
        );
        assert!(matches!(
            check_inertia(&Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0))),
            Err(InertiaProblem::NotPositiveDefinite { .. })
        ));
        let mut a = Matrix3::identity();
        a[(0, 1)] = 0.1;
        assert_eq!(check_inertia(&a), Err(InertiaProblem::NotSymmetric));
        // Huge but finite entries: no overflow inside the eigen-decomposition.
        assert!(is_physical_inertia(&(Matrix3::identity() * 1e300)));
        a[(0, 0)] = f64::NAN;
        assert_eq!(check_inertia(&a), Err(InertiaProblem::NotFinite));
    }
}
