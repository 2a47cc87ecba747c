/* The plant's fixed-step Runge-Kutta step in C: plant_fmu/native.py loads it through ctypes.

   The same arithmetic, in the same order, as plant_fmu/integrators.py's unrolled Python step
   (ButcherTableau.compiled_step) and plant_fmu/model.py's acceleration_law (arm_model.h), so that the
   trajectory is bit-identical (tests/core/test_native.py): the stage sums are added left to right
   over the nonzero tableau entries, with the coefficients h * a_ij computed by Python and
   passed in; sin and cos are the C library's, which Python's math module calls too.
   Build without -ffast-math and with -ffp-contract=off (no fused multiply-add):
   orchestrator/build.py does. twolink build bundles the library into the plant FMU; without
   it (no compiler, another platform) the pure-Python step runs. */
#include <math.h>

#include "arm_model.h"

#define MAX_STAGES 16                /* native.MAX_STAGES */
#define MAX_TERMS 128                /* native.MAX_TERMS */

typedef struct {
    double arm[6];               /* H11, H22, H12, h, g11, g22 (plant_fmu.model.ArmCoefficients) */
    int stages;
    int row_start[MAX_STAGES + 1];  /* stage i's terms: row_start[i] .. row_start[i + 1] - 1 */
    int column[MAX_TERMS];
    double ha[MAX_TERMS];        /* h * a_ij */
    int weights;
    int weight_column[MAX_STAGES];
    double hb[MAX_STAGES];       /* h * b_j */
    int substeps;
} rk_method;

int twolink_rk_limits(int *stages, int *terms)
{
    *stages = MAX_STAGES;
    *terms = MAX_TERMS;
    return (int)sizeof(rk_method);
}

/* x = [q1, q1dot, q2, q2dot], advanced in place over substeps steps of h with the torque held.
   Returns 1 if the new state is finite, 0 if not (x is then left as it was). */
int twolink_rk_step(const rk_method *m, double tau1, double tau2, double *x)
{
    double v1[MAX_STAGES], v2[MAX_STAGES], a1[MAX_STAGES], a2[MAX_STAGES];
    double q1 = x[0], w1 = x[1], q2 = x[2], w2 = x[3];
    for (int n = 0; n < m->substeps; n++) {
        for (int i = 0; i < m->stages; i++) {
            double s1 = w1, s2 = w2, p1 = q1, p2 = q2;
            for (int k = m->row_start[i]; k < m->row_start[i + 1]; k++)
                s1 = s1 + m->ha[k] * a1[m->column[k]];
            for (int k = m->row_start[i]; k < m->row_start[i + 1]; k++)
                s2 = s2 + m->ha[k] * a2[m->column[k]];
            v1[i] = s1;
            v2[i] = s2;
            for (int k = m->row_start[i]; k < m->row_start[i + 1]; k++)
                p1 = p1 + m->ha[k] * v1[m->column[k]];
            for (int k = m->row_start[i]; k < m->row_start[i + 1]; k++)
                p2 = p2 + m->ha[k] * v2[m->column[k]];
            arm_acceleration(m->arm, p1, s1, p2, s2, tau1, tau2, &a1[i], &a2[i]);
        }
        double n1 = q1, n2 = w1, n3 = q2, n4 = w2;
        for (int k = 0; k < m->weights; k++) n1 = n1 + m->hb[k] * v1[m->weight_column[k]];
        for (int k = 0; k < m->weights; k++) n2 = n2 + m->hb[k] * a1[m->weight_column[k]];
        for (int k = 0; k < m->weights; k++) n3 = n3 + m->hb[k] * v2[m->weight_column[k]];
        for (int k = 0; k < m->weights; k++) n4 = n4 + m->hb[k] * a2[m->weight_column[k]];
        q1 = n1; w1 = n2; q2 = n3; w2 = n4;
    }
    if (!(isfinite(q1) && isfinite(w1) && isfinite(q2) && isfinite(w2)))
        return 0;
    x[0] = q1; x[1] = w1; x[2] = q2; x[3] = w2;
    return 1;
}
