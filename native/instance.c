/* The instance layer both FMI glues share (instance.h): lifecycle, preconditions, values, FMU states.

   Every state handed out is kept in a registry of the instance, so that a state that is freed, NULL, or of another
   instance is refused, never dereferenced. A serialized state carries a header (magic, format, the model's GUID,
   the payload's size) and a checksum: another model's, another version's, truncated or random bytes are refused
   without reading past the buffer. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "configuration.h"
#include "instance.h"

#define STATE_MAGIC "TWOLINKS"
#define STATE_FORMAT 1u              /* bump when a model's state block changes meaning */
#define GUID_FIELD 48

struct saved_state {
    const instance *owner;
    size_t size;
    unsigned char bytes[];          /* a copy of the model's state block */
};

typedef struct {                    /* the serialized state's header; then the payload, then the checksum */
    char magic[8];
    uint32_t format, payload;
    char guid[GUID_FIELD];
} state_header;

/* -- logging -------------------------------------------------------------------------------------------- */

static const char *category_of(int status)
{
    switch (status) {
    case MODEL_OK: return "logAll";
    case MODEL_WARNING: return "logStatusWarning";
    case MODEL_DISCARD: return "logStatusDiscard";
    default: return "logStatusError";
    }
}

void log_text(const instance *c, int status, const char *text)
{
    c->host.write(c, status, category_of(status), text);
}

void log_printf(const instance *c, int status, const char *format, ...)
{
    char text[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    log_text(c, status, text);
}

static void model_logger(void *context, int status, const char *message)
{
    log_text(context, status, message);
}

static model_log logger_of(instance *c)
{
    model_log log = {model_logger, c};
    return log;
}

/* -- preconditions -------------------------------------------------------------------------------------- */

static const char *phase_text(int phase)
{
    switch (phase) {
    case INSTANTIATED: return "instantiated, not initialized";
    case INITIALIZATION: return "in initialization mode";
    case STEPPING: return "initialized (step mode)";
    case TERMINATED: return "terminated";
    default: return "in error (its initialization failed)";
    }
}

int call_allowed(const instance *c, const char *call, int phases, const argument *arguments, size_t n)
{
    if (c == NULL) return 0;
    if (!(c->phase & phases)) {
        log_printf(c, MODEL_ERROR, "%s: refused: not allowed now, the instance is %s", call, phase_text(c->phase));
        return 0;
    }
    for (size_t k = 1; k < n; k++)   /* arguments[0] is ARGUMENTS' placeholder */
        if (arguments[k].missing) {
            log_printf(c, MODEL_ERROR, "%s: refused: argument %s is NULL", call, arguments[k].name);
            return 0;
        }
    return 1;
}

/* -- lifecycle ------------------------------------------------------------------------------------------ */

static void free_memory(const instance *c, void *memory)
{
    if (memory) c->host.release(memory);
}

static char *copied(const instance *c, const char *text)
{
    size_t length = strlen(text) + 1;
    char *copy = c->host.allocate(length, 1);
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

instance *instance_new(const instance_host *host, const char *name, const char *guid, const char *resources,
                       const char *call)
{
    instance probe = {.host = *host, .name = (char *)(name ? name : MODEL_IDENTIFIER)};
    instance *c = host->allocate(1, sizeof *c);
    if (c == NULL) return NULL;
    c->host = *host;
    c->name = copied(c, probe.name);
    c->resources = copied(c, resources ? resources : "");
    c->model = host->allocate(1, model_size());
    if (c->name == NULL || c->resources == NULL || c->model == NULL) {
        log_printf(&probe, MODEL_ERROR, "%s: out of memory", call);
        instance_free(c);
        return NULL;
    }
    configuration configured;
    start(c, &configured);
    int copy_of_this = configured.present && strcmp(configured.configured_from, MODEL_GUID) == 0;
    if (guid == NULL || (strcmp(guid, MODEL_GUID) != 0 && !copy_of_this)) {
        log_printf(&probe, MODEL_ERROR, "%s: GUID %s is not this FMU's (%s)", call, guid ? guid : "(null)",
                   MODEL_GUID);
        instance_free(c);
        return NULL;
    }
    c->phase = INSTANTIATED;
    return c;
}

void instance_free(instance *c)
{
    for (size_t i = 0; i < c->n_states; i++) free_memory(c, c->states[i]);
    free_memory(c, c->states);
    free_memory(c, c->model);
    free_memory(c, c->resources);
    free_memory(c, c->name);
    c->host.release(c);
}

void instance_reset(instance *c)
{
    configuration configured;
    memset(c->model, 0, model_size());
    start(c, &configured);
    c->phase = INSTANTIATED;
    c->last_successful_time = 0.0;
}

int instance_initialize(instance *c)
{
    model_log log = logger_of(c);
    if (c->configuration_error[0]) {
        log_printf(c, MODEL_ERROR, "initialization failed: %s", c->configuration_error);
        c->phase = FAILED;
        return MODEL_ERROR;
    }
    if (model_initialize(c->model, &log) != MODEL_OK) {
        c->phase = FAILED;
        return MODEL_ERROR;
    }
    c->phase = STEPPING;
    return MODEL_OK;
}

int instance_do_step(instance *c, double t, double h)
{
    if (!(isfinite(h) && h > 0)) {
        char size[40];
        python_float_repr(h, size, sizeof size);
        log_printf(c, MODEL_DISCARD, "t = %g s: step refused: communication step size %s must be a finite number > 0",
                   t, size);
        return MODEL_DISCARD;
    }
    model_log log = logger_of(c);
    int status = model_step(c->model, t, h, &log);
    if (status == MODEL_OK || status == MODEL_WARNING) c->last_successful_time = t + h;
    return status;
}

/* -- values by value reference -------------------------------------------------------------------------- */

const variable_info *variable_of(const instance *c, unsigned vr, int type, const char *type_name, const char *call)
{
    if (vr < N_VARIABLES && VARIABLES[vr].type == type) return &VARIABLES[vr];
    log_printf(c, MODEL_ERROR, "%s: no %s variable with valueReference %u", call, type_name, vr);
    return NULL;
}

/* Parameters are fixed: set before initialization ends; inputs any time the call is allowed; outputs never. */
const variable_info *settable_variable(const instance *c, unsigned vr, int type, const char *type_name,
                                       const char *call)
{
    const variable_info *v = variable_of(c, vr, type, type_name, call);
    if (v == NULL) return NULL;
    int ok = v->causality == CAUSALITY_INPUT
           || (v->causality == CAUSALITY_PARAMETER && (c->phase & (INSTANTIATED | INITIALIZATION)));
    if (ok) return v;
    log_printf(c, MODEL_ERROR, "%s: %s cannot be set %s", call, v->name, v->causality == CAUSALITY_OUTPUT
               ? "(an output)" : "now (a fixed parameter: before initialization only)");
    return NULL;
}

int string_fits(const instance *c, const variable_info *v, const char *text, const char *call)
{
    if (text == NULL || strlen(text) < STRING_SIZE) return 1;
    log_printf(c, MODEL_ERROR, "%s: %s: a string of at most %d bytes", call, v->name, STRING_SIZE - 1);
    return 0;
}

void value_given(instance *c, unsigned vr)
{
    model_values(c->model)->given[vr] = 1;
}

void values_changed(instance *c)
{
    model_values_changed(c->model);
}

/* -- FMU states ----------------------------------------------------------------------------------------- */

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
    log_printf(c, MODEL_ERROR, "%s: %s", call, state == NULL ? "the FMU state is NULL"
               : "not a live FMU state of this instance (freed, or another instance's)");
    return NULL;
}

static saved_state *new_state(instance *c, const void *bytes, size_t size)
{
    if (c->n_states == c->capacity) {
        size_t capacity = c->capacity ? 2 * c->capacity : 8;
        saved_state **grown = c->host.allocate(capacity, sizeof *grown);
        if (grown == NULL) return NULL;
        if (c->n_states) memcpy(grown, c->states, c->n_states * sizeof *grown);
        free_memory(c, c->states);
        c->states = grown;
        c->capacity = capacity;
    }
    saved_state *s = c->host.allocate(1, sizeof *s + size);
    if (s == NULL) return NULL;
    s->owner = c;
    s->size = size;
    memcpy(s->bytes, bytes, size);
    c->states[c->n_states++] = s;
    return s;
}

int state_get(instance *c, void **state, const char *call)
{
    size_t size;
    const void *block = model_state(c->model, &size);
    if (*state != NULL) {            /* update a state handed out before */
        saved_state *s = live_state(c, *state, call);
        if (s == NULL) return MODEL_ERROR;
        memcpy(s->bytes, block, size);
        return MODEL_OK;
    }
    *state = new_state(c, block, size);
    if (*state == NULL) log_printf(c, MODEL_ERROR, "%s: out of memory", call);
    return *state ? MODEL_OK : MODEL_ERROR;
}

int state_set(instance *c, void *state, const char *call)
{
    saved_state *s = live_state(c, state, call);
    if (s == NULL) return MODEL_ERROR;
    size_t size;
    void *block = model_state(c->model, &size);
    void *previous = c->host.allocate(1, size);
    if (previous == NULL || s->size != size) {
        free_memory(c, previous);
        log_printf(c, MODEL_ERROR, "%s: %s", call, previous ? "a state of another size" : "out of memory");
        return MODEL_ERROR;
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
    return status == MODEL_OK ? MODEL_OK : MODEL_ERROR;
}

int state_free(instance *c, void **state, const char *call)
{
    if (*state == NULL) return MODEL_OK;
    size_t i = registry_index(c, *state);
    if (i == (size_t)-1) return live_state(c, *state, call) ? MODEL_OK : MODEL_ERROR;
    free_memory(c, c->states[i]);
    c->states[i] = c->states[--c->n_states];
    *state = NULL;
    return MODEL_OK;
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

int state_serialized_size(const instance *c, void *state, size_t *size, const char *call)
{
    if (live_state(c, state, call) == NULL) return MODEL_ERROR;
    *size = serialized_size(c);
    return MODEL_OK;
}

int state_serialize(const instance *c, void *state, unsigned char *bytes, size_t size, const char *call)
{
    saved_state *s = live_state(c, state, call);
    if (s == NULL) return MODEL_ERROR;
    if (size < serialized_size(c)) {
        log_printf(c, MODEL_ERROR, "%s: the buffer is smaller than the serialized state's size", call);
        return MODEL_ERROR;
    }
    state_header header = {STATE_MAGIC, STATE_FORMAT, (uint32_t)s->size, MODEL_GUID};
    memcpy(bytes, &header, sizeof header);
    memcpy(bytes + sizeof header, s->bytes, s->size);
    uint64_t sum = checksum(bytes, sizeof header + s->size);
    memcpy(bytes + sizeof header + s->size, &sum, sizeof sum);
    return MODEL_OK;
}

/* Why bytes are not a serialized state of this model, or NULL. */
static const char *not_a_state(const instance *c, const unsigned char *bytes, size_t size)
{
    size_t payload;
    model_state(c->model, &payload);
    state_header header, expected = {STATE_MAGIC, STATE_FORMAT, (uint32_t)payload, MODEL_GUID};
    uint64_t sum;
    if (size < sizeof header) return "too few bytes for a state";
    memcpy(&header, bytes, sizeof header);
    if (memcmp(header.magic, expected.magic, sizeof header.magic) != 0) return "not an FMU state of this project";
    if (memcmp(header.guid, expected.guid, sizeof header.guid) != 0)
        return "a state of another model or version (its GUID differs)";
    if (header.format != expected.format || header.payload != expected.payload)
        return "a state of another format or size";
    if (size != serialized_size(c)) return "the bytes are truncated or too many";
    memcpy(&sum, bytes + sizeof header + payload, sizeof sum);
    if (sum != checksum(bytes, sizeof header + payload)) return "the state's checksum does not match (corrupted bytes)";
    return NULL;
}

int state_deserialize(instance *c, const unsigned char *bytes, size_t size, void **state, const char *call)
{
    const char *problem = not_a_state(c, bytes, size);
    if (problem) {
        log_printf(c, MODEL_ERROR, "%s: refused: %s", call, problem);
        return MODEL_ERROR;
    }
    *state = new_state(c, bytes + sizeof(state_header), size - sizeof(state_header) - sizeof(uint64_t));
    if (*state == NULL) log_printf(c, MODEL_ERROR, "%s: out of memory", call);
    return *state ? MODEL_OK : MODEL_ERROR;
}
