/* The arm for the model layers (included by plant_model.c and controller_model.c, one translation unit
   each): rk_native.c's step and what plant_fmu/model.py and plant_fmu/native.py compute around it. */
#include <math.h>
#include <string.h>

#include "rk_native.c"

typedef char tableau_fits_rk_native[RK_MAX_STAGES == MAX_STAGES && RK_MAX_TERMS == MAX_TERMS ? 1 : -1];

/* plant_fmu.model.ArmParameters.coefficients: eq. (18) -> H11, H22, H12, h, g11, g22. */
static void arm_coefficients(double m1, double m2, double l1, double l2, double lc1, double lc2, double I1,
                             double I2, double g, double c[6])
{
    (void)l2;
    c[0] = m1 * (lc1 * lc1) + m2 * (l1 * l1) + I1;
    c[1] = m2 * (lc2 * lc2) + I2;
    c[2] = m2 * l1 * lc2;
    c[3] = m2 * l1 * lc2;
    c[4] = -(m1 * lc1 + m2 * l1) * g;
    c[5] = -m2 * lc2 * g;
}

/* The tableau named `name` (plant_fmu.integrators.FIXED_STEP_METHODS), or NULL. */
static const rk_tableau *tableau_named(const char *name)
{
    for (int k = 0; k < N_TABLEAUS; k++)
        if (strcmp(TABLEAU_NAMES[k], name) == 0) return TABLEAUS[k];
    return NULL;
}

/* plant_fmu.native.NativeStep.make: the tableau scaled by h, substeps steps of h. */
static void rk_prepare(rk_method *m, const double c[6], const rk_tableau *t, double h, int substeps)
{
    memset(m, 0, sizeof *m);
    memcpy(m->arm, c, sizeof m->arm);
    m->stages = t->stages;
    m->weights = t->weights;
    m->substeps = substeps;
    for (int i = 0; i <= t->stages; i++) m->row_start[i] = t->row_start[i];
    for (int k = 0; k < t->row_start[t->stages]; k++) {
        m->column[k] = t->column[k];
        m->ha[k] = h * t->a[k];
    }
    for (int k = 0; k < t->weights; k++) {
        m->weight_column[k] = t->weight_column[k];
        m->hb[k] = h * t->b[k];
    }
}

/* plant_fmu.model.total_energy: kinetic plus potential, J (zero with both links horizontal). */
static inline double arm_energy(const double c[6], const double *x)
{
    double H12 = c[2] * cos(x[0] - x[2]);
    double kinetic = 0.5 * (c[0] * x[1] * x[1] + 2.0 * H12 * x[1] * x[3] + c[1] * x[3] * x[3]);
    return kinetic - c[4] * cos(x[0]) - c[5] * cos(x[2]);
}

/* Python's min(max(t, lb), ub). */
static double clipped(double t, double lb, double ub)
{
    double low = lb > t ? lb : t;
    return ub < low ? ub : low;
}
