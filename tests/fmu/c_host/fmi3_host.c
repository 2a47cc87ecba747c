/* A small, generic FMI 3.0 co-simulation host, fmi2_host.c's sibling (the same command line, FMI 3.0 calls):
 * proves an FMI 3.0 FMU runs outside any Python process.
 *
 * usage: fmi3_host -m MODEL_IDENTIFIER -g INSTANTIATION_TOKEN -s STEP_SIZE -n STEPS -o VR[,VR...]
 *                  [-t product|sum|jitter] [-L FMU2_DIR -M MODEL2 -G TOKEN2 -O VR[,VR...] -c OUT:IN[,...]
 *                  -C OUT:IN[,...] [-J]] FMU_DIR [T:VR=VALUE ...] [2:T:VR=VALUE ...]
 *
 *   -o        value references of the Float64 variables printed as CSV after initialization and after every step
 *   T:VR=V    a start value set before initialization; T is r (Float64), i (Int32), b (Boolean, 0 or 1) or s (String)
 *   -t, -L    the time the host counts and the closed loop of two FMUs: as fmi2_host.c
 *
 * Exit status: 0 on success, 1 on a usage or loading error, 2 when the FMU returns fmi3Discard, fmi3Error or
 * fmi3Fatal, or when fmi3DoStep asks for event handling, returns early, asks to terminate or reports a last
 * successful time other than the step's end (the message names the call and the time).
 * Build: cc -std=c99 -Wall -I <fmpy>/c-code -o fmi3_host fmi3_host.c -ldl
 * Windows (binaries/x86_64-windows): x86_64-w64-mingw32-gcc -std=c99 -Wall -I <fmpy>/c-code -o fmi3_host.exe fmi3_host.c
 */
#define _XOPEN_SOURCE 700 /* realpath, getopt */

#include "fmi3FunctionTypes.h"

typedef fmi3ValueReference ValueReference;
#define HOST_NAME "fmi3_host"
#define HOST_TOKEN_NAME "INSTANTIATION_TOKEN"
#include "host_args.h"

#ifdef _WIN32
#define PLATFORM "x86_64-windows"
#else
#define PLATFORM "x86_64-linux"
#endif

typedef struct {
    fmi3InstantiateCoSimulationTYPE *Instantiate;
    fmi3FreeInstanceTYPE *FreeInstance;
    fmi3EnterInitializationModeTYPE *EnterInitializationMode;
    fmi3ExitInitializationModeTYPE *ExitInitializationMode;
    fmi3TerminateTYPE *Terminate;
    fmi3SetFloat64TYPE *SetFloat64;
    fmi3SetInt32TYPE *SetInt32;
    fmi3SetBooleanTYPE *SetBoolean;
    fmi3SetStringTYPE *SetString;
    fmi3GetFloat64TYPE *GetFloat64;
    fmi3DoStepTYPE *DoStep;
} Fmi3Api;

typedef struct {
    Fmi3Api api;
    fmi3Instance c;
} Fmu;

static Fmu fmus[2]; /* the FMUs' functions and instances, for check() */

/* Exits with status: this host has nothing to release first. */
static void host_exit(int status)
{
    exit(status);
}

static const char *status_name(fmi3Status status)
{
    static const char *names[] = {"fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal"};
    return status <= fmi3Fatal ? names[status] : "an unknown status";
}

/* FMI 3.0's logger: the message is plain text, not a format. */
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env;
    fprintf(stderr, "%s %s: %s\n", status_name(status), category ? category : "", message);
}

static Fmi3Api load_api(const char *fmu_dir, const char *model_id)
{
    void *library = open_fmu_binary(fmu_dir, PLATFORM, model_id);
    Fmi3Api api;
    api.Instantiate = symbol(library, "fmi3InstantiateCoSimulation");
    api.FreeInstance = symbol(library, "fmi3FreeInstance");
    api.EnterInitializationMode = symbol(library, "fmi3EnterInitializationMode");
    api.ExitInitializationMode = symbol(library, "fmi3ExitInitializationMode");
    api.Terminate = symbol(library, "fmi3Terminate");
    api.SetFloat64 = symbol(library, "fmi3SetFloat64");
    api.SetInt32 = symbol(library, "fmi3SetInt32");
    api.SetBoolean = symbol(library, "fmi3SetBoolean");
    api.SetString = symbol(library, "fmi3SetString");
    api.GetFloat64 = symbol(library, "fmi3GetFloat64");
    api.DoStep = symbol(library, "fmi3DoStep");
    return api;
}

/* Frees the instances and exits with status 2. */
static void stop(void)
{
    for (int f = 0; f < 2; f++)
        if (fmus[f].c) fmus[f].api.FreeInstance(fmus[f].c);
    exit(2);
}

/* Exits with status 2 unless status is fmi3OK or fmi3Warning; frees the instances unless fmi3Fatal. */
static void check(fmi3Status status, const char *call, double time)
{
    if (status == fmi3OK || status == fmi3Warning)
        return;
    fprintf(stderr, "fmi3_host: %s at t = %g s returned %s\n", call, time, status_name(status));
    if (status == fmi3Fatal)
        exit(2);
    stop();
}

static fmi3Status assign(const Fmu *fmu, const Assignment *a)
{
    fmi3Int32 integer = (fmi3Int32)a->number;
    fmi3Boolean boolean = a->number != 0;
    switch (a->type) {
    case 'r': return fmu->api.SetFloat64(fmu->c, &a->vr, 1, &a->number, 1);
    case 'i': return fmu->api.SetInt32(fmu->c, &a->vr, 1, &integer, 1);
    case 'b': return fmu->api.SetBoolean(fmu->c, &a->vr, 1, &boolean, 1);
    default: return fmu->api.SetString(fmu->c, &a->vr, 1, &a->text, 1);
    }
}

/* Loads, instantiates and initializes one FMU with its start values. */
static void start(Fmu *fmu, const FmuOptions *options)
{
    fmu->api = load_api(options->fmu_dir, options->model_id);
    char resources[PATH_MAX + 32];
    if (absolute_path(options->fmu_dir, resources) == NULL)
        fail("cannot resolve the FMU folder %s", options->fmu_dir);
    strcat(resources, SEPARATOR "resources" SEPARATOR); /* FMI 3.0: a native path ending in a separator */
    fmu->c = fmu->api.Instantiate("host", options->token, resources, 0, 1, 0, 0, NULL, 0, NULL, logger, NULL);
    if (fmu->c == NULL)
        fail("fmi3InstantiateCoSimulation failed for %s (resources %s)", options->model_id, resources);
    for (int k = 0; k < options->n_assignments; k++)
        check(assign(fmu, &options->assignments[k]), options->assignments[k].arg, 0.0);
    check(fmu->api.EnterInitializationMode(fmu->c, 0, 0.0, 0.0, 0, 0.0), "fmi3EnterInitializationMode", 0.0);
    check(fmu->api.ExitInitializationMode(fmu->c), "fmi3ExitInitializationMode", 0.0);
}

/* fmi3DoStep, its flags checked: this host handles no events, no early return, no termination request. */
static void step(const Fmu *fmu, double time, double size)
{
    fmi3Boolean event = 1, terminate = 1, early = 1;
    fmi3Float64 last = -1.0;
    check(fmu->api.DoStep(fmu->c, time, size, 1, &event, &terminate, &early, &last), "fmi3DoStep", time);
    if (event || terminate || early || last != time + size) {
        fprintf(stderr, "fmi3_host: fmi3DoStep at t = %g s: eventHandlingNeeded %d, terminateSimulation %d, "
                "earlyReturn %d, lastSuccessfulTime %.17g\n", time, event, terminate, early, last);
        stop();
    }
}

/* The outputs of one FMU: the printed ones into printed, the connected ones (read from `other`) into linked. */
static void read_outputs(const Fmu *fmu, const FmuOptions *options, const FmuOptions *other, double time,
                         fmi3Float64 *printed, fmi3Float64 *linked)
{
    if (options->n_outputs)
        check(fmu->api.GetFloat64(fmu->c, options->outputs, options->n_outputs, printed, options->n_outputs),
              "fmi3GetFloat64", time);
    for (size_t k = 0; other && k < other->n_inputs; k++)
        check(fmu->api.GetFloat64(fmu->c, &other->inputs[k].from, 1, &linked[k], 1), "fmi3GetFloat64", time);
}

/* The connected inputs of one FMU from the values linked[] read from the other. */
static void write_inputs(const Fmu *fmu, const FmuOptions *options, const fmi3Float64 *linked, double time)
{
    for (size_t k = 0; k < options->n_inputs; k++)
        check(fmu->api.SetFloat64(fmu->c, &options->inputs[k].to, 1, &linked[k], 1), "fmi3SetFloat64", time);
}

int main(int argc, char **argv)
{
    Options options = parse_options(argc, argv, "m:g:s:n:o:t:L:M:G:O:c:C:J");
    int n = options.n_fmus;
    setvbuf(stdout, NULL, _IOLBF, 0); /* every row is out even if the FMU crashes the process later */
    for (int f = 0; f < n; f++)
        start(&fmus[f], &options.fmus[f]);

    /* printed[f]: FMU f's printed outputs; linked[f]: the other FMU's outputs into FMU f's inputs */
    fmi3Float64 printed[2][MAX_OUTPUTS], linked[2][MAX_CONNECTIONS], now[2][MAX_CONNECTIONS];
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
            step(&fmus[f], time, options.step_size);
            read_outputs(&fmus[f], &opts[f], n == 2 ? &opts[1 - f] : NULL, time, printed[f], linked[1 - f]);
        }
        printf("%.17g", host_time(options.time_mode, k + 1, options.step_size, &(double){sum}));
        for (int f = 0; f < n; f++)
            print_values(printed[f], opts[f].n_outputs);
        putchar('\n');
    }
    for (int f = 0; f < n; f++) {
        check(fmus[f].api.Terminate(fmus[f].c), "fmi3Terminate", time);
        fmus[f].api.FreeInstance(fmus[f].c);
        fmus[f].c = NULL;
    }
    return 0;
}
