/* FMI 2.0 co-simulation glue over a model layer (model.h): the same file for both standalone FMUs.

   What pythonfmu's C++ wrapper and twolink_shared/slave.py (DeclaredSlave) do for the pythonfmu FMUs:
   instantiation, get/set by value reference, the initialization that checks the parameters (here an
   invalid parameter makes fmi2ExitInitializationMode return fmi2Error, the message logged), the step
   whose refusal is fmi2Discard with a message, and the FMU state: get, set, free, serialize,
   deserialize. Every state handed out is kept in a registry of the instance, so that a state that is
   freed, NULL, or of another instance is refused (fmi2Error), never dereferenced. A serialized state
   carries a header (magic, format, the model's GUID, the payload's size) and a checksum: another
   model's, another version's, truncated or random bytes are refused without reading past the buffer.
   No mutable globals: many instances per process. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "configuration.h"
#include "fmi2Functions.h"
#include "model.h"

#define STATE_MAGIC "TWOLINKS"
#define STATE_FORMAT 1u              /* bump when a model's state block changes meaning */
#define GUID_FIELD 48

enum phase { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED, FAILED };

typedef struct saved_state {
    const struct instance *owner;
    size_t size;
    unsigned char bytes[];          /* a copy of the model's state block */
} saved_state;

typedef struct instance {
    fmi2CallbackFunctions callbacks;
    char *name, *resources;         /* resources: its URI, for a configured copy's defaults (configuration.c) */
    char configuration_error[512];  /* why the configuration cannot be used: initialization fails with it */
    int phase;
    double last_successful_time;    /* the end of the last step completed (fmi2LastSuccessfulTime) */
    saved_state **states;           /* the live states this instance handed out */
    size_t n_states, capacity;
    model *model;
} instance;

typedef struct {                    /* the serialized state's header; then the payload, then the checksum */
    char magic[8];
    uint32_t format, payload;
    char guid[GUID_FIELD];
} state_header;

/* -- logging -------------------------------------------------------------------------------------------- */

static const char *category_of(fmi2Status status)
{
    switch (status) {
    case fmi2OK: return "logAll";
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    default: return "logStatusFatal";
    }
}

/* The host's logger takes a format: '%' is doubled. */
static void log_text(const instance *c, fmi2Status status, const char *text)
{
    char escaped[2048];
    size_t used = 0;
    if (c->callbacks.logger == NULL) return;
    for (const char *p = text; *p && used + 2 < sizeof escaped; p++) {
        if (*p == '%') escaped[used++] = '%';
        escaped[used++] = *p;
    }
    escaped[used] = '\0';
    c->callbacks.logger(c->callbacks.componentEnvironment, c->name, status, category_of(status), escaped);
}

static void log_printf(const instance *c, fmi2Status status, const char *format, ...)
{
    char text[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    log_text(c, status, text);
}

static const fmi2Status FMI_STATUS[] = {fmi2OK, fmi2Warning, fmi2Discard, fmi2Error};

static void model_logger(void *context, int status, const char *message)
{
    log_text(context, FMI_STATUS[status], message);
}

static model_log logger_of(instance *c)
{
    model_log log = {model_logger, c};
    return log;
}

/* -- instances ------------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[])
{
    (void)c; (void)loggingOn; (void)n; (void)categories;
    return fmi2OK;
}

static void free_memory(const instance *c, void *memory)
{
    if (memory) c->callbacks.freeMemory(memory);
}

static char *copied(const instance *c, const char *text)
{
    size_t length = strlen(text) + 1;
    char *copy = c->callbacks.allocateMemory(length, 1);
    if (copy) memcpy(copy, text, length);
    return copy;
}

/* The start values, then a configured copy's (DeclaredSlave.__init__ with read_configuration). */
static void start(instance *c, configuration *configured)
{
    model_reset(c->model);
    read_configuration(c->resources, model_values(c->model), configured);
    snprintf(c->configuration_error, sizeof c->configuration_error, "%s", configured->error);
    model_values_changed(c->model);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)resources; (void)visible; (void)loggingOn;
    if (callbacks == NULL || callbacks->allocateMemory == NULL || callbacks->freeMemory == NULL)
        return NULL;
    instance probe = {.callbacks = *callbacks, .name = (char *)(name ? name : MODEL_IDENTIFIER)};
    if (type != fmi2CoSimulation) {
        log_text(&probe, fmi2Error, "fmi2Instantiate: " MODEL_IDENTIFIER " is a co-simulation FMU only");
        return NULL;
    }
    instance *c = callbacks->allocateMemory(1, sizeof *c);
    if (c == NULL) return NULL;
    c->callbacks = *callbacks;
    c->name = copied(c, probe.name);
    c->resources = copied(c, resources ? resources : "");
    c->model = callbacks->allocateMemory(1, model_size());
    if (c->name == NULL || c->resources == NULL || c->model == NULL) {
        fmi2FreeInstance(c);
        return NULL;
    }
    configuration configured;
    start(c, &configured);
    int copy_of_this = configured.present && strcmp(configured.configured_from, MODEL_GUID) == 0;
    if (guid == NULL || (strcmp(guid, MODEL_GUID) != 0 && !copy_of_this)) {
        log_printf(&probe, fmi2Error, "fmi2Instantiate: GUID %s is not this FMU's (%s)", guid ? guid : "(null)",
                   MODEL_GUID);
        fmi2FreeInstance(c);
        return NULL;
    }
    c->phase = INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component component)
{
    instance *c = (instance *)component;
    if (c == NULL) return;
    for (size_t i = 0; i < c->n_states; i++) free_memory(c, c->states[i]);
    free_memory(c, c->states);
    free_memory(c, c->model);
    free_memory(c, c->resources);
    free_memory(c, c->name);
    c->callbacks.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (((instance *)c)->phase != INSTANTIATED) return fmi2Error;
    ((instance *)c)->last_successful_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component)
{
    instance *c = (instance *)component;
    if (c->phase != INSTANTIATED) return fmi2Error;
    c->phase = INITIALIZATION;
    return fmi2OK;
}

/* DeclaredSlave.exit_initialization_mode: the model checks its parameters; invalid ones are an error. */
fmi2Status fmi2ExitInitializationMode(fmi2Component component)
{
    instance *c = (instance *)component;
    if (c->phase != INITIALIZATION) return fmi2Error;
    model_log log = logger_of(c);
    if (c->configuration_error[0]) {
        log_printf(c, fmi2Error, "initialization failed: %s", c->configuration_error);
        c->phase = FAILED;
        return fmi2Error;
    }
    if (model_initialize(c->model, &log) != MODEL_OK) {
        c->phase = FAILED;
        return fmi2Error;
    }
    c->phase = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component component)
{
    instance *c = (instance *)component;
    if (c->phase != STEPPING && c->phase != FAILED) return fmi2Error;
    c->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component)
{
    instance *c = (instance *)component;
    configuration configured;
    memset(c->model, 0, model_size());
    start(c, &configured);
    c->phase = INSTANTIATED;
    return fmi2OK;
}

/* -- get and set by value reference --------------------------------------------------------------------- */

/* The variable of vr if it has this type, else NULL with the error logged. */
static const variable_info *variable(const instance *c, fmi2ValueReference vr, int type, const char *call)
{
    static const char *const type_names[] = {"Real", "Integer", "Boolean", "String"};
    if (vr < N_VARIABLES && VARIABLES[vr].type == type) return &VARIABLES[vr];
    log_printf(c, fmi2Error, "%s: no %s variable with valueReference %u", call, type_names[type], (unsigned)vr);
    return NULL;
}

/* Parameters are fixed: set before initialization ends; inputs any time; outputs never. */
static int settable(const instance *c, const variable_info *v, const char *call)
{
    int ok = v->causality == CAUSALITY_INPUT ? c->phase != FAILED
           : v->causality == CAUSALITY_PARAMETER && (c->phase == INSTANTIATED || c->phase == INITIALIZATION);
    if (!ok) {
        char text[200];
        snprintf(text, sizeof text, "%s: %s cannot be set %s", call, v->name,
                 v->causality == CAUSALITY_OUTPUT ? "(an output)" : "now (a fixed parameter: before initialization only)");
        log_text(c, fmi2Error, text);
    }
    return ok;
}

#define GETTER(NAME, FMI_TYPE, TYPE_CODE, FIELD)                                                               \
    fmi2Status NAME(fmi2Component component, const fmi2ValueReference vr[], size_t n, FMI_TYPE value[])        \
    {                                                                                                          \
        instance *c = (instance *)component;                                                                      \
        values *v = model_values(c->model);                                                                    \
        for (size_t k = 0; k < n; k++) {                                                                       \
            const variable_info *info = variable(c, vr[k], TYPE_CODE, #NAME);                                  \
            if (info == NULL) return fmi2Error;                                                                \
            value[k] = v->FIELD[info->slot];                                                                   \
        }                                                                                                      \
        return fmi2OK;                                                                                         \
    }

#define SETTER(NAME, FMI_TYPE, TYPE_CODE, FIELD, CONVERT)                                                      \
    fmi2Status NAME(fmi2Component component, const fmi2ValueReference vr[], size_t n, const FMI_TYPE value[])  \
    {                                                                                                          \
        instance *c = (instance *)component;                                                                      \
        values *v = model_values(c->model);                                                                    \
        for (size_t k = 0; k < n; k++) {                                                                       \
            const variable_info *info = variable(c, vr[k], TYPE_CODE, #NAME);                                  \
            if (info == NULL || !settable(c, info, #NAME)) return fmi2Error;                                   \
            v->FIELD[info->slot] = CONVERT(value[k]);                                                          \
            v->given[vr[k]] = 1;                                                                               \
        }                                                                                                      \
        model_values_changed(c->model);                                                                        \
        return fmi2OK;                                                                                         \
    }

#define AS_IS(x) (x)
#define AS_BOOLEAN(x) ((x) != fmi2False)

GETTER(fmi2GetReal, fmi2Real, TYPE_REAL, r)
GETTER(fmi2GetInteger, fmi2Integer, TYPE_INTEGER, i)
GETTER(fmi2GetBoolean, fmi2Boolean, TYPE_BOOLEAN, b)
SETTER(fmi2SetReal, fmi2Real, TYPE_REAL, r, AS_IS)
SETTER(fmi2SetInteger, fmi2Integer, TYPE_INTEGER, i, AS_IS)
SETTER(fmi2SetBoolean, fmi2Boolean, TYPE_BOOLEAN, b, AS_BOOLEAN)

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2String value[])
{
    instance *c = (instance *)component;
    values *v = model_values(c->model);
    for (size_t k = 0; k < n; k++) {
        const variable_info *info = variable(c, vr[k], TYPE_STRING, "fmi2GetString");
        if (info == NULL) return fmi2Error;
        value[k] = v->s[info->slot];
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t n, const fmi2String value[])
{
    instance *c = (instance *)component;
    values *v = model_values(c->model);
    for (size_t k = 0; k < n; k++) {
        const variable_info *info = variable(c, vr[k], TYPE_STRING, "fmi2SetString");
        if (info == NULL || !settable(c, info, "fmi2SetString")) return fmi2Error;
        const char *text = value[k] ? value[k] : "";
        if (strlen(text) >= STRING_SIZE) {
            char message[200];
            snprintf(message, sizeof message, "fmi2SetString: %s: a string of at most %d bytes", info->name,
                     STRING_SIZE - 1);
            log_text(c, fmi2Error, message);
            return fmi2Error;
        }
        copy_string(v->s[info->slot], text);
        v->given[vr[k]] = 1;
    }
    model_values_changed(c->model);
    return fmi2OK;
}

/* -- the step ------------------------------------------------------------------------------------------- */

/* DeclaredSlave.do_step: refused (fmi2Discard, logged) for a step size that is not finite and > 0. */
fmi2Status fmi2DoStep(fmi2Component component, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    instance *c = (instance *)component;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c->phase == FAILED) {
        log_printf(c, fmi2Error, "t = %g s: step refused: initialization failed", t);
        return fmi2Error;
    }
    if (c->phase != STEPPING) {
        log_printf(c, fmi2Error, "t = %g s: step refused: fmi2DoStep outside the step mode", t);
        return fmi2Error;
    }
    if (!(isfinite(h) && h > 0)) {
        char size[40];
        python_float_repr(h, size, sizeof size);
        log_printf(c, fmi2Discard, "t = %g s: step refused: communication step size %s must be a finite number > 0",
                   t, size);
        return fmi2Discard;
    }
    model_log log = logger_of(c);
    fmi2Status status = FMI_STATUS[model_step(c->model, t, h, &log)];
    if (status == fmi2OK || status == fmi2Warning) c->last_successful_time = t + h;
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

static fmi2Status no_status(fmi2Component component)
{
    log_text((instance *)component, fmi2Discard, "the step is never asynchronous: no status to ask");
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{ (void)s; (void)value; return no_status(c); }
/* FMI 2.0 section 4.2.3: after a refused step (fmi2Discard) a host may ask fmi2LastSuccessfulTime, the end of the
   last step completed (the start time before any), and fmi2Terminated, true only for an instance that cannot go
   on (its initialization failed: every step is refused); the other kinds are of asynchronous steps. */
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (s != fmi2LastSuccessfulTime || value == NULL) return no_status(c);
    *value = ((instance *)c)->last_successful_time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{ (void)s; (void)value; return no_status(c); }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s != fmi2Terminated || value == NULL) return no_status(c);
    *value = ((instance *)c)->phase == FAILED;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{ (void)s; (void)value; return no_status(c); }

static fmi2Status unsupported(fmi2Component component, const char *call)
{
    char text[120];
    snprintf(text, sizeof text, "%s: not supported by this FMU", call);
    log_text((instance *)component, fmi2Error, text);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[])
{ (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; return unsupported(c, "fmi2GetDirectionalDerivative"); }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[])
{ (void)vr; (void)n; (void)order; (void)value; return unsupported(c, "fmi2SetRealInputDerivatives"); }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[])
{ (void)vr; (void)n; (void)order; (void)value; return unsupported(c, "fmi2GetRealOutputDerivatives"); }

/* -- FMU state ------------------------------------------------------------------------------------------ */

static size_t registry_index(const instance *c, const void *state)
{
    for (size_t i = 0; i < c->n_states; i++)
        if (c->states[i] == state) return i;
    return (size_t)-1;
}

/* The state if this instance handed it out and has not freed it, else NULL with the error logged. */
static saved_state *live_state(const instance *c, const void *state, const char *call)
{
    if (state != NULL && registry_index(c, state) != (size_t)-1) return (saved_state *)state;
    char text[160];
    snprintf(text, sizeof text, "%s: %s", call, state == NULL ? "the FMU state is NULL"
             : "not a live FMU state of this instance (freed, or another instance's)");
    log_text(c, fmi2Error, text);
    return NULL;
}

static saved_state *new_state(instance *c, const void *bytes, size_t size)
{
    if (c->n_states == c->capacity) {
        size_t capacity = c->capacity ? 2 * c->capacity : 8;
        saved_state **grown = c->callbacks.allocateMemory(capacity, sizeof *grown);
        if (grown == NULL) return NULL;
        if (c->n_states) memcpy(grown, c->states, c->n_states * sizeof *grown);
        free_memory(c, c->states);
        c->states = grown;
        c->capacity = capacity;
    }
    saved_state *s = c->callbacks.allocateMemory(1, sizeof *s + size);
    if (s == NULL) return NULL;
    s->owner = c;
    s->size = size;
    memcpy(s->bytes, bytes, size);
    c->states[c->n_states++] = s;
    return s;
}

static int initialized(const instance *c, const char *call)
{
    if (c->phase == STEPPING || c->phase == TERMINATED) return 1;
    char text[160];
    snprintf(text, sizeof text, "%s: no state: the instance is not initialized%s", call,
             c->phase == FAILED ? " (its initialization failed)" : "");
    log_text(c, fmi2Error, text);
    return 0;
}

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state)
{
    instance *c = (instance *)component;
    size_t size;
    const void *block = model_state(c->model, &size);
    if (state == NULL || !initialized(c, "fmi2GetFMUstate")) return fmi2Error;
    if (*state != NULL) {            /* update a state handed out before */
        saved_state *s = live_state(c, *state, "fmi2GetFMUstate");
        if (s == NULL) return fmi2Error;
        memcpy(s->bytes, block, size);
        return fmi2OK;
    }
    *state = new_state(c, block, size);
    return *state ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state)
{
    instance *c = (instance *)component;
    saved_state *s = live_state(c, state, "fmi2SetFMUstate");
    if (s == NULL || !initialized(c, "fmi2SetFMUstate")) return fmi2Error;
    size_t size;
    void *block = model_state(c->model, &size);
    void *previous = c->callbacks.allocateMemory(1, size);
    if (previous == NULL || s->size != size) {
        free_memory(c, previous);
        return fmi2Error;
    }
    memcpy(previous, block, size);
    memcpy(block, s->bytes, size);
    model_log log = logger_of(c);
    int status = model_restored(c->model, &log);
    if (status != MODEL_OK) {        /* not a valid state: the instance goes on from where it was */
        memcpy(block, previous, size);
        model_restored(c->model, &log);
    }
    free_memory(c, previous);
    return status == MODEL_OK ? fmi2OK : fmi2Error;
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state)
{
    instance *c = (instance *)component;
    if (state == NULL || *state == NULL) return fmi2OK;
    size_t i = registry_index(c, *state);
    if (i == (size_t)-1) return live_state(c, *state, "fmi2FreeFMUstate") ? fmi2OK : fmi2Error;
    free_memory(c, c->states[i]);
    c->states[i] = c->states[--c->n_states];
    *state = NULL;
    return fmi2OK;
}

static uint64_t checksum(const unsigned char *bytes, size_t n)  /* FNV-1a */
{
    uint64_t hash = 1469598103934665603u;
    for (size_t i = 0; i < n; i++) hash = (hash ^ bytes[i]) * 1099511628211u;
    return hash;
}

static size_t serialized_size(const instance *c)
{
    size_t size;
    model_state(c->model, &size);
    return sizeof(state_header) + size + sizeof(uint64_t);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size)
{
    instance *c = (instance *)component;
    if (live_state(c, state, "fmi2SerializedFMUstateSize") == NULL || size == NULL) return fmi2Error;
    *size = serialized_size(c);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    instance *c = (instance *)component;
    saved_state *s = live_state(c, state, "fmi2SerializeFMUstate");
    if (s == NULL) return fmi2Error;
    if (bytes == NULL || size < serialized_size(c)) {
        log_text(c, fmi2Error, "fmi2SerializeFMUstate: the buffer is smaller than fmi2SerializedFMUstateSize");
        return fmi2Error;
    }
    state_header header = {STATE_MAGIC, STATE_FORMAT, (uint32_t)s->size, MODEL_GUID};
    unsigned char *out = (unsigned char *)bytes;
    memcpy(out, &header, sizeof header);
    memcpy(out + sizeof header, s->bytes, s->size);
    uint64_t sum = checksum(out, sizeof header + s->size);
    memcpy(out + sizeof header + s->size, &sum, sizeof sum);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    instance *c = (instance *)component;
    size_t payload;
    model_state(c->model, &payload);
    state_header header, expected = {STATE_MAGIC, STATE_FORMAT, (uint32_t)payload, MODEL_GUID};
    const char *problem = NULL;
    uint64_t sum;
    if (bytes == NULL || state == NULL || size < sizeof header) {
        problem = "too few bytes for a state";
    } else {
        memcpy(&header, bytes, sizeof header);
        if (memcmp(header.magic, expected.magic, sizeof header.magic) != 0)
            problem = "not an FMU state of this project";
        else if (memcmp(header.guid, expected.guid, sizeof header.guid) != 0)
            problem = "a state of another model or version (its GUID differs)";
        else if (header.format != expected.format || header.payload != expected.payload)
            problem = "a state of another format or size";
        else if (size != serialized_size(c))
            problem = "the bytes are truncated or too many";
        else {
            memcpy(&sum, bytes + sizeof header + payload, sizeof sum);
            if (sum != checksum((const unsigned char *)bytes, sizeof header + payload))
                problem = "the state's checksum does not match (corrupted bytes)";
        }
    }
    if (problem) {
        char text[200];
        snprintf(text, sizeof text, "fmi2DeSerializeFMUstate: refused: %s", problem);
        log_text(c, fmi2Error, text);
        return fmi2Error;
    }
    *state = new_state(c, (const unsigned char *)bytes + sizeof header, payload);
    return *state ? fmi2OK : fmi2Error;
}
