/* The C floor of `twolink bench` (orchestrator/bench/container.py): a plain FMI 2.0 host running the closed loop of
 * two extracted co-simulation FMUs (the standalone plant and controller), printing every output as a CSV row each
 * step: the whole work of both FMUs and of writing the result, with nothing of Python or FMPy around it.
 *
 * usage: loop_host [-r N] STEPS STEP FMU FMU [r|b|s:K:VR=VALUE ...]
 *   -r N print a row at the start, every N steps and at the end, as `twolink simulate --record-every N` records
 *        them (default 1: every step); 0: none, the FMUs' work and the exchange alone. As the master
 *        (orchestrator/cosim/master.py, System.run_table) every output is read for a printed row only, between them
 *        only the outputs wired to the other FMU's inputs.
 *   FMU  DIR,MODEL_IDENTIFIER,GUID,REAL_OUTPUTS,INTEGER_OUTPUTS,INPUTS,SOURCES: the extracted FMU's folder, its
 *        model identifier and GUID, then '/'-separated value-reference lists: its Real and Integer outputs (printed
 *        in that order), its connected Real inputs, and for each input the index, among the *other* FMU's Real
 *        outputs, of the output it gets (a list may be empty, never the outputs).
 *   r|b|s:K:VR=VALUE  a Real, Boolean or String value set on FMU K (0 or 1) before initialization.
 * Each step is Jacobi's (orchestrator/cosim/master.py System._jacobi): both FMUs' inputs from the outputs of the
 * previous step, both step, both are read (all outputs or the wired ones). Exit status 0, 1 on a usage or loading
 * error, 2 when a call fails.
 * Build: cc -O2 -std=c99 -I <fmpy>/c-code -o loop_host loop_host.c -ldl
 */
#define _XOPEN_SOURCE 700 /* realpath, strtok_r */

#include <dlfcn.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void *symbol(void *library, const char *name); /* below: the lookup fmi2_api.h asks for */
#include "fmi2_api.h" /* the FMI 2.0 function table and logger, shared with tests/fmu/c_host/fmi2_host.c */

#define MAX_VARIABLES 64

typedef struct {
    fmi2ValueReference refs[MAX_VARIABLES];
    size_t n;
} Refs;

typedef struct {
    Fmi2Api api;
    fmi2Component c;
    Refs reals, integers, inputs, sources;
    Refs linked; /* the Real outputs the other FMU's inputs get, one per input: reals.refs[other's SOURCES] */
    double real_values[MAX_VARIABLES], linked_values[MAX_VARIABLES];
    int integer_values[MAX_VARIABLES];
} Fmu;

/* Prints "loop_host: <message>" and exits with status. */
static void fail(int status, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    fputs("loop_host: ", stderr);
    vfprintf(stderr, format, args);
    fputc('\n', stderr);
    va_end(args);
    exit(status);
}

/* Exits with status 2 unless status is fmi2OK or fmi2Warning. */
static void check(fmi2Status status, const char *call)
{
    if (status > fmi2Warning)
        fail(2, "%s returned status %d", call, (int)status);
}

static void *symbol(void *library, const char *name)
{
    void *address = dlsym(library, name);
    if (address == NULL)
        fail(1, "the FMU binary has no function %s", name);
    return address;
}

/* A '/'-separated list of whole numbers ("" for none) into refs. */
static void parse_refs(char *list, Refs *refs)
{
    char *rest = NULL;
    refs->n = 0;
    for (char *item = strtok_r(list, "/", &rest); item; item = strtok_r(NULL, "/", &rest)) {
        if (refs->n == MAX_VARIABLES)
            fail(1, "at most %d variables in a list", MAX_VARIABLES);
        refs->refs[refs->n++] = (fmi2ValueReference)strtoul(item, NULL, 10);
    }
}

/* FMU's description DIR,ID,GUID,REALS,INTEGERS,INPUTS,SOURCES: its binary loaded and instantiated. */
static void open_fmu(char *spec, Fmu *fmu, const fmi2CallbackFunctions *callbacks)
{
    char *fields[7];
    char *cursor = spec;
    for (int k = 0; k < 7; k++) { /* split at the commas, empty fields kept */
        fields[k] = cursor;
        cursor = cursor ? strchr(cursor, ',') : NULL;
        if (cursor)
            *cursor++ = '\0';
        else if (k < 6)
            fail(1, "an FMU is DIR,MODEL_IDENTIFIER,GUID,REALS,INTEGERS,INPUTS,SOURCES");
    }
    parse_refs(fields[3], &fmu->reals);
    parse_refs(fields[4], &fmu->integers);
    parse_refs(fields[5], &fmu->inputs);
    parse_refs(fields[6], &fmu->sources);
    if (fmu->reals.n == 0 || fmu->inputs.n != fmu->sources.n)
        fail(1, "%s: no Real outputs, or not one source per input", fields[0]);
    char path[PATH_MAX], absolute[PATH_MAX], uri[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", fields[0], fields[1]);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (library == NULL)
        fail(1, "cannot load %s: %s", path, dlerror());
    fmu->api = fmi2_api(library);
    if (realpath(fields[0], absolute) == NULL)
        fail(1, "cannot resolve %s", fields[0]);
    snprintf(uri, sizeof uri, "file://%s/resources", absolute);
    fmu->c = fmu->api.Instantiate(fields[1], fmi2CoSimulation, fields[2], uri, callbacks, fmi2False, fmi2False);
    if (fmu->c == NULL)
        fail(1, "fmi2Instantiate failed for %s", fields[1]);
}

/* K:T:VR=VALUE set on fmus[K]. */
static void assign(Fmu *fmus, const char *arg)
{
    char type;
    int k, offset = 0;
    unsigned vr;
    if (sscanf(arg, "%c:%d:%u=%n", &type, &k, &vr, &offset) != 3 || offset == 0 || k < 0 || k > 1)
        fail(1, "bad assignment '%s': expected T:K:VR=VALUE", arg);
    fmi2ValueReference ref = vr;
    const char *text = arg + offset;
    double number = strtod(text, NULL);
    fmi2Boolean boolean = number != 0;
    Fmu *fmu = &fmus[k];
    if (type == 'r')
        check(fmu->api.SetReal(fmu->c, &ref, 1, &number), arg);
    else if (type == 'b')
        check(fmu->api.SetBoolean(fmu->c, &ref, 1, &boolean), arg);
    else if (type == 's')
        check(fmu->api.SetString(fmu->c, &ref, 1, &text), arg);
    else
        fail(1, "bad assignment '%s': T is r, b or s", arg);
}

/* fmu->linked: the value references of its Real outputs that other's inputs get (other's SOURCES). */
static void link(Fmu *fmu, const Fmu *other)
{
    fmu->linked.n = other->sources.n;
    for (size_t k = 0; k < other->sources.n; k++) {
        if (other->sources.refs[k] >= fmu->reals.n)
            fail(1, "a source index %u beyond the %zu Real outputs", (unsigned)other->sources.refs[k], fmu->reals.n);
        fmu->linked.refs[k] = fmu->reals.refs[other->sources.refs[k]];
    }
}

/* Every output (Instance.read_outputs), the wired ones among them into linked_values too. */
static void read_outputs(Fmu *fmu, const Fmu *other)
{
    check(fmu->api.GetReal(fmu->c, fmu->reals.refs, fmu->reals.n, fmu->real_values), "fmi2GetReal");
    if (fmu->integers.n)
        check(fmu->api.GetInteger(fmu->c, fmu->integers.refs, fmu->integers.n, fmu->integer_values), "fmi2GetInteger");
    for (size_t k = 0; k < other->sources.n; k++)
        fmu->linked_values[k] = fmu->real_values[other->sources.refs[k]];
}

/* Only the outputs wired to the other FMU's inputs (Instance.read_connected). */
static void read_connected(Fmu *fmu)
{
    if (fmu->linked.n)
        check(fmu->api.GetReal(fmu->c, fmu->linked.refs, fmu->linked.n, fmu->linked_values), "fmi2GetReal");
}

/* fmu's inputs from the other FMU's wired outputs (Instance.write_inputs). */
static void write_inputs(Fmu *fmu, const Fmu *other)
{
    if (fmu->inputs.n)
        check(fmu->api.SetReal(fmu->c, fmu->inputs.refs, fmu->inputs.n, other->linked_values), "fmi2SetReal");
}

/* One CSV row: the time, then both FMUs' Real and Integer outputs, to 17 significant digits. */
static void print_row(double time, const Fmu *fmus)
{
    printf("%.17g", time);
    for (int f = 0; f < 2; f++) {
        for (size_t k = 0; k < fmus[f].reals.n; k++)
            printf(",%.17g", fmus[f].real_values[k]);
        for (size_t k = 0; k < fmus[f].integers.n; k++)
            printf(",%d", fmus[f].integer_values[k]);
    }
    putchar('\n');
}

int main(int argc, char **argv)
{
    long every = 1;
    if (argc > 2 && strcmp(argv[1], "-r") == 0) {
        every = strtol(argv[2], NULL, 10);
        argc -= 2;
        argv += 2;
    }
    if (argc < 5 || every < 0)
        fail(1, "usage: loop_host [-r N] STEPS STEP FMU FMU [T:K:VR=VALUE ...]");
    long steps = strtol(argv[1], NULL, 10);
    double step = strtod(argv[2], NULL);
    if (steps < 0 || !(step > 0))
        fail(1, "STEPS must be >= 0 and STEP > 0");
    fmi2CallbackFunctions callbacks = {fmi2_logger, calloc, free, NULL, NULL};
    Fmu fmus[2];
    memset(fmus, 0, sizeof fmus);
    for (int f = 0; f < 2; f++)
        open_fmu(argv[3 + f], &fmus[f], &callbacks);
    for (int k = 5; k < argc; k++)
        assign(fmus, argv[k]);
    for (int f = 0; f < 2; f++) {
        check(fmus[f].api.SetupExperiment(fmus[f].c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
        check(fmus[f].api.EnterInitializationMode(fmus[f].c), "fmi2EnterInitializationMode");
        check(fmus[f].api.ExitInitializationMode(fmus[f].c), "fmi2ExitInitializationMode");
        link(&fmus[f], &fmus[1 - f]);
        read_outputs(&fmus[f], &fmus[1 - f]);
    }
    if (every)
        print_row(0.0, fmus);
    for (long k = 0; k < steps; k++) {
        double time = k * step;
        for (int f = 0; f < 2; f++)
            write_inputs(&fmus[f], &fmus[1 - f]);
        for (int f = 0; f < 2; f++)
            check(fmus[f].api.DoStep(fmus[f].c, time, step, fmi2True), "fmi2DoStep");
        int printed = every && ((k + 1) % every == 0 || k + 1 == steps);
        for (int f = 0; f < 2; f++) {
            if (printed)
                read_outputs(&fmus[f], &fmus[1 - f]);
            else
                read_connected(&fmus[f]);
        }
        if (printed)
            print_row((k + 1) * step, fmus);
    }
    for (int f = 0; f < 2; f++) {
        check(fmus[f].api.Terminate(fmus[f].c), "fmi2Terminate");
        fmus[f].api.FreeInstance(fmus[f].c);
    }
    return 0;
}
