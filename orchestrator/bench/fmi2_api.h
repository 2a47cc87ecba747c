/* The FMI 2.0 co-simulation functions a host calls, found by name in an FMU's loaded binary, and a logger: what the
 * project's C hosts share, orchestrator/bench/loop_host.c (the bench's floor) and tests/fmu/c_host/fmi2_host.c (the
 * tests' host, which includes it from here: this folder ships with the package, the tests do not).
 *
 * Before including it a host includes its FMI 2.0 headers (fmi2Functions.h or fmi2FunctionTypes.h), stdio.h and
 * stdarg.h, and defines
 *   static void *symbol(void *library, const char *name)   the address of name in library, never NULL (the host
 *                                                          fails naming the function when the binary has none)
 * Only static functions, no mutable globals.
 */
#ifndef FMI2_API_H
#define FMI2_API_H

typedef struct {
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2SetStringTYPE *SetString;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2DoStepTYPE *DoStep;
} Fmi2Api;

/* The functions of the loaded FMI 2.0 binary `library`. */
static Fmi2Api fmi2_api(void *library)
{
    Fmi2Api api;
    api.Instantiate = symbol(library, "fmi2Instantiate");
    api.FreeInstance = symbol(library, "fmi2FreeInstance");
    api.SetupExperiment = symbol(library, "fmi2SetupExperiment");
    api.EnterInitializationMode = symbol(library, "fmi2EnterInitializationMode");
    api.ExitInitializationMode = symbol(library, "fmi2ExitInitializationMode");
    api.Terminate = symbol(library, "fmi2Terminate");
    api.SetReal = symbol(library, "fmi2SetReal");
    api.SetInteger = symbol(library, "fmi2SetInteger");
    api.SetBoolean = symbol(library, "fmi2SetBoolean");
    api.SetString = symbol(library, "fmi2SetString");
    api.GetReal = symbol(library, "fmi2GetReal");
    api.GetInteger = symbol(library, "fmi2GetInteger");
    api.DoStep = symbol(library, "fmi2DoStep");
    return api;
}

/* "fmi2OK", ... for messages. */
static const char *fmi2_status_name(fmi2Status status)
{
    static const char *names[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"};
    return status <= fmi2Pending ? names[status] : "an unknown status";
}

/* The FMU's messages on stderr: "[instance] status category: message". */
static void fmi2_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                        fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s %s: ", instance ? instance : "?", fmi2_status_name(status), category ? category : "");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

#endif
