//! The Lyapunov functions of section 3: V1 (altitude) and V3 (pitch) of eq. 5 with their time
//! derivatives, and the quadratic `V = X^T P X` of section 3.3 for the horizontal loop.

use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};

use super::gains::LoopGains;

/// `ln cosh(x)`, without overflow for large |x|.
pub fn ln_cosh(x: f64) -> f64 {
    let a = x.abs();
    a + (-2.0 * a).exp().ln_1p() - std::f64::consts::LN_2
}

/// `K4 ln cosh(K3/K4 e) + edot^2 / 2`: V1 of eq. 5 with the z gains, V3 with the theta gains.
pub fn v_tanh_loop(g: &LoopGains, e: f64, edot: f64) -> f64 {
    g.k4 * ln_cosh(g.k3 / g.k4 * e) + 0.5 * edot * edot
}

/// Time derivative of [`v_tanh_loop`] along the actual motion:
/// `K3 edot tanh(K3/K4 e) + edot eddot`, where `eddot` is the actual second derivative of the error.
/// Under the control laws of eqs. 7-8 and 12-13 with no bound active this equals
/// `-K1 edot tanh(K1/K2 edot) <= 0` (the equations after 10, and 14).
pub fn v_tanh_loop_dot(g: &LoopGains, e: f64, edot: f64, eddot: f64) -> f64 {
    g.k3 * edot * (g.k3 / g.k4 * e).tanh() + edot * eddot
}

/// The linearised horizontal error dynamics of section 3.3:
/// `A = [[0, 1], [-Kx3 Kx4, -Kx2 (Kx1 + Kx3)]]`.
pub fn x_error_matrix(g: &LoopGains) -> Matrix2<f64> {
    Matrix2::new(0.0, 1.0, -g.k3 * g.k4, -g.k2 * (g.k1 + g.k3))
}

/// Solves Lyapunov's equation `A^T P + P A = -I` for a 2x2 `A` by vectorisation
/// (`(I kron A^T + A^T kron I) vec(P) = -vec(I)`). `None` if A has eigenvalues that sum to zero
/// (the equation is then singular).
pub fn solve_lyapunov(a: &Matrix2<f64>) -> Option<Matrix2<f64>> {
    let at = a.transpose();
    let i2 = Matrix2::<f64>::identity();
    let mut m = Matrix4::<f64>::zeros();
    for r in 0..2 {
        for c in 0..2 {
            // Block (r, c) of I kron A^T is I[r][c] A^T; of A^T kron I it is A^T[r][c] I.
            let block = at * i2[(r, c)] + i2 * at[(r, c)];
            m.fixed_view_mut::<2, 2>(2 * r, 2 * c).copy_from(&block);
        }
    }
    // vec() stacks columns: vec(P) = [p00, p10, p01, p11].
    let rhs = -Vector4::new(1.0, 0.0, 0.0, 1.0);
    let v = m.lu().solve(&rhs)?;
    let p = Matrix2::new(v[0], v[2], v[1], v[3]);
    Some((p + p.transpose()) * 0.5)
}

/// `V = X^T P X` with `X = [ex, exdot]`.
pub fn v_x(p: &Matrix2<f64>, ex: f64, exdot: f64) -> f64 {
    let x = Vector2::new(ex, exdot);
    (x.transpose() * p * x)[(0, 0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_solution_satisfies_the_equation_and_is_positive_definite() {
        let g = LoopGains {
            k1: 1.5,
            k2: 1.0,
            k3: 0.57,
            k4: 1.9,
        };
        let a = x_error_matrix(&g);
        let p = solve_lyapunov(&a).unwrap();
        let residual = a.transpose() * p + p * a + Matrix2::identity();
        assert!(residual.norm() < 1e-12, "{residual}");
        assert!(p[(0, 0)] > 0.0 && p.determinant() > 0.0);
    }

    #[test]
    fn ln_cosh_is_stable() {
        assert!((ln_cosh(0.3) - 0.3f64.cosh().ln()).abs() < 1e-15);
        assert!((ln_cosh(1000.0) - (1000.0 - std::f64::consts::LN_2)).abs() < 1e-9);
    }
}
