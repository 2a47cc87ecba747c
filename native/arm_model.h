/* The two-link arm of eq. (17)-(18), once in C: plant_fmu/model.py's functions, in the same order of operations
   (the compiled steps give the Python steps' bits: build with -ffp-contract=off, without -ffast-math).

   Used by the plant's integrator (rk_native.c), the controller's linearization (step_native.c) and both
   standalone FMUs' model layers (rk_setup.c). The coefficients are an array of six doubles in
   plant_fmu.model.ArmCoefficients' order: H11, H22, H12, h, g11, g22 (ARM_H11 ... ARM_G22). */
#ifndef ARM_MODEL_H
#define ARM_MODEL_H

#include <math.h>

enum arm_coefficient { ARM_H11, ARM_H22, ARM_H12, ARM_H, ARM_G11, ARM_G22, ARM_COEFFICIENTS };

/* plant_fmu.model.ArmParameters.coefficients: eq. (18). l2 enters no coefficient. */
static inline void arm_coefficients(double m1, double m2, double l1, double l2, double lc1, double lc2, double I1,
                                    double I2, double g, double c[ARM_COEFFICIENTS])
{
    (void)l2;
    c[ARM_H11] = m1 * (lc1 * lc1) + m2 * (l1 * l1) + I1;
    c[ARM_H22] = m2 * (lc2 * lc2) + I2;
    c[ARM_H12] = m2 * l1 * lc2;
    c[ARM_H] = m2 * l1 * lc2;
    c[ARM_G11] = -(m1 * lc1 + m2 * l1) * g;
    c[ARM_G22] = -m2 * lc2 * g;
}

/* plant_fmu.model.acceleration_law's qdd: eq. (17) solved for the accelerations. */
static inline void arm_acceleration(const double *c, double q1, double qd1, double q2, double qd2, double tau1,
                                    double tau2, double *a1, double *a2)
{
    double d = q1 - q2;
    double s = c[ARM_H] * sin(d);
    double m12 = c[ARM_H12] * cos(d);
    double r1 = tau1 - s * qd2 * qd2 - c[ARM_G11] * sin(q1);
    double r2 = tau2 + s * qd1 * qd1 - c[ARM_G22] * sin(q2);
    double inv_det = 1.0 / (c[ARM_H11] * c[ARM_H22] - m12 * m12);
    *a1 = (c[ARM_H22] * r1 - m12 * r2) * inv_det;
    *a2 = (c[ARM_H11] * r2 - m12 * r1) * inv_det;
}

/* plant_fmu.model.linearizing_law's terms: beta(x) = H(q), alpha(x) = C(q, qd) qd + g(q) of the feedback
   linearization (21), x = [q1, q1dot, q2, q2dot]. */
static inline void arm_linearizing_terms(const double *c, const double *x, double beta[2][2], double alpha[2])
{
    double m12 = c[ARM_H12] * cos(x[0] - x[2]);
    double s = c[ARM_H] * sin(x[0] - x[2]);
    beta[0][0] = c[ARM_H11]; beta[0][1] = m12; beta[1][0] = m12; beta[1][1] = c[ARM_H22];
    alpha[0] = s * x[3] * x[3] + c[ARM_G11] * sin(x[0]);
    alpha[1] = -s * x[1] * x[1] + c[ARM_G22] * sin(x[2]);
}

/* plant_fmu.model.total_energy: kinetic plus potential, J (zero with both links horizontal). */
static inline double arm_energy(const double *c, const double *x)
{
    double H12 = c[ARM_H12] * cos(x[0] - x[2]);
    double kinetic = 0.5 * (c[ARM_H11] * x[1] * x[1] + 2.0 * H12 * x[1] * x[3] + c[ARM_H22] * x[3] * x[3]);
    return kinetic - c[ARM_G11] * cos(x[0]) - c[ARM_G22] * cos(x[2]);
}

#endif
