/* The model layer's interface: what an FMI glue (fmi2_glue.c; an FMI 3.0 glue alike) calls.

   Each standalone FMU has one model layer (plant_model.c, controller_model.c) that knows nothing of FMI:
   an instance struct holding the variables' values (generated.h's `values`, indexed by value reference
   through VARIABLES), its internal state and what it derives from the parameters. No mutable globals.
   The instance's mutable part (values and internal state) is one contiguous block of plain data
   (model_state): an FMU state is a copy of it. */
#ifndef MODEL_H
#define MODEL_H

#include <stddef.h>

enum variable_type { TYPE_REAL, TYPE_INTEGER, TYPE_BOOLEAN, TYPE_STRING };
enum causality { CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT };

typedef struct {
    const char *name;
    int type;       /* variable_type */
    int slot;       /* index in values' array of that type */
    int causality;
} variable_info;

/* How a model call ended; the glue maps these onto its FMI status. */
enum model_status { MODEL_OK, MODEL_WARNING, MODEL_DISCARD, MODEL_ERROR };

/* The glue's logger: the model reports through it (status: model_status). */
typedef struct {
    void (*write)(void *context, int status, const char *message);
    void *context;
} model_log;

/* A Runge-Kutta tableau (generated.h holds plant_fmu.integrators' FIXED_STEP_METHODS), as rk_native.c's
   rk_method takes it before the scaling by h (its MAX_STAGES, MAX_TERMS). */
#define RK_MAX_STAGES 16
#define RK_MAX_TERMS 128
typedef struct {
    int stages;
    int row_start[RK_MAX_STAGES + 1];
    int column[RK_MAX_TERMS];
    double a[RK_MAX_TERMS];
    int weights;
    int weight_column[RK_MAX_STAGES];
    double b[RK_MAX_STAGES];
} rk_tableau;

#include "checks.h"
#include "generated.h"

/* A restored state's values as the FMI types allow them (checks.c): 1 and the message if one does not fit. */
int check_state_values(message_buffer *out, const values *v);

/* DeclaredSlave.exit_initialization_mode's message: 0 and the first failed check logged, else 1. */
static inline int parameters_valid(const values *v, message_buffer *message, const model_log *log)
{
    if (!check_parameters(v, message)) return 1;
    log->write(log->context, MODEL_ERROR, message->text);
    return 0;
}

typedef struct model model;

size_t model_size(void);
/* The start values, before initialization (the memory is zeroed by the caller). */
void model_reset(model *m);
values *model_values(model *m);
/* After the host set parameters or inputs (outputs that show parameters before initialization). */
void model_values_changed(model *m);
/* exitInitializationMode: check the parameters (the message logged), derive, start. MODEL_OK or MODEL_ERROR. */
int model_initialize(model *m, const model_log *log);
/* doStep(t, h), h finite and > 0 (the glue checks): MODEL_OK, or MODEL_DISCARD with the state kept. */
int model_step(model *m, double t, double h, const model_log *log);
/* The mutable block (values first) and its size. */
void *model_state(model *m, size_t *size);
/* After model_state's block was overwritten by a saved state: derive again from its parameters. MODEL_OK, or
   MODEL_ERROR with the message logged if the block is not a valid state (the caller restores the previous one). */
int model_restored(model *m, const model_log *log);

#endif
