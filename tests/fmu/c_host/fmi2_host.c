/* A small, generic FMI 2.0 co-simulation host: proves an FMU runs outside any Python process.
 *
 * usage: fmi2_host [-F] -m MODEL_IDENTIFIER -g GUID -s STEP_SIZE -n STEPS -o VR[,VR...] [-t product|sum|jitter]
 *                  [-L FMU2_DIR -M MODEL2 -G GUID2 -O VR[,VR...] -c OUT:IN[,...] -C OUT:IN[,...] [-J]]
 *                  FMU_DIR [T:VR=VALUE ...] [2:T:VR=VALUE ...]
 *
 *   FMU_DIR   the extracted FMU (holds modelDescription.xml, binaries/, resources/)
 *   -o        value references of the Real variables printed as CSV after initialization
 *             and after every step: time,vr<VR>,...
 *   -t        the time passed to fmi2DoStep: product t = k h (the default), sum t += h (as most hosts count),
 *             jitter k h moved by up to 3 ulps
 *   -F        do not call pythonfmu's finalizePythonInterpreter() before exit, as third-party hosts don't
 *   T:VR=V    a start value set before initialization; T is r (Real), i (Integer),
 *             b (Boolean, 0 or 1) or s (String), e.g. r:12=0.5 s:10=rk4; 2:T:VR=V for the second FMU
 *   -L        a closed loop with the second FMU extracted in FMU2_DIR (-M, -G: its identifier and GUID; -O: its
 *             outputs printed after the first's, as vr2.<VR>): -c OUT:IN sets the second FMU's Real input IN from
 *             the first's output OUT, -C the first's from the second's. Each step, as orchestrator/cosim/master.py:
 *             Gauss-Seidel (the first FMU's inputs, its step, then the second's) or with -J Jacobi (both FMUs'
 *             inputs from the values at t, both steps).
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

#include "../../../orchestrator/bench/fmi2_api.h" /* the FMI 2.0 function table and logger, shared with the bench */

typedef struct {
    Fmi2Api api;
    void (*finalize_python)(void); /* pythonfmu only, optional: see host_exit() */
    fmi2Component c;
} Fmu;

static Fmu fmus[2]; /* the FMUs' functions and instances: host_exit finalizes through the first */

/* FMU_DIR's binary loaded: its FMI functions, and pythonfmu's finalizePythonInterpreter where it has one. */
static void load(Fmu *fmu, const char *fmu_dir, const char *model_id)
{
    void *library = open_fmu_binary(fmu_dir, PLATFORM, model_id);
    fmu->api = fmi2_api(library);
    *(void **)&fmu->finalize_python = library_symbol(library, "finalizePythonInterpreter");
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
    if (finalize && fmus[0].finalize_python)
        fmus[0].finalize_python();
    exit(status);
}

/* Exits with status 2 unless status is fmi2OK or fmi2Warning; frees the instances unless fmi2Fatal. */
static void check(fmi2Status status, const char *call, double time)
{
    if (status == fmi2OK || status == fmi2Warning)
        return;
    fprintf(stderr, "fmi2_host: %s at t = %g s returned %s\n", call, time, fmi2_status_name(status));
    if (status != fmi2Fatal)
        for (int f = 0; f < 2; f++)
            if (fmus[f].c) fmus[f].api.FreeInstance(fmus[f].c);
    host_exit(2);
}

static fmi2Status assign(const Fmu *fmu, const Assignment *a)
{
    fmi2Integer integer = (fmi2Integer)a->number;
    fmi2Boolean boolean = a->number != 0;
    switch (a->type) {
    case 'r': return fmu->api.SetReal(fmu->c, &a->vr, 1, &a->number);
    case 'i': return fmu->api.SetInteger(fmu->c, &a->vr, 1, &integer);
    case 'b': return fmu->api.SetBoolean(fmu->c, &a->vr, 1, &boolean);
    default: return fmu->api.SetString(fmu->c, &a->vr, 1, &a->text);
    }
}

/* Loads, instantiates and initializes one FMU with its start values. */
static void start(Fmu *fmu, const FmuOptions *options)
{
    load(fmu, options->fmu_dir, options->model_id);
    char uri[PATH_MAX + 32];
    resource_uri(options->fmu_dir, uri, sizeof uri);
    static const fmi2CallbackFunctions callbacks = {fmi2_logger, calloc, free, NULL, NULL};
    fmu->c = fmu->api.Instantiate("host", fmi2CoSimulation, options->token, uri, &callbacks, fmi2False, fmi2True);
    if (fmu->c == NULL)
        fail("fmi2Instantiate failed for %s (resources %s)", options->model_id, uri);
    for (int k = 0; k < options->n_assignments; k++)
        check(assign(fmu, &options->assignments[k]), options->assignments[k].arg, 0.0);
    check(fmu->api.SetupExperiment(fmu->c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", 0.0);
    check(fmu->api.EnterInitializationMode(fmu->c), "fmi2EnterInitializationMode", 0.0);
    check(fmu->api.ExitInitializationMode(fmu->c), "fmi2ExitInitializationMode", 0.0);
}

/* The outputs of one FMU: the printed ones into printed, the connected ones (read from `other`) into linked. */
static void read_outputs(const Fmu *fmu, const FmuOptions *options, const FmuOptions *other, double time,
                         fmi2Real *printed, fmi2Real *linked)
{
    if (options->n_outputs)
        check(fmu->api.GetReal(fmu->c, options->outputs, options->n_outputs, printed), "fmi2GetReal", time);
    for (size_t k = 0; other && k < other->n_inputs; k++)
        check(fmu->api.GetReal(fmu->c, &other->inputs[k].from, 1, &linked[k]), "fmi2GetReal", time);
}

/* The connected inputs of one FMU from the values linked[] read from the other. */
static void write_inputs(const Fmu *fmu, const FmuOptions *options, const fmi2Real *linked, double time)
{
    for (size_t k = 0; k < options->n_inputs; k++)
        check(fmu->api.SetReal(fmu->c, &options->inputs[k].to, 1, &linked[k]), "fmi2SetReal", time);
}

int main(int argc, char **argv)
{
    Options options = parse_options(argc, argv, "Fm:g:s:n:o:t:L:M:G:O:c:C:J");
    int n = options.n_fmus;
    finalize = !options.keep_python;
    setvbuf(stdout, NULL, _IOLBF, 0); /* every row is out even if the FMU crashes the process later */
    for (int f = 0; f < n; f++)
        start(&fmus[f], &options.fmus[f]);

    /* printed[f]: FMU f's printed outputs; linked[f]: the other FMU's outputs into FMU f's inputs */
    fmi2Real printed[2][MAX_OUTPUTS], linked[2][MAX_CONNECTIONS], now[2][MAX_CONNECTIONS];
    const FmuOptions *opts = options.fmus;
    print_header(&options);
    printf("0");
    for (int f = 0; f < n; f++) {
        read_outputs(&fmus[f], &opts[f], n == 2 ? &opts[1 - f] : NULL, 0.0, printed[f], linked[1 - f]);
        print_values(printed[f], opts[f].n_outputs);
    }
    putchar('\n');
    double sum = 0.0, time = 0.0;
    for (long k = 0; k < options.steps; k++) {
        time = host_time(options.time_mode, k, options.step_size, &sum);
        memcpy(now, linked, sizeof now);  /* Jacobi: every FMU's inputs from the values at t */
        for (int f = 0; f < n; f++) {
            write_inputs(&fmus[f], &opts[f], options.jacobi ? now[f] : linked[f], time);
            check(fmus[f].api.DoStep(fmus[f].c, time, options.step_size, fmi2True), "fmi2DoStep", time);
            read_outputs(&fmus[f], &opts[f], n == 2 ? &opts[1 - f] : NULL, time, printed[f], linked[1 - f]);
        }
        printf("%.17g", host_time(options.time_mode, k + 1, options.step_size, &(double){sum}));
        for (int f = 0; f < n; f++)
            print_values(printed[f], opts[f].n_outputs);
        putchar('\n');
    }
    for (int f = 0; f < n; f++) {
        check(fmus[f].api.Terminate(fmus[f].c), "fmi2Terminate", time);
        fmus[f].api.FreeInstance(fmus[f].c);
        fmus[f].c = NULL;
    }
    host_exit(0);
}
