/* A standalone model layer with one more export, for the tests of forged states (tests/fmu/test_fmu_state.py):
 * twolink_state_layout writes, as JSON, where each field of the state block (model_state) lies, so that a test
 * can edit one field of a serialized state and recompute its checksum. Built by build_model in place of the
 * model's source with -DLAYOUT_OF_CONTROLLER or -DLAYOUT_OF_PLANT; not part of any shipped FMU. */
#include <stddef.h>
#include <stdio.h>

#ifdef LAYOUT_OF_CONTROLLER
#include "controller_model.c"
#define FIELDS(F) F(previous_moves, "d") F(last_tau, "d") F(next_sample, "d") F(reported, "s") F(active, "i") \
    F(n_active, "i") F(initialized, "i")
#else
#include "plant_model.c"
#define FIELDS(F) F(x, "d") F(tau_applied, "d") F(initialized, "i") F(last_step_refused, "i")
#endif

#define FIELD(NAME, TYPE)                                                                                   \
    used += (size_t)snprintf(out + used, used < size ? size - used : 0, "\"%s\": [%zu, \"%s\", %zu], ", #NAME, \
                             offsetof(model, state.NAME), TYPE, sizeof(((model *)0)->state.NAME));

__attribute__((visibility("default"))) void twolink_state_layout(char *out, size_t size)
{
    static const char *const letters = "dibs";
    static const size_t item[] = {sizeof(double), sizeof(int), sizeof(int), STRING_SIZE};
    const size_t array[] = {offsetof(model, state.v.r), offsetof(model, state.v.i), offsetof(model, state.v.b),
                            offsetof(model, state.v.s)};
    size_t used = (size_t)snprintf(out, size, "{\"size\": %zu, \"fields\": {", sizeof(((model *)0)->state));
    FIELDS(FIELD)
    used += (size_t)snprintf(out + used, used < size ? size - used : 0, "\"given\": [%zu, \"u\", %d]}, "
                             "\"variables\": {", offsetof(model, state.v.given), N_VARIABLES);
    for (int k = 0; k < N_VARIABLES; k++) {
        const variable_info *v = &VARIABLES[k];
        used += (size_t)snprintf(out + used, used < size ? size - used : 0, "%s\"%s\": [%zu, \"%c\", %zu]",
                                 k ? ", " : "", v->name, array[v->type] + v->slot * item[v->type],
                                 letters[v->type], item[v->type]);
    }
    snprintf(out + used, used < size ? size - used : 0, "}}");
}
