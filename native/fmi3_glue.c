/* FMI 3.0 co-simulation glue: a translation over the FMI 2.0 glue (fmi2_glue.c, compiled into this file with
   its functions kept internal), so that both versions share every check, message and FMU-state rule.

   An FMI 3.0 instance wraps an FMI 2.0 one: fmi3InstantiateCoSimulation creates it (the resource path as a file
   URI) with callbacks that route its log to the FMI 3.0 logger (the FMI 2.0 function names in the messages renamed to the FMI 3.0 calls),
   Float64 / Int32 / Boolean / String get and set map onto Real / Integer / Boolean / String (scalars only:
   nValues must equal nValueReferences), fmi3DoStep onto fmi2DoStep with eventHandlingNeeded and earlyReturn
   false (the FMUs have no events and never return early), terminateSimulation true when the instance cannot go
   on (fmi2Error), lastSuccessfulTime the step's end or, refused, its start. The FMU state functions are the
   FMI 2.0 glue's: a serialized state of the FMI 2.0 twin is refused (another instantiation token).
   No event mode, no clocks (docs/other_tools.md), no Model Exchange or Scheduled Execution. No mutable globals. */
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2TypesPlatform.h"
#include "fmi2FunctionTypes.h"
#define fmi2Functions_h /* fmi2Functions.h would export the FMI 2.0 functions: they stay hidden here */
#define fmi2Version "2.0"
#include "fmi2_glue.c"

#include "fmi3Functions.h"

typedef struct {
    fmi2Component inner;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
} instance3;

/* -- the log: FMI 2.0 messages under their FMI 3.0 names ------------------------------------------------- */

static const char *const RENAMED[][2] = {
    {"fmi2Instantiate", "fmi3InstantiateCoSimulation"}, {"fmi2ExitInitializationMode", "fmi3ExitInitializationMode"},
    {"fmi2GetReal", "fmi3GetFloat64"}, {"fmi2SetReal", "fmi3SetFloat64"}, {"fmi2GetInteger", "fmi3GetInt32"},
    {"fmi2SetInteger", "fmi3SetInt32"}, {"fmi2GetBoolean", "fmi3GetBoolean"}, {"fmi2SetBoolean", "fmi3SetBoolean"},
    {"fmi2GetString", "fmi3GetString"}, {"fmi2SetString", "fmi3SetString"}, {"fmi2DoStep", "fmi3DoStep"},
    {"fmi2GetFMUstate", "fmi3GetFMUState"}, {"fmi2SetFMUstate", "fmi3SetFMUState"},
    {"fmi2FreeFMUstate", "fmi3FreeFMUState"}, {"fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"},
    {"fmi2SerializeFMUstate", "fmi3SerializeFMUState"}, {"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"},
    {"no Real variable", "no Float64 variable"}, {"no Integer variable", "no Int32 variable"},
};

/* text with the first of RENAMED's names it holds renamed (a message names one call) into out. */
static void renamed(const char *text, char *out, size_t size)
{
    for (size_t k = 0; k < sizeof RENAMED / sizeof RENAMED[0]; k++) {
        const char *at = strstr(text, RENAMED[k][0]);
        if (at == NULL) continue;
        snprintf(out, size, "%.*s%s%s", (int)(at - text), text, RENAMED[k][1], at + strlen(RENAMED[k][0]));
        return;
    }
    snprintf(out, size, "%s", text);
}

static void log3(const instance3 *c, fmi3Status status, const char *category, const char *message)
{
    if (c->log_message) c->log_message(c->environment, status, category, message);
}

/* The FMI 2.0 glue's logger callback: its message is a format (log_text doubled the '%'). */
static void inner_logger(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status,
                         fmi2String category, fmi2String format, ...)
{
    char text[2048], message[2048];
    va_list args;
    (void)name;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    renamed(text, message, sizeof message);
    log3(environment, (fmi3Status)status, category, message);
}

static void *allocate(size_t n, size_t size) { return calloc(n, size); }

/* FMI 3.0's resourcePath (a native path) as the file URI the FMI 2.0 glue takes (configuration.c decodes it:
   '%' escaped); NULL for NULL or no memory. The caller frees it. */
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

static fmi3Status refuse(fmi3Instance instance, const char *call, const char *why)
{
    char text[300];
    snprintf(text, sizeof text, "%s: %s", call, why);
    log3(instance, fmi3Error, "logStatusError", text);
    return fmi3Error;
}

static fmi3Status not_offered(fmi3Instance instance, const char *call)
{
    return refuse(instance, call, "not supported by this FMU (co-simulation without event mode or clocks)");
}

#define INNER(instance) (((instance3 *)(instance))->inner)

/* -- instances ------------------------------------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n, const fmi3String categories[])
{
    (void)instance; (void)loggingOn; (void)n; (void)categories;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment environment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback update)
{
    (void)earlyReturnAllowed; (void)required; (void)nRequired; (void)update;
    instance3 *c = calloc(1, sizeof *c);
    if (c == NULL) return NULL;
    c->environment = environment;
    c->log_message = logMessage;
    if (eventModeUsed) {
        refuse(c, "fmi3InstantiateCoSimulation", "eventModeUsed: this FMU has no event mode (hasEventMode = false)");
        free(c);
        return NULL;
    }
    const fmi2CallbackFunctions callbacks = {inner_logger, allocate, free, NULL, c};
    char *resources = resource_uri(resourcePath);
    c->inner = fmi2Instantiate(name, fmi2CoSimulation, token, resources, &callbacks, visible, loggingOn);
    free(resources);
    if (c->inner == NULL) {
        free(c);
        return NULL;
    }
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage)
{
    (void)name; (void)token; (void)resourcePath; (void)visible; (void)loggingOn;
    instance3 probe = {NULL, environment, logMessage};
    refuse(&probe, "fmi3InstantiateModelExchange", MODEL_IDENTIFIER " is a co-simulation FMU only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)name; (void)token; (void)resourcePath; (void)visible; (void)loggingOn; (void)clockUpdate;
    (void)lockPreemption; (void)unlockPreemption;
    instance3 probe = {NULL, environment, logMessage};
    refuse(&probe, "fmi3InstantiateScheduledExecution", MODEL_IDENTIFIER " is a co-simulation FMU only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    if (instance == NULL) return;
    fmi2FreeInstance(INNER(instance));
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    fmi2Status status = fmi2SetupExperiment(INNER(instance), toleranceDefined, tolerance, startTime,
                                            stopTimeDefined, stopTime);
    return (fmi3Status)(status == fmi2OK ? fmi2EnterInitializationMode(INNER(instance)) : status);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    return (fmi3Status)fmi2ExitInitializationMode(INNER(instance));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return not_offered(instance, "fmi3EnterEventMode"); }
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { return not_offered(instance, "fmi3EnterStepMode"); }
fmi3Status fmi3Terminate(fmi3Instance instance) { return (fmi3Status)fmi2Terminate(INNER(instance)); }
fmi3Status fmi3Reset(fmi3Instance instance) { return (fmi3Status)fmi2Reset(INNER(instance)); }

/* -- get and set: the FMI 2.0 glue's, for scalars -------------------------------------------------------- */

static int scalars(fmi3Instance instance, const char *call, size_t nValueReferences, size_t nValues)
{
    if (nValues == nValueReferences) return 1;
    char text[160];
    snprintf(text, sizeof text, "nValues = %zu for %zu value references: every variable is a scalar", nValues,
             nValueReferences);
    refuse(instance, call, text);
    return 0;
}

#define SAME_LAYOUT(NAME3, TYPE3, NAME2, TYPE2, CONST)                                                          \
    fmi3Status NAME3(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, CONST TYPE3 values[],      \
                     size_t nValues)                                                                           \
    {                                                                                                          \
        _Static_assert(sizeof(TYPE3) == sizeof(TYPE2), #TYPE3 " is " #TYPE2);                                \
        if (!scalars(instance, #NAME3, n, nValues)) return fmi3Error;                                          \
        return (fmi3Status)NAME2(INNER(instance), vr, n, (CONST TYPE2 *)values);                               \
    }

SAME_LAYOUT(fmi3GetFloat64, fmi3Float64, fmi2GetReal, fmi2Real, )
SAME_LAYOUT(fmi3SetFloat64, fmi3Float64, fmi2SetReal, fmi2Real, const)
SAME_LAYOUT(fmi3GetInt32, fmi3Int32, fmi2GetInteger, fmi2Integer, )
SAME_LAYOUT(fmi3SetInt32, fmi3Int32, fmi2SetInteger, fmi2Integer, const)
SAME_LAYOUT(fmi3GetString, fmi3String, fmi2GetString, fmi2String, )
SAME_LAYOUT(fmi3SetString, fmi3String, fmi2SetString, fmi2String, const)

/* fmi3Boolean is a bool, fmi2Boolean an int: one value at a time. */
fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Boolean values[],
                          size_t nValues)
{
    if (!scalars(instance, "fmi3GetBoolean", n, nValues)) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        fmi2Boolean value;
        fmi2Status status = fmi2GetBoolean(INNER(instance), &vr[k], 1, &value);
        if (status != fmi2OK) return (fmi3Status)status;
        values[k] = value != fmi2False;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Boolean values[],
                          size_t nValues)
{
    if (!scalars(instance, "fmi3SetBoolean", n, nValues)) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        fmi2Boolean value = values[k] ? fmi2True : fmi2False;
        fmi2Status status = fmi2SetBoolean(INNER(instance), &vr[k], 1, &value);
        if (status != fmi2OK) return (fmi3Status)status;
    }
    return fmi3OK;
}

/* The types this FMU has no variable of: any value reference is refused. */
static fmi3Status no_variable_of(fmi3Instance instance, const char *call, const fmi3ValueReference vr[], size_t n)
{
    if (n == 0) return fmi3OK;
    char text[120];
    snprintf(text, sizeof text, "no variable of this type with valueReference %u", (unsigned)vr[0]);
    return refuse(instance, call, text);
}

#define NO_VARIABLE(NAME, TYPE, CONST)                                                                         \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, CONST TYPE values[],       \
                    size_t nValues)                                                                            \
    {                                                                                                          \
        (void)values; (void)nValues;                                                                           \
        return no_variable_of(instance, #NAME, vr, n);                                                         \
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

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, size_t sizes[],
                         fmi3Binary values[], size_t nValues)
{ (void)sizes; (void)values; (void)nValues; return no_variable_of(instance, "fmi3GetBinary", vr, n); }
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const size_t sizes[],
                         const fmi3Binary values[], size_t nValues)
{ (void)sizes; (void)values; (void)nValues; return no_variable_of(instance, "fmi3SetBinary", vr, n); }
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Clock values[])
{ (void)values; return no_variable_of(instance, "fmi3GetClock", vr, n); }
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Clock values[])
{ (void)values; return no_variable_of(instance, "fmi3SetClock", vr, n); }

/* -- the step ------------------------------------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    fmi2Status status = fmi2DoStep(INNER(instance), t, h, noSetFMUStatePriorToCurrentPoint);
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (earlyReturn) *earlyReturn = false;
    if (terminateSimulation) *terminateSimulation = status == fmi2Error;  /* not initialized, or failed */
    if (lastSuccessfulTime) *lastSuccessfulTime = status == fmi2OK || status == fmi2Warning ? t + h : t;
    return (fmi3Status)status;
}

/* -- FMU state: the FMI 2.0 glue's ------------------------------------------------------------------------ */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state)
{ return (fmi3Status)fmi2GetFMUstate(INNER(instance), state); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state)
{ return (fmi3Status)fmi2SetFMUstate(INNER(instance), state); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state)
{ return (fmi3Status)fmi2FreeFMUstate(INNER(instance), state); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size)
{ return (fmi3Status)fmi2SerializedFMUstateSize(INNER(instance), state, size); }
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte bytes[], size_t size)
{ return (fmi3Status)fmi2SerializeFMUstate(INNER(instance), state, (fmi2Byte *)bytes, size); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size, fmi3FMUState *state)
{ return (fmi3Status)fmi2DeSerializeFMUstate(INNER(instance), (const fmi2Byte *)bytes, size, state); }

/* -- what these FMUs do not offer ------------------------------------------------------------------------ */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr, size_t *n)
{ (void)vr; (void)n; return not_offered(instance, "fmi3GetNumberOfVariableDependencies"); }
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elements[],
                                       fmi3ValueReference independents[], size_t independentElements[],
                                       fmi3DependencyKind kinds[], size_t n)
{
    (void)dependent; (void)elements; (void)independents; (void)independentElements; (void)kinds; (void)n;
    return not_offered(instance, "fmi3GetVariableDependencies");
}

#define DERIVATIVE(NAME)                                                                                       \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,              \
                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, \
                    fmi3Float64 sensitivity[], size_t nSensitivity)                                            \
    {                                                                                                          \
        (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;                 \
        (void)sensitivity; (void)nSensitivity;                                                                 \
        return not_offered(instance, #NAME);                                                                   \
    }
DERIVATIVE(fmi3GetDirectionalDerivative)
DERIVATIVE(fmi3GetAdjointDerivative)

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{ return not_offered(instance, "fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{ return not_offered(instance, "fmi3ExitConfigurationMode"); }

/* Clocks (none declared). */
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{ (void)intervals; (void)qualifiers; return no_variable_of(instance, "fmi3GetIntervalDecimal", vr, n); }
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{ (void)counters; (void)resolutions; (void)qualifiers; return no_variable_of(instance, "fmi3GetIntervalFraction", vr, n); }
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Float64 shifts[])
{ (void)shifts; return no_variable_of(instance, "fmi3GetShiftDecimal", vr, n); }
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{ (void)counters; (void)resolutions; return no_variable_of(instance, "fmi3GetShiftFraction", vr, n); }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  const fmi3Float64 intervals[])
{ (void)intervals; return no_variable_of(instance, "fmi3SetIntervalDecimal", vr, n); }
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{ (void)counters; (void)resolutions; return no_variable_of(instance, "fmi3SetIntervalFraction", vr, n); }
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                               const fmi3Float64 shifts[])
{ (void)shifts; return no_variable_of(instance, "fmi3SetShiftDecimal", vr, n); }
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{ (void)counters; (void)resolutions; return no_variable_of(instance, "fmi3SetShiftFraction", vr, n); }

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{ return not_offered(instance, "fmi3EvaluateDiscreteStates"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsChanged; (void)valuesChanged;
    (void)nextEventTimeDefined; (void)nextEventTime;
    return not_offered(instance, "fmi3UpdateDiscreteStates");
}

/* Model Exchange (never instantiated). */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{ return not_offered(instance, "fmi3EnterContinuousTimeMode"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return not_offered(instance, "fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{ (void)time; return not_offered(instance, "fmi3SetTime"); }

#define STATE_VECTOR(NAME, CONST)                                                                              \
    fmi3Status NAME(fmi3Instance instance, CONST fmi3Float64 values[], size_t n)                               \
    {                                                                                                          \
        (void)values; (void)n;                                                                                 \
        return not_offered(instance, #NAME);                                                                   \
    }
STATE_VECTOR(fmi3SetContinuousStates, const)
STATE_VECTOR(fmi3GetContinuousStateDerivatives, )
STATE_VECTOR(fmi3GetEventIndicators, )
STATE_VECTOR(fmi3GetContinuousStates, )
STATE_VECTOR(fmi3GetNominalsOfContinuousStates, )

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n)
{ (void)n; return not_offered(instance, "fmi3GetNumberOfEventIndicators"); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n)
{ (void)n; return not_offered(instance, "fmi3GetNumberOfContinuousStates"); }

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{ (void)vr; (void)n; (void)orders; (void)values; (void)nValues; return not_offered(instance, "fmi3GetOutputDerivatives"); }

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clock, fmi3Float64 activationTime)
{ (void)clock; (void)activationTime; return not_offered(instance, "fmi3ActivateModelPartition"); }
