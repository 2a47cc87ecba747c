/* What fmi2_host.c and fmi3_host.c share: loading a library, the command line and the CSV rows.
 *
 * Before including it a host defines _XOPEN_SOURCE 700 (realpath, getopt), includes its FMI headers and defines
 *   ValueReference   its FMI version's value reference type (fmi2ValueReference, fmi3ValueReference)
 *   HOST_NAME        the program's name, the prefix of its messages ("fmi2_host")
 *   HOST_TOKEN_NAME  what -g is called in the usage line ("GUID", "INSTANTIATION_TOKEN")
 * and after it defines host_exit(status), called by fail(). Only static functions, no mutable globals.
 */
#ifndef HOST_ARGS_H
#define HOST_ARGS_H

#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifdef _WIN32
#include <windows.h>
#define LIBRARY_SUFFIX ".dll"
#define SEPARATOR "\\"
/* Loads the DLL at path; NULL on failure. */
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
/* The address of the library's function name; NULL when it has none. */
static void *library_symbol(void *library, const char *name) { return (void *)GetProcAddress((HMODULE)library, name); }
/* Why open_library or library_symbol failed. */
static const char *library_error(void) { return "LoadLibrary or GetProcAddress failed"; }
/* The absolute form of path in out (PATH_MAX characters); NULL on failure. */
static char *absolute_path(const char *path, char *out) { return _fullpath(out, path, PATH_MAX); }
#else
#include <dlfcn.h>
#define LIBRARY_SUFFIX ".so"
#define SEPARATOR "/"
/* Loads the shared library at path; NULL on failure. */
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
/* The address of the library's function name; NULL when it has none. */
static void *library_symbol(void *library, const char *name) { return dlsym(library, name); }
/* Why open_library or library_symbol failed. */
static const char *library_error(void) { return dlerror(); }
/* The absolute form of path in out (PATH_MAX characters); NULL on failure. */
static char *absolute_path(const char *path, char *out) { return realpath(path, out); }
#endif

#define MAX_OUTPUTS 64
#define MAX_ASSIGNMENTS 64
#define MAX_CONNECTIONS 16

typedef struct {
    const char *arg;  /* as given, for messages */
    char type;        /* r, i, b or s */
    ValueReference vr;
    const char *text; /* the value as given */
    double number;    /* the value for r, i, b */
} Assignment;

typedef struct {
    ValueReference from, to; /* a Real output of one FMU into a Real input of the other */
} Connection;

typedef struct {
    const char *model_id, *token, *fmu_dir; /* token: -g, the GUID (FMI 2.0) or instantiation token (FMI 3.0) */
    ValueReference outputs[MAX_OUTPUTS];
    size_t n_outputs;
    Assignment assignments[MAX_ASSIGNMENTS];
    int n_assignments;
    Connection inputs[MAX_CONNECTIONS];     /* closed loop: the other FMU's outputs into this one's inputs */
    size_t n_inputs;
} FmuOptions;

enum time_mode { TIME_PRODUCT, TIME_SUM, TIME_JITTER };

typedef struct {
    FmuOptions fmus[2]; /* the FMU; in a closed loop (-L) the first steps first (Gauss-Seidel), then the second */
    int n_fmus;
    double step_size;
    long steps;
    int time_mode;      /* -t: how the host counts its time */
    int jacobi;         /* -J: both FMUs step from the values at t, then exchange */
    int keep_python;    /* -F, where the host's flags accept it */
} Options;

static const char USAGE[] = "usage: " HOST_NAME " -m MODEL_IDENTIFIER -g " HOST_TOKEN_NAME
                            " -s STEP_SIZE -n STEPS -o VR[,VR...] [-t product|sum|jitter]"
                            " [-L FMU2_DIR -M MODEL2 -G TOKEN2 -O VR[,VR...] -c OUT:IN[,...] -C OUT:IN[,...] [-J]]"
                            " FMU_DIR [T:VR=VALUE ...] [2:T:VR=VALUE ...]";

/* The host's way out: exit(status), after whatever the host must do first. */
static void host_exit(int status);

/* Prints "HOST_NAME: <message>" and calls host_exit(1). */
static void fail(const char *format, ...)
{
    va_list args;
    va_start(args, format);
    fputs(HOST_NAME ": ", stderr);
    vfprintf(stderr, format, args);
    fputc('\n', stderr);
    va_end(args);
    host_exit(1);
}

/* The library's function name; fails when it has none. */
static void *symbol(void *library, const char *name)
{
    void *address = library_symbol(library, name);
    if (address == NULL)
        fail("the FMU binary has no function %s: %s", name, library_error());
    return address;
}

/* Loads FMU_DIR/binaries/PLATFORM/MODEL_IDENTIFIER.so (.dll on Windows); fails naming the path. */
static void *open_fmu_binary(const char *fmu_dir, const char *platform, const char *model_id)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/binaries/%s/%s" LIBRARY_SUFFIX, fmu_dir, platform, model_id);
    void *library = open_library(path);
    if (library == NULL)
        fail("cannot load %s: %s", path, library_error());
    return library;
}

/* text as a number; fails naming what (the option or argument) unless all of text is one. */
static double parse_number(const char *text, const char *what)
{
    char *end;
    double value = strtod(text, &end);
    if (end == text || *end != '\0')
        fail("%s: '%s' is not a number", what, text);
    return value;
}

/* A T:VR=VALUE argument, checked before the FMU is loaded. */
static Assignment parse_assignment(const char *arg)
{
    Assignment a = {.arg = arg};
    unsigned vr;
    int offset = 0;
    if (sscanf(arg, "%c:%u=%n", &a.type, &vr, &offset) != 2 || offset == 0 || !strchr("ribs", a.type))
        fail("bad assignment '%s': expected T:VR=VALUE with T one of r i b s", arg);
    a.vr = vr;
    a.text = arg + offset;
    if (a.type != 's')
        a.number = parse_number(a.text, arg);
    return a;
}

/* -o VR[,VR...]: appends the value references to fmu->outputs. */
static void parse_outputs(char *list, FmuOptions *fmu)
{
    for (char *item = strtok(list, ","); item; item = strtok(NULL, ",")) {
        if (fmu->n_outputs == MAX_OUTPUTS)
            fail("at most %d outputs", MAX_OUTPUTS);
        fmu->outputs[fmu->n_outputs++] = (ValueReference)parse_number(item, "-o");
    }
}

/* -c / -C OUT:IN[,...]: the other FMU's output OUT into input IN of fmu, appended to fmu->inputs. */
static void parse_connections(char *list, FmuOptions *fmu)
{
    for (char *item = strtok(list, ","); item; item = strtok(NULL, ",")) {
        unsigned from, to;
        int end = 0;
        if (sscanf(item, "%u:%u%n", &from, &to, &end) != 2 || item[end] != '\0')
            fail("bad connection '%s': expected OUT_VR:IN_VR", item);
        if (fmu->n_inputs == MAX_CONNECTIONS)
            fail("at most %d connections each way", MAX_CONNECTIONS);
        fmu->inputs[fmu->n_inputs++] = (Connection){(ValueReference)from, (ValueReference)to};
    }
}

static int parse_time_mode(const char *text)
{
    static const char *const names[] = {"product", "sum", "jitter"};
    for (int k = 0; k < 3; k++)
        if (strcmp(text, names[k]) == 0) return k;
    fail("-t %s: expected product (t = k h), sum (t += h) or jitter (k h moved by up to 3 ulps)", text);
    return 0;
}

/* The command line, every argument checked; flags is getopt's: "m:g:s:n:o:t:L:M:G:O:c:C:J", with "F" where -F is
   accepted. -L (the second FMU's folder) makes it a closed loop: -M, -G its identifier and token, -O its outputs
   printed, -c its inputs from the first FMU's outputs, -C the first FMU's inputs from its outputs. */
static Options parse_options(int argc, char **argv, const char *flags)
{
    Options options = {0};
    FmuOptions *first = &options.fmus[0], *second = &options.fmus[1];
    int flag;
    while ((flag = getopt(argc, argv, flags)) != -1) {
        switch (flag) {
        case 'F': options.keep_python = 1; break;
        case 'm': first->model_id = optarg; break;
        case 'g': first->token = optarg; break;
        case 's': options.step_size = parse_number(optarg, "-s"); break;
        case 'n': options.steps = (long)parse_number(optarg, "-n"); break;
        case 'o': parse_outputs(optarg, first); break;
        case 't': options.time_mode = parse_time_mode(optarg); break;
        case 'L': second->fmu_dir = optarg; break;
        case 'M': second->model_id = optarg; break;
        case 'G': second->token = optarg; break;
        case 'O': parse_outputs(optarg, second); break;
        case 'c': parse_connections(optarg, second); break;
        case 'C': parse_connections(optarg, first); break;
        case 'J': options.jacobi = 1; break;
        default: fail("%s", USAGE);
        }
    }
    options.n_fmus = second->fmu_dir ? 2 : 1;
    if (!first->model_id || !first->token || options.step_size <= 0 || options.steps < 0
        || first->n_outputs + second->n_outputs == 0 || optind >= argc
        || (options.n_fmus == 2 && (!second->model_id || !second->token))
        || (options.n_fmus == 1 && (second->model_id || second->token || second->n_outputs || second->n_inputs
                                    || first->n_inputs || options.jacobi)))
        fail("%s", USAGE);
    first->fmu_dir = argv[optind];
    for (int k = optind + 1; k < argc; k++) {
        int of_second = strncmp(argv[k], "2:", 2) == 0;
        FmuOptions *fmu = of_second ? second : first;
        if (of_second && options.n_fmus == 1)
            fail("assignment '%s': no second FMU (-L)", argv[k]);
        if (fmu->n_assignments == MAX_ASSIGNMENTS)
            fail("at most %d assignments an FMU", MAX_ASSIGNMENTS);
        fmu->assignments[fmu->n_assignments++] = parse_assignment(argv[k] + 2 * of_second);
    }
    return options;
}

/* The time of step k as the host counts it (-t): k h; the running sum t += h (*sum, the previous step's time,
   updated); or k h moved by (k mod 7) - 3 ulps (never below 0), a host's round-off that differs every step. */
static double host_time(int mode, long k, double h, double *sum)
{
    if (mode == TIME_SUM) {
        if (k > 0) *sum += h;
        return *sum;
    }
    double t = k * h;
    if (mode == TIME_JITTER) {
        long long bits, ulps = k % 7 - 3;
        memcpy(&bits, &t, sizeof t);
        bits += t == 0.0 && ulps < 0 ? -ulps : ulps;  /* a positive double's neighbours: its bits +- 1 */
        memcpy(&t, &bits, sizeof t);
    }
    return t;
}

/* The CSV header: time,vr<VR>,... (the first FMU's outputs, then the second's as vr2.<VR>) */
static void print_header(const Options *options)
{
    printf("time");
    for (int f = 0; f < options->n_fmus; f++)
        for (size_t k = 0; k < options->fmus[f].n_outputs; k++)
            printf(f ? ",vr2.%u" : ",vr%u", (unsigned)options->fmus[f].outputs[k]);
    putchar('\n');
}

/* The values of one FMU in a CSV row, to 17 significant digits. */
static void print_values(const double *values, size_t n_values)
{
    for (size_t k = 0; k < n_values; k++)
        printf(",%.17g", values[k]);
}

#endif
