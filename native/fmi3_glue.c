/* FMI 3.0 co-simulation glue over a model layer (model.h): the sibling of fmi2_glue.c over the same instance layer
   (instance.c: lifecycle, values, FMU states), written as Reference-FMUs' src/fmi3Functions.c is: a state mask per
   call (MASK_<call>) and one precondition at the top of every exported function that takes an instance
   (PRECONDITION: a NULL instance, a call in a wrong phase, a NULL array or pointer refused, logged with the call's
   name, fmi3Error).

   Float64 / Int32 / Boolean / String variables (scalars only: nValues must equal nValueReferences); fmi3DoStep
   with eventHandlingNeeded and earlyReturn false (the FMUs have no events and never return early),
   terminateSimulation false, lastSuccessfulTime the step's end or, refused, its start. A serialized state of the
   FMI 2.0 twin is refused (another instantiation token). No event mode, no clocks (docs/other_tools.md), no Model
   Exchange or Scheduled Execution. No mutable globals. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "instance.h"

/* Each call's state mask: the phases it is allowed in (as fmi2_glue.c's for the FMI 2.0 twins). */
#define MASK_fmi3SetDebugLogging ANY_PHASE
#define MASK_fmi3FreeInstance ANY_PHASE
#define MASK_fmi3EnterInitializationMode INSTANTIATED
#define MASK_fmi3ExitInitializationMode INITIALIZATION
#define MASK_fmi3Terminate (STEPPING | FAILED)
#define MASK_fmi3Reset ANY_PHASE
#define MASK_fmi3GetFloat64 ANY_PHASE
#define MASK_fmi3GetInt32 ANY_PHASE
#define MASK_fmi3GetBoolean ANY_PHASE
#define MASK_fmi3GetString ANY_PHASE
#define MASK_fmi3SetFloat64 (INSTANTIATED | INITIALIZATION | STEPPING | TERMINATED)
#define MASK_fmi3SetInt32 MASK_fmi3SetFloat64
#define MASK_fmi3SetBoolean MASK_fmi3SetFloat64
#define MASK_fmi3SetString MASK_fmi3SetFloat64
#define MASK_fmi3DoStep STEPPING
#define MASK_fmi3GetFMUState (STEPPING | TERMINATED)
#define MASK_fmi3SetFMUState (STEPPING | TERMINATED)
#define MASK_fmi3FreeFMUState ANY_PHASE
#define MASK_fmi3SerializedFMUStateSize ANY_PHASE
#define MASK_fmi3SerializeFMUState ANY_PHASE
#define MASK_fmi3DeserializeFMUState ANY_PHASE
/* The calls this FMU does not offer: refused in any phase, logged (not_offered, no_variable_of). */
#define MASK_fmi3GetFloat32 ANY_PHASE
#define MASK_fmi3GetInt8 ANY_PHASE
#define MASK_fmi3GetUInt8 ANY_PHASE
#define MASK_fmi3GetInt16 ANY_PHASE
#define MASK_fmi3GetUInt16 ANY_PHASE
#define MASK_fmi3GetUInt32 ANY_PHASE
#define MASK_fmi3GetInt64 ANY_PHASE
#define MASK_fmi3GetUInt64 ANY_PHASE
#define MASK_fmi3SetFloat32 ANY_PHASE
#define MASK_fmi3SetInt8 ANY_PHASE
#define MASK_fmi3SetUInt8 ANY_PHASE
#define MASK_fmi3SetInt16 ANY_PHASE
#define MASK_fmi3SetUInt16 ANY_PHASE
#define MASK_fmi3SetUInt32 ANY_PHASE
#define MASK_fmi3SetInt64 ANY_PHASE
#define MASK_fmi3SetUInt64 ANY_PHASE
#define MASK_fmi3GetDirectionalDerivative ANY_PHASE
#define MASK_fmi3GetAdjointDerivative ANY_PHASE
#define MASK_fmi3SetContinuousStates ANY_PHASE
#define MASK_fmi3GetContinuousStateDerivatives ANY_PHASE
#define MASK_fmi3GetEventIndicators ANY_PHASE
#define MASK_fmi3GetContinuousStates ANY_PHASE
#define MASK_fmi3GetNominalsOfContinuousStates ANY_PHASE
#define MASK_fmi3EnterEventMode ANY_PHASE
#define MASK_fmi3EnterStepMode ANY_PHASE
#define MASK_fmi3GetBinary ANY_PHASE
#define MASK_fmi3SetBinary ANY_PHASE
#define MASK_fmi3GetClock ANY_PHASE
#define MASK_fmi3SetClock ANY_PHASE
#define MASK_fmi3GetNumberOfVariableDependencies ANY_PHASE
#define MASK_fmi3GetVariableDependencies ANY_PHASE
#define MASK_fmi3EnterConfigurationMode ANY_PHASE
#define MASK_fmi3ExitConfigurationMode ANY_PHASE
#define MASK_fmi3GetIntervalDecimal ANY_PHASE
#define MASK_fmi3GetIntervalFraction ANY_PHASE
#define MASK_fmi3GetShiftDecimal ANY_PHASE
#define MASK_fmi3GetShiftFraction ANY_PHASE
#define MASK_fmi3SetIntervalDecimal ANY_PHASE
#define MASK_fmi3SetIntervalFraction ANY_PHASE
#define MASK_fmi3SetShiftDecimal ANY_PHASE
#define MASK_fmi3SetShiftFraction ANY_PHASE
#define MASK_fmi3EvaluateDiscreteStates ANY_PHASE
#define MASK_fmi3UpdateDiscreteStates ANY_PHASE
#define MASK_fmi3EnterContinuousTimeMode ANY_PHASE
#define MASK_fmi3CompletedIntegratorStep ANY_PHASE
#define MASK_fmi3SetTime ANY_PHASE
#define MASK_fmi3GetNumberOfEventIndicators ANY_PHASE
#define MASK_fmi3GetNumberOfContinuousStates ANY_PHASE
#define MASK_fmi3GetOutputDerivatives ANY_PHASE
#define MASK_fmi3ActivateModelPartition ANY_PHASE

/* The precondition of the call F, at the top of each: c, the instance, allowed in its phase (MASK_F) with the
   pointer arguments given (ARG(pointer), ARRAY(count, pointer): instance.h), else fmi3Error, logged. */
#define PRECONDITION(F, ...)                                                                                   \
    instance *const c = (instance *)instance_;                                                                 \
    if (!call_allowed(c, #F, MASK_##F, ARGUMENTS(__VA_ARGS__))) return fmi3Error

/* -- the host's logger and memory ----------------------------------------------------------------------- */

static void write_log(const instance *c, int status, const char *category, const char *message)
{
    fmi3LogMessageCallback log_message = (fmi3LogMessageCallback)c->host.logger;
    if (log_message) log_message(c->host.environment, (fmi3Status)status, category, message);
}

static void *allocate(size_t n, size_t size) { return calloc(n, size); }

/* FMI 3.0's resourcePath (a native path) as the file URI the instance takes (configuration.c decodes it: '%'
   escaped); NULL for NULL or no memory. The caller frees it. */
static char *resource_uri(const char *path)
{
    if (path == NULL) return NULL;
    char *uri = calloc(3 * strlen(path) + sizeof "file:///", 1);
    if (uri == NULL) return NULL;
    char *end = uri + sprintf(uri, path[0] == '/' ? "file://" : "file:///");
    for (const char *p = path; *p; p++)
        end += *p == '%' ? sprintf(end, "%%25") : sprintf(end, "%c", *p);
    return uri;
}

static fmi3Status not_offered(instance *c, const char *call)
{
    log_printf(c, MODEL_ERROR, "%s: not supported by this FMU (co-simulation without event mode or clocks)", call);
    return fmi3Error;
}

/* -- instances ------------------------------------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance_, fmi3Boolean loggingOn, size_t n, const fmi3String categories[])
{
    PRECONDITION(fmi3SetDebugLogging, ARRAY(n, categories));
    (void)c; (void)loggingOn;
    return fmi3OK;
}

/* No instance yet: eventModeUsed is refused here, the token checked by instance_new. */
fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment environment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback update)
{
    (void)visible; (void)loggingOn; (void)earlyReturnAllowed; (void)required; (void)nRequired; (void)update;
    instance_host host = {allocate, free, write_log, (host_function)logMessage, environment};
    instance probe = {.host = host, .name = (char *)(name ? name : MODEL_IDENTIFIER)};
    if (eventModeUsed) {
        log_text(&probe, MODEL_ERROR,
                 "fmi3InstantiateCoSimulation: eventModeUsed: this FMU has no event mode (hasEventMode = false)");
        return NULL;
    }
    char *resources = resource_uri(resourcePath);
    instance *c = instance_new(&host, name, token, resources, "fmi3InstantiateCoSimulation");
    free(resources);
    return c;
}

static fmi3Instance co_simulation_only(fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                                       const char *name, const char *call)
{
    instance probe = {.host = {allocate, free, write_log, (host_function)logMessage, environment},
                      .name = (char *)(name ? name : MODEL_IDENTIFIER)};
    log_printf(&probe, MODEL_ERROR, "%s: " MODEL_IDENTIFIER " is a co-simulation FMU only", call);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage)
{
    (void)token; (void)resourcePath; (void)visible; (void)loggingOn;
    return co_simulation_only(environment, logMessage, name, "fmi3InstantiateModelExchange");
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)token; (void)resourcePath; (void)visible; (void)loggingOn; (void)clockUpdate; (void)lockPreemption;
    (void)unlockPreemption;
    return co_simulation_only(environment, logMessage, name, "fmi3InstantiateScheduledExecution");
}

void fmi3FreeInstance(fmi3Instance instance_)
{
    instance *c = (instance *)instance_;
    if (!call_allowed(c, "fmi3FreeInstance", MASK_fmi3FreeInstance, ARGUMENTS())) return;
    instance_free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance_, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    PRECONDITION(fmi3EnterInitializationMode);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    c->phase = INITIALIZATION;
    c->last_successful_time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance_)
{
    PRECONDITION(fmi3ExitInitializationMode);
    return (fmi3Status)instance_initialize(c);
}

fmi3Status fmi3Terminate(fmi3Instance instance_)
{
    PRECONDITION(fmi3Terminate);
    c->phase = TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance_)
{
    PRECONDITION(fmi3Reset);
    instance_reset(c);
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance_)
{ PRECONDITION(fmi3EnterEventMode); return not_offered(c, "fmi3EnterEventMode"); }
fmi3Status fmi3EnterStepMode(fmi3Instance instance_)
{ PRECONDITION(fmi3EnterStepMode); return not_offered(c, "fmi3EnterStepMode"); }

/* -- get and set by value reference, scalars ------------------------------------------------------------- */

/* 1 if every variable is a scalar (nValues == nValueReferences), else 0, logged. */
static int scalars(const instance *c, const char *call, size_t nValueReferences, size_t nValues)
{
    if (nValues == nValueReferences) return 1;
    log_printf(c, MODEL_ERROR, "%s: nValues = %zu for %zu value references: every variable is a scalar", call,
               nValues, nValueReferences);
    return 0;
}

#define GETTER(NAME, FMI_TYPE, TYPE_CODE, TYPE_NAME, FIELD, CONVERT)                                           \
    fmi3Status NAME(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n, FMI_TYPE values_[],       \
                    size_t nValues)                                                                            \
    {                                                                                                          \
        PRECONDITION(NAME, ARRAY(n, vr), ARRAY(nValues, values_));                                             \
        if (!scalars(c, #NAME, n, nValues)) return fmi3Error;                                                  \
        values *v = model_values(c->model);                                                                    \
        for (size_t k = 0; k < n; k++) {                                                                       \
            const variable_info *info = variable_of(c, vr[k], TYPE_CODE, TYPE_NAME, #NAME);                    \
            if (info == NULL) return fmi3Error;                                                                \
            values_[k] = CONVERT(v->FIELD[info->slot]);                                                        \
        }                                                                                                      \
        return fmi3OK;                                                                                         \
    }

/* All of vr checked (VALID: the value k too) before any value is applied: a refused call changes nothing. */
#define SETTER(NAME, FMI_TYPE, TYPE_CODE, TYPE_NAME, VALID, APPLY)                                             \
    fmi3Status NAME(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n, const FMI_TYPE values_[], \
                    size_t nValues)                                                                            \
    {                                                                                                          \
        PRECONDITION(NAME, ARRAY(n, vr), ARRAY(nValues, values_));                                             \
        if (!scalars(c, #NAME, n, nValues)) return fmi3Error;                                                  \
        values *v = model_values(c->model);                                                                    \
        for (size_t k = 0; k < n; k++) {                                                                       \
            const variable_info *info = settable_variable(c, vr[k], TYPE_CODE, TYPE_NAME, #NAME);              \
            if (info == NULL || !(VALID)) return fmi3Error;                                                    \
        }                                                                                                      \
        for (size_t k = 0; k < n; k++) {                                                                       \
            int slot = VARIABLES[vr[k]].slot;                                                                  \
            APPLY;                                                                                             \
            value_given(c, vr[k]);                                                                             \
        }                                                                                                      \
        values_changed(c);                                                                                     \
        return fmi3OK;                                                                                         \
    }

#define AS_IS(x) (x)
#define AS_BOOL(x) ((x) != 0)

GETTER(fmi3GetFloat64, fmi3Float64, TYPE_REAL, "Float64", r, AS_IS)
GETTER(fmi3GetInt32, fmi3Int32, TYPE_INTEGER, "Int32", i, AS_IS)
GETTER(fmi3GetBoolean, fmi3Boolean, TYPE_BOOLEAN, "Boolean", b, AS_BOOL)
GETTER(fmi3GetString, fmi3String, TYPE_STRING, "String", s, AS_IS)
SETTER(fmi3SetFloat64, fmi3Float64, TYPE_REAL, "Float64", 1, v->r[slot] = values_[k])
SETTER(fmi3SetInt32, fmi3Int32, TYPE_INTEGER, "Int32", 1, v->i[slot] = values_[k])
SETTER(fmi3SetBoolean, fmi3Boolean, TYPE_BOOLEAN, "Boolean", 1, v->b[slot] = values_[k] ? 1 : 0)
SETTER(fmi3SetString, fmi3String, TYPE_STRING, "String", string_fits(c, info, values_[k], "fmi3SetString"),
       copy_string(v->s[slot], values_[k] ? values_[k] : ""))

/* The types this FMU has no variable of: any value reference is refused. */
static fmi3Status no_variable_of(instance *c, const char *call, const fmi3ValueReference vr[], size_t n)
{
    if (n == 0) return fmi3OK;
    log_printf(c, MODEL_ERROR, "%s: no variable of this type with valueReference %u", call, (unsigned)vr[0]);
    return fmi3Error;
}

#define NO_VARIABLE(NAME, TYPE, CONST)                                                                         \
    fmi3Status NAME(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n, CONST TYPE values_[],     \
                    size_t nValues)                                                                            \
    {                                                                                                          \
        PRECONDITION(NAME, ARRAY(n, vr));                                                                      \
        (void)values_; (void)nValues;                                                                          \
        return no_variable_of(c, #NAME, vr, n);                                                                \
    }

NO_VARIABLE(fmi3GetFloat32, fmi3Float32, )
NO_VARIABLE(fmi3GetInt8, fmi3Int8, )
NO_VARIABLE(fmi3GetUInt8, fmi3UInt8, )
NO_VARIABLE(fmi3GetInt16, fmi3Int16, )
NO_VARIABLE(fmi3GetUInt16, fmi3UInt16, )
NO_VARIABLE(fmi3GetUInt32, fmi3UInt32, )
NO_VARIABLE(fmi3GetInt64, fmi3Int64, )
NO_VARIABLE(fmi3GetUInt64, fmi3UInt64, )
NO_VARIABLE(fmi3SetFloat32, fmi3Float32, const)
NO_VARIABLE(fmi3SetInt8, fmi3Int8, const)
NO_VARIABLE(fmi3SetUInt8, fmi3UInt8, const)
NO_VARIABLE(fmi3SetInt16, fmi3Int16, const)
NO_VARIABLE(fmi3SetUInt16, fmi3UInt16, const)
NO_VARIABLE(fmi3SetUInt32, fmi3UInt32, const)
NO_VARIABLE(fmi3SetInt64, fmi3Int64, const)
NO_VARIABLE(fmi3SetUInt64, fmi3UInt64, const)

fmi3Status fmi3GetBinary(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n, size_t sizes[],
                         fmi3Binary values_[], size_t nValues)
{
    PRECONDITION(fmi3GetBinary, ARRAY(n, vr));
    (void)sizes; (void)values_; (void)nValues;
    return no_variable_of(c, "fmi3GetBinary", vr, n);
}
fmi3Status fmi3SetBinary(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n, const size_t sizes[],
                         const fmi3Binary values_[], size_t nValues)
{
    PRECONDITION(fmi3SetBinary, ARRAY(n, vr));
    (void)sizes; (void)values_; (void)nValues;
    return no_variable_of(c, "fmi3SetBinary", vr, n);
}
fmi3Status fmi3GetClock(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n, fmi3Clock values_[])
{ PRECONDITION(fmi3GetClock, ARRAY(n, vr)); (void)values_; return no_variable_of(c, "fmi3GetClock", vr, n); }
fmi3Status fmi3SetClock(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n, const fmi3Clock values_[])
{ PRECONDITION(fmi3SetClock, ARRAY(n, vr)); (void)values_; return no_variable_of(c, "fmi3SetClock", vr, n); }

/* -- the step ------------------------------------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance instance_, fmi3Float64 t, fmi3Float64 h,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    PRECONDITION(fmi3DoStep, ARG(eventHandlingNeeded), ARG(terminateSimulation), ARG(earlyReturn),
                 ARG(lastSuccessfulTime));
    (void)noSetFMUStatePriorToCurrentPoint;
    int status = instance_do_step(c, t, h);
    *eventHandlingNeeded = false;
    *earlyReturn = false;
    *terminateSimulation = false;
    *lastSuccessfulTime = c->last_successful_time;  /* t + h, or refused: the end of the last step completed */
    return (fmi3Status)status;
}

/* -- FMU state (instance.c) ----------------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance_, fmi3FMUState *state)
{
    PRECONDITION(fmi3GetFMUState, ARG(state));
    return (fmi3Status)state_get(c, state, "fmi3GetFMUState");
}

fmi3Status fmi3SetFMUState(fmi3Instance instance_, fmi3FMUState state)
{
    PRECONDITION(fmi3SetFMUState);
    return (fmi3Status)state_set(c, state, "fmi3SetFMUState");
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance_, fmi3FMUState *state)
{
    PRECONDITION(fmi3FreeFMUState, ARG(state));
    return (fmi3Status)state_free(c, state, "fmi3FreeFMUState");
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance_, fmi3FMUState state, size_t *size)
{
    PRECONDITION(fmi3SerializedFMUStateSize, ARG(size));
    return (fmi3Status)state_serialized_size(c, state, size, "fmi3SerializedFMUStateSize");
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance_, fmi3FMUState state, fmi3Byte bytes[], size_t size)
{
    PRECONDITION(fmi3SerializeFMUState, ARG(bytes));
    return (fmi3Status)state_serialize(c, state, bytes, size, "fmi3SerializeFMUState");
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance_, const fmi3Byte bytes[], size_t size, fmi3FMUState *state)
{
    PRECONDITION(fmi3DeserializeFMUState, ARRAY(size, bytes), ARG(state));
    return (fmi3Status)state_deserialize(c, bytes, size, state, "fmi3DeserializeFMUState");
}

/* -- what these FMUs do not offer ------------------------------------------------------------------------ */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance_, fmi3ValueReference vr, size_t *n)
{
    PRECONDITION(fmi3GetNumberOfVariableDependencies);
    (void)vr;
    (void)n;
    return not_offered(c, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance_, fmi3ValueReference dependent, size_t elements[],
                                       fmi3ValueReference independents[], size_t independentElements[],
                                       fmi3DependencyKind kinds[], size_t n)
{
    PRECONDITION(fmi3GetVariableDependencies);
    (void)dependent; (void)elements; (void)independents; (void)independentElements; (void)kinds; (void)n;
    return not_offered(c, "fmi3GetVariableDependencies");
}

#define DERIVATIVE(NAME)                                                                                       \
    fmi3Status NAME(fmi3Instance instance_, const fmi3ValueReference unknowns[], size_t nUnknowns,             \
                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, \
                    fmi3Float64 sensitivity[], size_t nSensitivity)                                            \
    {                                                                                                          \
        (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;                 \
        (void)sensitivity; (void)nSensitivity;                                                                 \
        PRECONDITION(NAME);                                                                                    \
        return not_offered(c, #NAME);                                                                          \
    }
DERIVATIVE(fmi3GetDirectionalDerivative)
DERIVATIVE(fmi3GetAdjointDerivative)

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance_)
{ PRECONDITION(fmi3EnterConfigurationMode); return not_offered(c, "fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance_)
{ PRECONDITION(fmi3ExitConfigurationMode); return not_offered(c, "fmi3ExitConfigurationMode"); }

/* Clocks (none declared). */
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    PRECONDITION(fmi3GetIntervalDecimal, ARRAY(n, vr));
    (void)intervals;
    (void)qualifiers;
    return no_variable_of(c, "fmi3GetIntervalDecimal", vr, n);
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    PRECONDITION(fmi3GetIntervalFraction, ARRAY(n, vr));
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return no_variable_of(c, "fmi3GetIntervalFraction", vr, n);
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n, fmi3Float64 shifts[])
{
    PRECONDITION(fmi3GetShiftDecimal, ARRAY(n, vr));
    (void)shifts;
    return no_variable_of(c, "fmi3GetShiftDecimal", vr, n);
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    PRECONDITION(fmi3GetShiftFraction, ARRAY(n, vr));
    (void)counters;
    (void)resolutions;
    return no_variable_of(c, "fmi3GetShiftFraction", vr, n);
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n,
                                  const fmi3Float64 intervals[])
{
    PRECONDITION(fmi3SetIntervalDecimal, ARRAY(n, vr));
    (void)intervals;
    return no_variable_of(c, "fmi3SetIntervalDecimal", vr, n);
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    PRECONDITION(fmi3SetIntervalFraction, ARRAY(n, vr));
    (void)counters;
    (void)resolutions;
    return no_variable_of(c, "fmi3SetIntervalFraction", vr, n);
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n,
                               const fmi3Float64 shifts[])
{
    PRECONDITION(fmi3SetShiftDecimal, ARRAY(n, vr));
    (void)shifts;
    return no_variable_of(c, "fmi3SetShiftDecimal", vr, n);
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    PRECONDITION(fmi3SetShiftFraction, ARRAY(n, vr));
    (void)counters;
    (void)resolutions;
    return no_variable_of(c, "fmi3SetShiftFraction", vr, n);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance_)
{ PRECONDITION(fmi3EvaluateDiscreteStates); return not_offered(c, "fmi3EvaluateDiscreteStates"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance_, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    PRECONDITION(fmi3UpdateDiscreteStates);
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsChanged; (void)valuesChanged;
    (void)nextEventTimeDefined; (void)nextEventTime;
    return not_offered(c, "fmi3UpdateDiscreteStates");
}

/* Model Exchange (never instantiated). */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance_)
{ PRECONDITION(fmi3EnterContinuousTimeMode); return not_offered(c, "fmi3EnterContinuousTimeMode"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance_, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    PRECONDITION(fmi3CompletedIntegratorStep);
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return not_offered(c, "fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance instance_, fmi3Float64 time)
{ PRECONDITION(fmi3SetTime); (void)time; return not_offered(c, "fmi3SetTime"); }

#define STATE_VECTOR(NAME, CONST)                                                                              \
    fmi3Status NAME(fmi3Instance instance_, CONST fmi3Float64 values[], size_t n)                              \
    {                                                                                                          \
        (void)values; (void)n;                                                                                 \
        PRECONDITION(NAME);                                                                                    \
        return not_offered(c, #NAME);                                                                          \
    }
STATE_VECTOR(fmi3SetContinuousStates, const)
STATE_VECTOR(fmi3GetContinuousStateDerivatives, )
STATE_VECTOR(fmi3GetEventIndicators, )
STATE_VECTOR(fmi3GetContinuousStates, )
STATE_VECTOR(fmi3GetNominalsOfContinuousStates, )

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance_, size_t *n)
{ PRECONDITION(fmi3GetNumberOfEventIndicators); (void)n; return not_offered(c, "fmi3GetNumberOfEventIndicators"); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance_, size_t *n)
{ PRECONDITION(fmi3GetNumberOfContinuousStates); (void)n; return not_offered(c, "fmi3GetNumberOfContinuousStates"); }

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance_, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    PRECONDITION(fmi3GetOutputDerivatives);
    (void)vr;
    (void)n;
    (void)orders;
    (void)values;
    (void)nValues;
    return not_offered(c, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance_, fmi3ValueReference clock, fmi3Float64 activationTime)
{
    PRECONDITION(fmi3ActivateModelPartition);
    (void)clock;
    (void)activationTime;
    return not_offered(c, "fmi3ActivateModelPartition");
}
