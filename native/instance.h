/* What the FMI 2.0 glue (fmi2_glue.c) and the FMI 3.0 glue (fmi3_glue.c) share, no FMI type in here: an
   instance's lifecycle and phases, the call preconditions, the value table by value reference, and the FMU states
   (get, set, free, serialize, deserialize). What pythonfmu's C++ wrapper and twolink_shared/slave.py
   (DeclaredSlave) do for the pythonfmu FMUs. Every message names the FMI call it answers (the glue passes it).
   No mutable globals: many instances per process. */
#ifndef INSTANCE_H
#define INSTANCE_H

#include <stddef.h>

#include "model.h"

/* The phases, one bit each: a call's mask (the glues' MASK_<call>) is the phases it is allowed in. */
enum phase { INSTANTIATED = 1, INITIALIZATION = 2, STEPPING = 4, TERMINATED = 8, FAILED = 16 };
#define ANY_PHASE (INSTANTIATED | INITIALIZATION | STEPPING | TERMINATED | FAILED)

typedef struct instance instance;
typedef void (*host_function)(void);  /* the host's logger, cast back by the glue that stored it */

/* The host's side, as the glue adapts it: memory, and the log (status: model_status). */
typedef struct {
    void *(*allocate)(size_t n, size_t size);  /* zeroed, as calloc */
    void (*release)(void *memory);
    void (*write)(const instance *c, int status, const char *category, const char *message);
    host_function logger;
    void *environment;
} instance_host;

typedef struct saved_state saved_state;

struct instance {
    instance_host host;
    char *name, *resources;         /* resources: its URI, for a configured copy's defaults (configuration.c) */
    char configuration_error[512];  /* why the configuration cannot be used: initialization fails with it */
    int phase;
    double last_successful_time;    /* the end of the last step completed, the start time before any (FMI 2.0
                                       fmi2LastSuccessfulTime, FMI 3.0 fmi3DoStep's lastSuccessfulTime) */
    saved_state **states;           /* the live states this instance handed out */
    size_t n_states, capacity;
    model *model;
};

void log_text(const instance *c, int status, const char *text);
void log_printf(const instance *c, int status, const char *format, ...);

/* -- preconditions: the glues' PRECONDITION(call, arguments...) ------------------------------------------ */

typedef struct {
    const char *name;
    int missing;                    /* the argument is NULL where the call needs it */
} argument;
#define ARG(p) {#p, (p) == NULL}
#define ARRAY(n, p) {#p, (n) > 0 && (p) == NULL}   /* NULL allowed for no elements */
/* The arguments' table after a placeholder (no array may be empty) and its length. */
#define ARGUMENTS(...) (const argument[]){{NULL, 0}, __VA_ARGS__}, \
    sizeof((const argument[]){{NULL, 0}, __VA_ARGS__}) / sizeof(argument)

/* 1 if c is an instance, in one of the phases of the mask, and no argument is missing; else 0, the refusal logged
   with the call's name (a NULL instance has no logger: refused without a log). */
int call_allowed(const instance *c, const char *call, int phases, const argument *arguments, size_t n);

/* -- lifecycle ------------------------------------------------------------------------------------------- */

/* A new instance of this model (INSTANTIATED), or NULL with the reason logged through host: a GUID that is not
   this FMU's (nor the FMU's a configured copy was made from), or no memory. */
instance *instance_new(const instance_host *host, const char *name, const char *guid, const char *resources,
                       const char *call);
void instance_free(instance *c);
void instance_reset(instance *c);
/* DeclaredSlave.exit_initialization_mode: the configuration and the parameters checked (the message logged),
   STEPPING; else FAILED. MODEL_OK or MODEL_ERROR. */
int instance_initialize(instance *c);
/* DeclaredSlave.do_step: a step size that is not finite and > 0 refused (MODEL_DISCARD, logged as such), else the
   model's step; a step completed moves last_successful_time to t + h. */
int instance_do_step(instance *c, double t, double h);

/* -- values by value reference ---------------------------------------------------------------------------- */

/* The variable of vr if it has this type (type_name: the FMI version's word for it), else NULL, logged. */
const variable_info *variable_of(const instance *c, unsigned vr, int type, const char *type_name, const char *call);
/* The variable of vr if it has this type and the host may set it now, else NULL, logged. */
const variable_info *settable_variable(const instance *c, unsigned vr, int type, const char *type_name,
                                       const char *call);
/* 1 if text fits a String variable's buffer (NULL: ""), else 0, logged. */
int string_fits(const instance *c, const variable_info *v, const char *text, const char *call);
/* After the setter applied all its values: vr marked given (by the host), the model told. */
void value_given(instance *c, unsigned vr);
void values_changed(instance *c);

/* -- FMU states: MODEL_OK or MODEL_ERROR (logged) ---------------------------------------------------------- */

int state_get(instance *c, void **state, const char *call);       /* a new state, or *state updated */
int state_set(instance *c, void *state, const char *call);        /* refused: the instance goes on as it was */
int state_free(instance *c, void **state, const char *call);
int state_serialized_size(const instance *c, void *state, size_t *size, const char *call);
int state_serialize(const instance *c, void *state, unsigned char *bytes, size_t size, const char *call);
int state_deserialize(instance *c, const unsigned char *bytes, size_t size, void **state, const char *call);

#endif
