/* The plant's integrator for the model layers (included by plant_model.c and controller_model.c, one translation
   unit each): rk_native.c's step (with the arm's equations, arm_model.h) and what plant_fmu/native.py prepares
   around it. */
#include <math.h>
#include <string.h>

#include "rk_native.c"

typedef char tableau_fits_rk_native[RK_MAX_STAGES == MAX_STAGES && RK_MAX_TERMS == MAX_TERMS ? 1 : -1];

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

/* Python's min(max(t, lb), ub). */
static double clipped(double t, double lb, double ub)
{
    double low = lb > t ? lb : t;
    return ub < low ? ub : low;
}
