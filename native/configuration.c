/* A configured copy's defaults (orchestrator/ssp/configured.py): resources/twolink_configuration.json, read as
   twolink_shared.slave.read_configuration reads it, its "parameters" set as start values. FMI-free apart from
   the resource URI, for any glue (configuration.h). */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "configuration.h"

#define FILE_NAME "twolink_configuration.json"
#define MAX_TEXT 65536

/* The value of the n hex digits at p, or -1 if p holds fewer (a NUL ends the text: nothing is read past it). */
static long hex_digits(const char *p, int n)
{
    long value = 0;
    for (int k = 0; k < n; k++) {
        if (!isxdigit((unsigned char)p[k])) return -1;
        value = 16 * value + (isdigit((unsigned char)p[k]) ? p[k] - '0' : tolower((unsigned char)p[k]) - 'a' + 10);
    }
    return value;
}

/* The local path of a file: URI (file:///p, file:/p, file://localhost/p), percent-decoded (urllib's unquote: a
   '%' without two hex digits stays as it is); 0 if it is none. */
static int uri_path(const char *uri, char *path, size_t size)
{
    const char *p;
    size_t n = 0;
    if (uri == NULL || strncmp(uri, "file:", 5) != 0) return 0;
    p = uri + 5;
    if (!strncmp(p, "//localhost/", 12)) p += 11;
    else if (!strncmp(p, "//", 2)) p += 2;
#ifdef _WIN32
    if (p[0] == '/' && p[1] && p[2] == ':') p++;   /* /C:/... */
#endif
    for (; *p && n + 1 < size; p++) {
        long code = *p == '%' ? hex_digits(p + 1, 2) : -1;
        if (code >= 0) {
            path[n++] = (char)code;
            p += 2;
        } else {
            path[n++] = *p;
        }
    }
    path[n] = '\0';
    return n + 1 < size;
}

static const char *blank(const char *p)
{
    while (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t') p++;
    return p;
}

/* A JSON string at p into out (escapes decoded; \u and exactly 4 hex digits, beyond ASCII as '?'): the text
   after it, or NULL. */
static const char *json_string(const char *p, char *out, size_t size)
{
    size_t n = 0;
    if (*p++ != '"') return NULL;
    for (; *p && *p != '"'; p++) {
        char c = *p;
        if (c == '\\') {
            static const char from[] = "\"\\/bfnrt", to[] = "\"\\/\b\f\n\r\t";
            const char *k = strchr(from, *++p);
            if (*p == 'u') {
                long code = hex_digits(p + 1, 4);
                if (code < 0) return NULL;
                c = code < 0x80 ? (char)code : '?';
                p += 4;
            } else if (k && *p) {
                c = to[k - from];
            } else {
                return NULL;
            }
        }
        if (n + 1 >= size) return NULL;
        out[n++] = c;
    }
    out[n] = '\0';
    return *p == '"' ? p + 1 : NULL;
}

typedef struct {
    int kind;                       /* TYPE_REAL (a number), TYPE_BOOLEAN, TYPE_STRING */
    double number;
    char text[STRING_SIZE];
} json_value;

static const char *json_scalar(const char *p, json_value *value)
{
    char *end;
    if (*p == '"') {
        value->kind = TYPE_STRING;
        return json_string(p, value->text, sizeof value->text);
    }
    if (!strncmp(p, "true", 4) || !strncmp(p, "false", 5)) {
        value->kind = TYPE_BOOLEAN;
        value->number = *p == 't';
        return p + (*p == 't' ? 4 : 5);
    }
    value->kind = TYPE_REAL;
    value->number = strtod(p, &end);
    return end == p ? NULL : end;
}

/* One configured parameter into the values; 0 and the error if it does not fit. */
static int apply(values *v, const char *name, const json_value *value, configuration *out)
{
    static const char *const type_names[] = {"Real", "Integer", "Boolean", "String"};
    for (int k = 0; k < N_VARIABLES; k++) {
        const variable_info *info = &VARIABLES[k];
        if (info->causality != CAUSALITY_PARAMETER || strcmp(info->name, name) != 0) continue;
        int fits = info->type == TYPE_STRING ? value->kind == TYPE_STRING
                 : info->type == TYPE_BOOLEAN ? value->kind == TYPE_BOOLEAN
                 : info->type == TYPE_INTEGER ? value->kind == TYPE_REAL && value->number == (int)value->number
                 : value->kind == TYPE_REAL;
        if (!fits) {
            snprintf(out->error, sizeof out->error, FILE_NAME ": unreadable (%s: not a %s)", name,
                     type_names[info->type]);
            return 0;
        }
        v->given[k] = 1;
        switch (info->type) {
        case TYPE_REAL: v->r[info->slot] = value->number; break;
        case TYPE_INTEGER: v->i[info->slot] = (int)value->number; break;
        case TYPE_BOOLEAN: v->b[info->slot] = value->number != 0; break;
        default: copy_string(v->s[info->slot], value->text);
        }
        return 1;
    }
    if (!out->unknown[0] || strcmp(name, out->unknown) < 0)   /* the first in sorted order, as Python names it */
        snprintf(out->unknown, sizeof out->unknown, "%s", name);
    return 1;
}

/* The "parameters" object at p: each entry applied; the text after it, or NULL. */
static const char *parameters(const char *p, values *v, configuration *out)
{
    char name[256];
    json_value value;
    if (*(p = blank(p)) != '{') return NULL;
    p = blank(p + 1);
    while (*p == '"') {
        if (!(p = json_string(p, name, sizeof name)) || *(p = blank(p)) != ':') return NULL;
        if (!(p = json_scalar(blank(p + 1), &value)) || !apply(v, name, &value, out)) return NULL;
        p = blank(p);
        if (*p == ',') p = blank(p + 1);
    }
    return *p == '}' ? p + 1 : NULL;
}

static int parse(const char *text, values *v, configuration *out)
{
    char key[64];
    json_value ignored;
    const char *p = blank(text);
    if (*p != '{') return 0;
    p = blank(p + 1);
    while (*p == '"') {
        if (!(p = json_string(p, key, sizeof key)) || *(p = blank(p)) != ':') return 0;
        p = blank(p + 1);
        if (!strcmp(key, "parameters")) {
            out->has_parameters = 1;
            p = parameters(p, v, out);
        } else if (!strcmp(key, "configured_from")) {
            p = json_string(p, out->configured_from, sizeof out->configured_from);
        } else {
            p = json_scalar(p, &ignored);
        }
        if (p == NULL) return 0;
        p = blank(p);
        if (*p == ',') p = blank(p + 1);
    }
    return *p == '}';
}

void read_configuration(const char *resource_uri, values *v, configuration *out)
{
    char path[4096 + sizeof FILE_NAME + 1];
    static const size_t room = MAX_TEXT;
    memset(out, 0, sizeof *out);
    if (!uri_path(resource_uri, path, 4096)) return;
    strcat(path, "/" FILE_NAME);
    FILE *file = fopen(path, "rb");
    if (file == NULL) return;
    out->present = 1;
    char *text = malloc(room + 1);
    size_t n = text ? fread(text, 1, room + 1, file) : 0;
    fclose(file);
    if (text == NULL || n > room) {
        snprintf(out->error, sizeof out->error, FILE_NAME ": unreadable (%s)", text ? "larger than 64 kB" : "no memory");
    } else {
        text[n] = '\0';
        if (!parse(text, v, out) && !out->error[0])
            snprintf(out->error, sizeof out->error, FILE_NAME ": unreadable (not the JSON of a configuration)");
        else if (!out->has_parameters && !out->error[0])
            snprintf(out->error, sizeof out->error, FILE_NAME ": unreadable ('parameters')");
    }
    free(text);
    if (!out->error[0] && out->unknown[0])
        snprintf(out->error, sizeof out->error, FILE_NAME ": %s: no such parameter", out->unknown);
}
