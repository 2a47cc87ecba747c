/* FMI 2.0 co-simulation glue over a model layer (model.h): the same file for both standalone FMUs.

   Written as Reference-FMUs' src/fmi2Functions.c is: a state mask per call (MASK_<call>: the phases of
   instance.h it is allowed in) and one precondition at the top of every exported function that takes an
   instance (PRECONDITION: a NULL instance, a call in a wrong phase, a NULL array or pointer refused, the refusal
   logged with the call's name, fmi2Error). Its sibling fmi3_glue.c is the same over the same instance layer
   (instance.c: lifecycle, values, FMU states). An invalid parameter makes fmi2ExitInitializationMode return
   fmi2Error, the message logged; a refused step is fmi2Discard with a message; a refused setter changes nothing
   (every value reference and value checked before any is applied). No mutable globals. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

/* Each call's state mask: the phases it is allowed in. Values can be read in any phase; inputs set in any but a
   failed one (a parameter only before initialization: settable_variable); a state taken only of an initialized
   instance. */
#define MASK_fmi2SetDebugLogging ANY_PHASE
#define MASK_fmi2FreeInstance ANY_PHASE
#define MASK_fmi2SetupExperiment INSTANTIATED
#define MASK_fmi2EnterInitializationMode INSTANTIATED
#define MASK_fmi2ExitInitializationMode INITIALIZATION
#define MASK_fmi2Terminate (STEPPING | FAILED)
#define MASK_fmi2Reset ANY_PHASE
#define MASK_fmi2GetReal ANY_PHASE
#define MASK_fmi2GetInteger ANY_PHASE
#define MASK_fmi2GetBoolean ANY_PHASE
#define MASK_fmi2GetString ANY_PHASE
#define MASK_fmi2SetReal (INSTANTIATED | INITIALIZATION | STEPPING | TERMINATED)
#define MASK_fmi2SetInteger MASK_fmi2SetReal
#define MASK_fmi2SetBoolean MASK_fmi2SetReal
#define MASK_fmi2SetString MASK_fmi2SetReal
#define MASK_fmi2DoStep STEPPING
#define MASK_fmi2CancelStep STEPPING
#define MASK_fmi2GetStatus ANY_PHASE
#define MASK_fmi2GetRealStatus ANY_PHASE
#define MASK_fmi2GetIntegerStatus ANY_PHASE
#define MASK_fmi2GetBooleanStatus ANY_PHASE
#define MASK_fmi2GetStringStatus ANY_PHASE
#define MASK_fmi2GetDirectionalDerivative ANY_PHASE
#define MASK_fmi2SetRealInputDerivatives ANY_PHASE
#define MASK_fmi2GetRealOutputDerivatives ANY_PHASE
#define MASK_fmi2GetFMUstate (STEPPING | TERMINATED)
#define MASK_fmi2SetFMUstate (STEPPING | TERMINATED)
#define MASK_fmi2FreeFMUstate ANY_PHASE
#define MASK_fmi2SerializedFMUstateSize ANY_PHASE
#define MASK_fmi2SerializeFMUstate ANY_PHASE
#define MASK_fmi2DeSerializeFMUstate ANY_PHASE

/* The precondition of the call F, at the top of each: c, the instance, allowed in its phase (MASK_F) with the
   pointer arguments given (ARG(pointer), ARRAY(count, pointer): instance.h), else fmi2Error, logged. */
#define PRECONDITION(F, ...)                                                                                   \
    instance *const c = (instance *)component;                                                                 \
    if (!call_allowed(c, #F, MASK_##F, ARGUMENTS(__VA_ARGS__))) return fmi2Error

/* -- the host's logger and memory ----------------------------------------------------------------------- */

/* The host's logger takes a format: '%' is doubled. */
static void write_log(const instance *c, int status, const char *category, const char *text)
{
    fmi2CallbackLogger logger = (fmi2CallbackLogger)c->host.logger;
    char escaped[2048];
    size_t used = 0;
    if (logger == NULL) return;
    for (const char *p = text; *p && used + 2 < sizeof escaped; p++) {
        if (*p == '%') escaped[used++] = '%';
        escaped[used++] = *p;
    }
    escaped[used] = '\0';
    logger(c->host.environment, c->name, (fmi2Status)status, category, escaped);
}

/* -- instances ------------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[])
{
    PRECONDITION(fmi2SetDebugLogging, ARRAY(n, categories));
    (void)c; (void)loggingOn;
    return fmi2OK;
}

/* No instance yet: the callbacks and the name are checked here, the GUID by instance_new. */
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)visible; (void)loggingOn;
    if (callbacks == NULL || callbacks->allocateMemory == NULL || callbacks->freeMemory == NULL)
        return NULL;
    instance_host host = {callbacks->allocateMemory, callbacks->freeMemory, write_log,
                          (host_function)callbacks->logger, callbacks->componentEnvironment};
    if (type != fmi2CoSimulation) {
        instance probe = {.host = host, .name = (char *)(name ? name : MODEL_IDENTIFIER)};
        log_text(&probe, MODEL_ERROR, "fmi2Instantiate: " MODEL_IDENTIFIER " is a co-simulation FMU only");
        return NULL;
    }
    return instance_new(&host, name, guid, resources, "fmi2Instantiate");
}

void fmi2FreeInstance(fmi2Component component)
{
    instance *c = (instance *)component;
    if (!call_allowed(c, "fmi2FreeInstance", MASK_fmi2FreeInstance, ARGUMENTS())) return;
    instance_free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    PRECONDITION(fmi2SetupExperiment);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    c->last_successful_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component)
{
    PRECONDITION(fmi2EnterInitializationMode);
    c->phase = INITIALIZATION;
    return fmi2OK;
}

/* DeclaredSlave.exit_initialization_mode: the model checks its parameters; invalid ones are an error. */
fmi2Status fmi2ExitInitializationMode(fmi2Component component)
{
    PRECONDITION(fmi2ExitInitializationMode);
    return (fmi2Status)instance_initialize(c);
}

fmi2Status fmi2Terminate(fmi2Component component)
{
    PRECONDITION(fmi2Terminate);
    c->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component)
{
    PRECONDITION(fmi2Reset);
    instance_reset(c);
    return fmi2OK;
}

/* -- get and set by value reference --------------------------------------------------------------------- */

#define GETTER(NAME, FMI_TYPE, TYPE_CODE, TYPE_NAME, FIELD)                                                    \
    fmi2Status NAME(fmi2Component component, const fmi2ValueReference vr[], size_t n, FMI_TYPE value[])        \
    {                                                                                                          \
        PRECONDITION(NAME, ARRAY(n, vr), ARRAY(n, value));                                                     \
        values *v = model_values(c->model);                                                                    \
        for (size_t k = 0; k < n; k++) {                                                                       \
            const variable_info *info = variable_of(c, vr[k], TYPE_CODE, TYPE_NAME, #NAME);                    \
            if (info == NULL) return fmi2Error;                                                                \
            value[k] = v->FIELD[info->slot];                                                                   \
        }                                                                                                      \
        return fmi2OK;                                                                                         \
    }

/* All of vr checked (VALID: the value k too) before any value is applied: a refused call changes nothing. */
#define SETTER(NAME, FMI_TYPE, TYPE_CODE, TYPE_NAME, VALID, APPLY)                                             \
    fmi2Status NAME(fmi2Component component, const fmi2ValueReference vr[], size_t n, const FMI_TYPE value[])  \
    {                                                                                                          \
        PRECONDITION(NAME, ARRAY(n, vr), ARRAY(n, value));                                                     \
        values *v = model_values(c->model);                                                                    \
        for (size_t k = 0; k < n; k++) {                                                                       \
            const variable_info *info = settable_variable(c, vr[k], TYPE_CODE, TYPE_NAME, #NAME);              \
            if (info == NULL || !(VALID)) return fmi2Error;                                                    \
        }                                                                                                      \
        for (size_t k = 0; k < n; k++) {                                                                       \
            int slot = VARIABLES[vr[k]].slot;                                                                  \
            APPLY;                                                                                             \
            value_given(c, vr[k]);                                                                             \
        }                                                                                                      \
        values_changed(c);                                                                                     \
        return fmi2OK;                                                                                         \
    }

GETTER(fmi2GetReal, fmi2Real, TYPE_REAL, "Real", r)
GETTER(fmi2GetInteger, fmi2Integer, TYPE_INTEGER, "Integer", i)
GETTER(fmi2GetBoolean, fmi2Boolean, TYPE_BOOLEAN, "Boolean", b)
GETTER(fmi2GetString, fmi2String, TYPE_STRING, "String", s)
SETTER(fmi2SetReal, fmi2Real, TYPE_REAL, "Real", 1, v->r[slot] = value[k])
SETTER(fmi2SetInteger, fmi2Integer, TYPE_INTEGER, "Integer", 1, v->i[slot] = value[k])
SETTER(fmi2SetBoolean, fmi2Boolean, TYPE_BOOLEAN, "Boolean", 1, v->b[slot] = value[k] != fmi2False)
SETTER(fmi2SetString, fmi2String, TYPE_STRING, "String", string_fits(c, info, value[k], "fmi2SetString"),
       copy_string(v->s[slot], value[k] ? value[k] : ""))

/* -- the step ------------------------------------------------------------------------------------------- */

/* DeclaredSlave.do_step: refused (fmi2Discard, logged) for a step size that is not finite and > 0. */
fmi2Status fmi2DoStep(fmi2Component component, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    PRECONDITION(fmi2DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)instance_do_step(c, t, h);
}

fmi2Status fmi2CancelStep(fmi2Component component)
{
    PRECONDITION(fmi2CancelStep);
    log_text(c, MODEL_ERROR, "fmi2CancelStep: refused: the step is never asynchronous, there is none to cancel");
    return fmi2Error;
}

static fmi2Status no_status(instance *c)
{
    log_text(c, MODEL_DISCARD, "the step is never asynchronous: no status to ask");
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component component, const fmi2StatusKind s, fmi2Status *value)
{ PRECONDITION(fmi2GetStatus, ARG(value)); (void)s; return no_status(c); }
/* FMI 2.0 section 4.2.3: after a refused step (fmi2Discard) a host may ask fmi2LastSuccessfulTime, the end of the
   last step completed (the start time before any), and fmi2Terminated, true only for an instance that cannot go
   on (its initialization failed: every step is refused); the other kinds are of asynchronous steps. */
fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value)
{
    PRECONDITION(fmi2GetRealStatus, ARG(value));
    if (s != fmi2LastSuccessfulTime) return no_status(c);
    *value = c->last_successful_time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component component, const fmi2StatusKind s, fmi2Integer *value)
{ PRECONDITION(fmi2GetIntegerStatus, ARG(value)); (void)s; return no_status(c); }
fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value)
{
    PRECONDITION(fmi2GetBooleanStatus, ARG(value));
    if (s != fmi2Terminated) return no_status(c);
    *value = c->phase == FAILED;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component component, const fmi2StatusKind s, fmi2String *value)
{ PRECONDITION(fmi2GetStringStatus, ARG(value)); (void)s; return no_status(c); }

static fmi2Status unsupported(instance *c, const char *call)
{
    log_printf(c, MODEL_ERROR, "%s: not supported by this FMU", call);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component component, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[])
{
    PRECONDITION(fmi2GetDirectionalDerivative);
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    PRECONDITION(fmi2SetRealInputDerivatives);
    (void)vr; (void)n; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[])
{
    PRECONDITION(fmi2GetRealOutputDerivatives);
    (void)vr; (void)n; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

/* -- FMU state (instance.c) ----------------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state)
{
    PRECONDITION(fmi2GetFMUstate, ARG(state));
    return (fmi2Status)state_get(c, state, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state)
{
    PRECONDITION(fmi2SetFMUstate);
    return (fmi2Status)state_set(c, state, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state)
{
    PRECONDITION(fmi2FreeFMUstate, ARG(state));
    return (fmi2Status)state_free(c, state, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size)
{
    PRECONDITION(fmi2SerializedFMUstateSize, ARG(size));
    return (fmi2Status)state_serialized_size(c, state, size, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    PRECONDITION(fmi2SerializeFMUstate, ARG(bytes));
    return (fmi2Status)state_serialize(c, state, (unsigned char *)bytes, size, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    PRECONDITION(fmi2DeSerializeFMUstate, ARRAY(size, bytes), ARG(state));
    return (fmi2Status)state_deserialize(c, (const unsigned char *)bytes, size, state, "fmi2DeSerializeFMUstate");
}
