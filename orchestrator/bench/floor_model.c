/* A do-nothing model layer (model.h) with an FMU's variables: the floor of the standalone co-simulation's
   benchmark (orchestrator/bench/standalone.py). The same glue and variables as the real model; each step
   leaves every value as it is. */
#include "model.h"

struct model {
    struct {
        values v;
    } state;
};

size_t model_size(void) { return sizeof(model); }
values *model_values(model *m) { return &m->state.v; }
void model_reset(model *m) { start_values(&m->state.v); }
void model_values_changed(model *m) { (void)m; }
int model_initialize(model *m, const model_log *log) { (void)m; (void)log; return MODEL_OK; }
int model_step(model *m, double t, double h, const model_log *log) { (void)m; (void)t; (void)h; (void)log; return MODEL_OK; }
int model_restored(model *m, const model_log *log) { (void)m; (void)log; return MODEL_OK; }

void *model_state(model *m, size_t *size)
{
    *size = sizeof m->state;
    return &m->state;
}
