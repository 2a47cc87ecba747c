/* An FMI 2.0 co-simulation host that runs a script of FMI calls, hostile ones included, and prints each
 * call's status: for valgrind runs of the standalone FMUs (tests/test_standalone_hosts.py).
 *
 * usage: fmi2_script FMU_DIR MODEL_IDENTIFIER GUID COMMAND...
 *
 *   new | badguid       fmi2Instantiate (badguid: with a GUID not the FMU's; NULL expected)
 *   uri:URI             the resource URI of the next instantiations (default file://FMU_DIR/resources)
 *   T:VR=VALUE          a set, T one of r i b s (Real, Integer, Boolean, String); VALUE nan and inf allowed
 *   init                fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2ExitInitializationMode
 *   step:H              fmi2DoStep(t, H); t advances by H when the step was not refused
 *   get:K set:K free:K  fmi2GetFMUstate into slot K (0-7), fmi2SetFMUstate, fmi2FreeFMUstate
 *   setfreed:K          fmi2SetFMUstate with the pointer slot K held before it was freed
 *   setnull             fmi2SetFMUstate(NULL)
 *   ser:K des:K         fmi2SerializeFMUstate of slot K into the buffer, fmi2DeSerializeFMUstate of it into K
 *   short:K             fmi2SerializeFMUstate of slot K into a buffer one byte shorter than its size
 *   cut:N flip:I noise  the buffer cut to N bytes, its byte I flipped, its bytes replaced by pseudo-random ones
 *   poke:I:V            the buffer's byte I set to V (0-255) and its checksum (the last 8 bytes, FNV-1a as
 *                       fmi2_glue.c computes it) recomputed: a forged state
 *   reset delete        fmi2Reset, fmi2FreeInstance
 *
 * Prints "COMMAND STATUS" per command (STATUS an fmi2Status number, or NULL / instance for fmi2Instantiate).
 * Exit status 0 once the script ran, 1 on a usage or loading error. Build: cc -I <fmpy>/c-code fmi2_script.c -ldl
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#define SLOTS 8
#define BUFFER 65536

typedef struct {
    void *library;
    fmi2Component c;
    fmi2FMUstate slots[SLOTS], freed[SLOTS];
    unsigned char buffer[BUFFER];
    size_t size;
    char uri[4096];
    double t;
    unsigned seed;
} Host;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)name; (void)category;
    fprintf(stderr, "[%d] %s\n", (int)status, message);
}

static void *function(Host *h, const char *name)
{
    void *f = dlsym(h->library, name);
    if (f == NULL) {
        fprintf(stderr, "fmi2_script: no %s in the FMU\n", name);
        exit(1);
    }
    return f;
}

#define CALL(NAME, ...) (((NAME##TYPE *)function(h, #NAME))(__VA_ARGS__))

static int slot_of(const char *argument)
{
    int k = atoi(strchr(argument, ':') + 1);
    if (k < 0 || k >= SLOTS) {
        fprintf(stderr, "fmi2_script: slot %d: 0 to %d\n", k, SLOTS - 1);
        exit(1);
    }
    return k;
}

static int set(Host *h, const char *command)
{
    fmi2ValueReference vr = (fmi2ValueReference)strtoul(command + 2, NULL, 10);
    const char *text = strchr(command, '=') + 1;
    double number = strtod(text, NULL);
    fmi2Integer integer = (fmi2Integer)number;
    fmi2Boolean boolean = number != 0;
    switch (command[0]) {
    case 'r': return CALL(fmi2SetReal, h->c, &vr, 1, &number);
    case 'i': return CALL(fmi2SetInteger, h->c, &vr, 1, &integer);
    case 'b': return CALL(fmi2SetBoolean, h->c, &vr, 1, &boolean);
    default: return CALL(fmi2SetString, h->c, &vr, 1, &text);
    }
}

/* poke:I:V: the byte set, the checksum over the rest recomputed (FNV-1a, in the byte order of this machine). */
static int poke(Host *h, const char *command)
{
    size_t i = strtoul(command + 5, NULL, 10);
    unsigned long long hash = 1469598103934665603ull;
    if (h->size < 8 || i >= h->size - 8) return 1;
    h->buffer[i] = (unsigned char)strtoul(strchr(command + 5, ':') + 1, NULL, 10);
    for (size_t k = 0; k < h->size - 8; k++) hash = (hash ^ h->buffer[k]) * 1099511628211ull;
    memcpy(h->buffer + h->size - 8, &hash, 8);
    return 0;
}

static int run(Host *h, const char *command, const char *guid)
{
    static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    if (!strncmp(command, "uri:", 4)) {
        snprintf(h->uri, sizeof h->uri, "%s", command + 4);
        return 0;
    }
    if (!strcmp(command, "new") || !strcmp(command, "badguid")) {
        h->c = CALL(fmi2Instantiate, "script", fmi2CoSimulation, strcmp(command, "new") ? "{not-this-one}" : guid,
                    h->uri, &callbacks, fmi2False, fmi2False);
        return h->c ? 0 : -1;
    }
    if (strchr("ribs", command[0]) && command[1] == ':') return set(h, command);
    if (!strcmp(command, "init")) {
        int status = CALL(fmi2SetupExperiment, h->c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        if (status == fmi2OK) status = CALL(fmi2EnterInitializationMode, h->c);
        return status == fmi2OK ? (int)CALL(fmi2ExitInitializationMode, h->c) : status;
    }
    if (!strncmp(command, "step:", 5)) {
        double step = strtod(command + 5, NULL);
        int status = CALL(fmi2DoStep, h->c, h->t, step, fmi2True);
        if (status <= fmi2Warning) h->t += step;
        return status;
    }
    if (!strncmp(command, "get:", 4)) return CALL(fmi2GetFMUstate, h->c, &h->slots[slot_of(command)]);
    if (!strncmp(command, "set:", 4)) return CALL(fmi2SetFMUstate, h->c, h->slots[slot_of(command)]);
    if (!strncmp(command, "free:", 5)) {
        int k = slot_of(command);
        h->freed[k] = h->slots[k];
        return CALL(fmi2FreeFMUstate, h->c, &h->slots[k]);
    }
    if (!strncmp(command, "setfreed:", 9)) return CALL(fmi2SetFMUstate, h->c, h->freed[slot_of(command)]);
    if (!strcmp(command, "setnull")) return CALL(fmi2SetFMUstate, h->c, NULL);
    if (!strncmp(command, "ser:", 4)) {
        int k = slot_of(command), status = CALL(fmi2SerializedFMUstateSize, h->c, h->slots[k], &h->size);
        if (status != fmi2OK || h->size > BUFFER) return status == fmi2OK ? (int)fmi2Error : status;
        return CALL(fmi2SerializeFMUstate, h->c, h->slots[k], (fmi2Byte *)h->buffer, h->size);
    }
    if (!strncmp(command, "short:", 6)) {
        int k = slot_of(command), status = CALL(fmi2SerializedFMUstateSize, h->c, h->slots[k], &h->size);
        if (status != fmi2OK || h->size > BUFFER) return status == fmi2OK ? (int)fmi2Error : status;
        return CALL(fmi2SerializeFMUstate, h->c, h->slots[k], (fmi2Byte *)h->buffer, h->size - 1);
    }
    if (!strncmp(command, "poke:", 5)) return poke(h, command);
    if (!strncmp(command, "des:", 4))
        return CALL(fmi2DeSerializeFMUstate, h->c, (const fmi2Byte *)h->buffer, h->size, &h->slots[slot_of(command)]);
    if (!strncmp(command, "cut:", 4)) {
        size_t n = strtoul(command + 4, NULL, 10);
        h->size = n < h->size ? n : h->size;
        return 0;
    }
    if (!strncmp(command, "flip:", 5)) {
        size_t i = strtoul(command + 5, NULL, 10);
        if (i < h->size) h->buffer[i] ^= 1;
        return 0;
    }
    if (!strcmp(command, "noise")) {
        for (size_t i = 0; i < h->size; i++) h->buffer[i] = (unsigned char)((h->seed = h->seed * 1103515245u + 12345u) >> 16);
        return 0;
    }
    if (!strcmp(command, "reset")) return CALL(fmi2Reset, h->c);
    if (!strcmp(command, "delete")) {
        CALL(fmi2FreeInstance, h->c);
        h->c = NULL;
        memset(h->slots, 0, sizeof h->slots);
        return 0;
    }
    fprintf(stderr, "fmi2_script: unknown command %s\n", command);
    exit(1);
}

int main(int argc, char **argv)
{
    static Host host;
    char path[4096];
    if (argc < 4) {
        fprintf(stderr, "usage: fmi2_script FMU_DIR MODEL_IDENTIFIER GUID COMMAND...\n");
        return 1;
    }
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    host.library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (host.library == NULL) {
        fprintf(stderr, "fmi2_script: cannot load %s: %s\n", path, dlerror());
        return 1;
    }
    host.seed = 17;
    snprintf(host.uri, sizeof host.uri, "file://%s/resources", argv[1]);
    for (int k = 4; k < argc; k++) {
        int status = run(&host, argv[k], argv[3]);
        if (status == -1) printf("%s NULL\n", argv[k]);
        else printf("%s %d\n", argv[k], status);
    }
    dlclose(host.library);
    return 0;
}
