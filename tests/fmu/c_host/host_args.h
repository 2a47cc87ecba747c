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

typedef struct {
    const char *arg;  /* as given, for messages */
    char type;        /* r, i, b or s */
    ValueReference vr;
    const char *text; /* the value as given */
    double number;    /* the value for r, i, b */
} Assignment;

typedef struct {
    const char *model_id, *token, *fmu_dir; /* token: -g, the GUID (FMI 2.0) or instantiation token (FMI 3.0) */
    double step_size;
    long steps;
    ValueReference outputs[MAX_OUTPUTS];
    size_t n_outputs;
    Assignment assignments[MAX_ASSIGNMENTS];
    int n_assignments;
    int keep_python; /* -F, where the host's flags accept it */
} Options;

static const char USAGE[] = "usage: " HOST_NAME " -m MODEL_IDENTIFIER -g " HOST_TOKEN_NAME
                            " -s STEP_SIZE -n STEPS -o VR[,VR...] FMU_DIR [T:VR=VALUE ...]";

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

/* -o VR[,VR...]: appends the value references to options->outputs. */
static void parse_outputs(char *list, Options *options)
{
    for (char *item = strtok(list, ","); item; item = strtok(NULL, ",")) {
        if (options->n_outputs == MAX_OUTPUTS)
            fail("at most %d outputs", MAX_OUTPUTS);
        options->outputs[options->n_outputs++] = (ValueReference)parse_number(item, "-o");
    }
}

/* The command line, every argument checked; flags is getopt's: "m:g:s:n:o:", with "F" where -F is accepted. */
static Options parse_options(int argc, char **argv, const char *flags)
{
    Options options = {0};
    int flag;
    while ((flag = getopt(argc, argv, flags)) != -1) {
        switch (flag) {
        case 'F': options.keep_python = 1; break;
        case 'm': options.model_id = optarg; break;
        case 'g': options.token = optarg; break;
        case 's': options.step_size = parse_number(optarg, "-s"); break;
        case 'n': options.steps = (long)parse_number(optarg, "-n"); break;
        case 'o': parse_outputs(optarg, &options); break;
        default: fail("%s", USAGE);
        }
    }
    if (!options.model_id || !options.token || options.step_size <= 0 || options.steps < 0
        || options.n_outputs == 0 || optind >= argc)
        fail("%s", USAGE);
    options.fmu_dir = argv[optind];
    if (argc - optind - 1 > MAX_ASSIGNMENTS)
        fail("at most %d assignments", MAX_ASSIGNMENTS);
    for (int k = optind + 1; k < argc; k++)
        options.assignments[options.n_assignments++] = parse_assignment(argv[k]);
    return options;
}

/* The CSV header: time,vr<VR>,... */
static void print_header(const Options *options)
{
    printf("time");
    for (size_t k = 0; k < options->n_outputs; k++)
        printf(",vr%u", (unsigned)options->outputs[k]);
    putchar('\n');
}

/* One CSV row: the time and the outputs' values, to 17 significant digits. */
static void print_values(double time, const double *values, size_t n_values)
{
    printf("%.17g", time);
    for (size_t k = 0; k < n_values; k++)
        printf(",%.17g", values[k]);
    putchar('\n');
}

#endif
