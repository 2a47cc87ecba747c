/* A small, generic FMI 2.0 co-simulation host: proves an FMU runs outside any Python process.
 *
 * usage: fmi2_host [-F] -m MODEL_IDENTIFIER -g GUID -s STEP_SIZE -n STEPS -o VR[,VR...] FMU_DIR [T:VR=VALUE ...]
 *
 *   FMU_DIR   the extracted FMU (holds modelDescription.xml, binaries/, resources/)
 *   -o        value references of the Real variables printed as CSV after initialization
 *             and after every step: time,vr<VR>,...
 *   -F        do not call pythonfmu's finalizePythonInterpreter() before exit, as third-party hosts don't
 *   T:VR=V    a start value set before initialization; T is r (Real), i (Integer),
 *             b (Boolean, 0 or 1) or s (String), e.g. r:12=0.5 s:10=rk4
 *
 * Exit status: 0 on success, 1 on a usage or loading error, 2 when the FMU returns fmi2Discard,
 * fmi2Error, fmi2Fatal or fmi2Pending (the message names the call, the status and the time).
 * Build: cc -std=c99 -Wall -I <fmpy>/c-code -o fmi2_host fmi2_host.c -ldl
 * Windows (the FMU's binaries/win64 DLL): x86_64-w64-mingw32-gcc -std=c99 -Wall -I <fmpy>/c-code -o fmi2_host.exe fmi2_host.c
 */
#define _XOPEN_SOURCE 700 /* realpath, getopt */

#include "fmi2FunctionTypes.h"

typedef fmi2ValueReference ValueReference;
#define HOST_NAME "fmi2_host"
#define HOST_TOKEN_NAME "GUID"
#include "host_args.h"

#ifdef _WIN32
#define PLATFORM "win64"
#else
#define PLATFORM "linux64"
#endif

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
    fmi2DoStepTYPE *DoStep;
    void (*finalize_python)(void); /* pythonfmu only, optional: see host_exit() */
} Fmi2Api;

static Fmi2Api api; /* the FMU's functions, set by load_api */

static const char *status_name(fmi2Status status)
{
    static const char *names[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"};
    return status <= fmi2Pending ? names[status] : "an unknown status";
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s %s: ", instance ? instance : "?", status_name(status), category ? category : "");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void load_api(const char *fmu_dir, const char *model_id)
{
    void *library = open_fmu_binary(fmu_dir, PLATFORM, model_id);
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
    api.DoStep = symbol(library, "fmi2DoStep");
    *(void **)&api.finalize_python = library_symbol(library, "finalizePythonInterpreter");
}

/* file:// URI of FMU_DIR/resources. pythonfmu 0.7 decodes only %20, so only spaces are escaped. */
static void resource_uri(const char *fmu_dir, char *uri, size_t size)
{
    char absolute[PATH_MAX];
    if (absolute_path(fmu_dir, absolute) == NULL)
        fail("cannot resolve the FMU folder %s", fmu_dir);
    strcpy(uri, "file://");
    char *end = uri + strlen(uri);
    for (const char *c = absolute; *c; c++) {
        if (end + 3 + sizeof "/resources" > uri + size)
            fail("the FMU folder path is too long: %s", absolute);
        if (*c == ' ') {
            memcpy(end, "%20", 3);
            end += 3;
        } else {
            *end++ = *c;
        }
    }
    strcpy(end, "/resources");
}

/* pythonfmu finalizes its embedded interpreter in a library destructor, which runs at exit after
 * the static destructors of C++ extension modules (scipy's _uarray) have already run: Py_Finalize
 * then frees their objects twice (SIGSEGV after all output is written). Finalizing explicitly,
 * while every library is intact, avoids it. Call once, after the last instance is freed. */
static int finalize = 1; /* main clears it for -F */

/* Finalizes the interpreter (unless -F) and exits with status. */
static void host_exit(int status)
{
    if (finalize && api.finalize_python)
        api.finalize_python();
    exit(status);
}

/* Exits with status 2 unless status is fmi2OK or fmi2Warning; frees the instance unless fmi2Fatal. */
static void check(fmi2Status status, const char *call, double time, fmi2Component c)
{
    if (status == fmi2OK || status == fmi2Warning)
        return;
    fprintf(stderr, "fmi2_host: %s at t = %g s returned %s\n", call, time, status_name(status));
    if (status != fmi2Fatal)
        api.FreeInstance(c);
    host_exit(2);
}

static fmi2Status assign(fmi2Component c, const Assignment *a)
{
    fmi2Integer integer = (fmi2Integer)a->number;
    fmi2Boolean boolean = a->number != 0;
    switch (a->type) {
    case 'r': return api.SetReal(c, &a->vr, 1, &a->number);
    case 'i': return api.SetInteger(c, &a->vr, 1, &integer);
    case 'b': return api.SetBoolean(c, &a->vr, 1, &boolean);
    default: return api.SetString(c, &a->vr, 1, &a->text);
    }
}

static void print_row(fmi2Component c, const Options *options, double time)
{
    fmi2Real values[MAX_OUTPUTS];
    check(api.GetReal(c, options->outputs, options->n_outputs, values), "fmi2GetReal", time, c);
    print_values(time, values, options->n_outputs);
}

int main(int argc, char **argv)
{
    Options options = parse_options(argc, argv, "Fm:g:s:n:o:");
    finalize = !options.keep_python;
    setvbuf(stdout, NULL, _IOLBF, 0); /* every row is out even if the FMU crashes the process later */
    load_api(options.fmu_dir, options.model_id);

    char uri[PATH_MAX + 32];
    resource_uri(options.fmu_dir, uri, sizeof uri);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = api.Instantiate("host", fmi2CoSimulation, options.token, uri, &callbacks, fmi2False, fmi2True);
    if (c == NULL)
        fail("fmi2Instantiate failed for %s (resources %s)", options.model_id, uri);

    for (int k = 0; k < options.n_assignments; k++)
        check(assign(c, &options.assignments[k]), options.assignments[k].arg, 0.0, c);
    check(api.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", 0.0, c);
    check(api.EnterInitializationMode(c), "fmi2EnterInitializationMode", 0.0, c);
    check(api.ExitInitializationMode(c), "fmi2ExitInitializationMode", 0.0, c);

    print_header(&options);
    print_row(c, &options, 0.0);
    for (long k = 0; k < options.steps; k++) {
        double time = k * options.step_size;
        check(api.DoStep(c, time, options.step_size, fmi2True), "fmi2DoStep", time, c);
        print_row(c, &options, (k + 1) * options.step_size);
    }
    check(api.Terminate(c), "fmi2Terminate", options.steps * options.step_size, c);
    api.FreeInstance(c);
    host_exit(0);
}
