/* The parameters' checks: declarations.Declared.checked (ranges, choices, finiteness) and the cross-field
   rules of the settings classes' __post_init__, each with the Python one-line message. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

void copy_string(char *buffer, const char *text)
{
    size_t n = strlen(text);
    if (n >= STRING_SIZE) n = STRING_SIZE - 1;
    memcpy(buffer, text, n);
    buffer[n] = '\0';
}

void message_append(message_buffer *out, const char *format, ...)
{
    size_t used = strlen(out->text);
    va_list args;
    va_start(args, format);
    vsnprintf(out->text + used, sizeof out->text - used, format, args);
    va_end(args);
}

/* repr(float): the shortest digits that read back to the value, fixed notation for exponents -4 .. 15. */
void python_float_repr(double value, char *out, size_t size)
{
    char digits[32], text[40];
    int exponent = 0, precision;
    if (isnan(value)) { snprintf(out, size, "nan"); return; }
    if (isinf(value)) { snprintf(out, size, value > 0 ? "inf" : "-inf"); return; }
    for (precision = 1; precision <= 17; precision++) {
        snprintf(text, sizeof text, "%.*e", precision - 1, value);
        if (strtod(text, NULL) == value) break;
    }
    const char *c = text;
    int n = 0, negative = *c == '-';
    if (negative) c++;
    for (; *c && *c != 'e'; c++)
        if (*c != '.') digits[n++] = *c;
    exponent = atoi(c + 1);
    while (n > 1 && digits[n - 1] == '0') n--;
    digits[n] = '\0';
    char body[64];
    if (exponent >= -4 && exponent < 16) {
        if (exponent >= 0) {
            char whole[32], fraction[32];
            int k;
            for (k = 0; k <= exponent; k++) whole[k] = k < n ? digits[k] : '0';
            whole[k] = '\0';
            snprintf(fraction, sizeof fraction, "%s", n > exponent + 1 ? digits + exponent + 1 : "0");
            snprintf(body, sizeof body, "%s.%s", whole, fraction);
        } else {
            snprintf(body, sizeof body, "0.%.*s%s", -exponent - 1, "0000", digits);
        }
    } else {
        snprintf(body, sizeof body, "%c%s%s%se%c%02d", digits[0], n > 1 ? "." : "", digits + 1, "",
                 exponent < 0 ? '-' : '+', abs(exponent));
    }
    snprintf(out, size, "%s%s", negative ? "-" : "", body);
}

/* repr(str): single quotes unless the text has one and no double quote; backslashes and controls escaped. */
void python_str_repr(const char *value, char *out, size_t size)
{
    char quote = strchr(value, '\'') && !strchr(value, '"') ? '"' : '\'';
    size_t used = 0;
    if (size < 8) { if (size) out[0] = '\0'; return; }
    out[used++] = quote;
    for (const unsigned char *c = (const unsigned char *)value; *c && used + 6 < size; c++) {
        if (*c == '\\' || *c == (unsigned char)quote) {
            out[used++] = '\\';
            out[used++] = (char)*c;
        } else if (*c == '\n' || *c == '\t' || *c == '\r') {
            out[used++] = '\\';
            out[used++] = *c == '\n' ? 'n' : *c == '\t' ? 't' : 'r';
        } else if (*c < 0x20 || *c == 0x7f) {
            used += (size_t)snprintf(out + used, size - used, "\\x%02x", *c);
        } else {
            out[used++] = (char)*c;
        }
    }
    out[used++] = quote;
    out[used] = '\0';
}

static int in_range(double value, int has_min, double min, int exclusive_min, int has_max, double max)
{
    if (has_min && !(exclusive_min ? value > min : value >= min)) return 0;
    return !has_max || value <= max;
}

/* Declared.checked for a float. */
int check_real(message_buffer *out, const char *name, double value, int has_min, double min, int exclusive_min,
               int has_max, double max, const char *range_text)
{
    char text[40];
    python_float_repr(value, text, sizeof text);
    if (!isfinite(value)) {
        message_append(out, "%s = %s: must be a finite number", name, text);
        return 1;
    }
    if (in_range(value, has_min, min, exclusive_min, has_max, max)) return 0;
    message_append(out, "%s = %s: must be %s", name, text, range_text);
    return 1;
}

/* Declared.checked for an int. */
int check_integer(message_buffer *out, const char *name, int value, int has_min, double min, int exclusive_min,
                  int has_max, double max, const char *range_text)
{
    if (in_range(value, has_min, min, exclusive_min, has_max, max)) return 0;
    message_append(out, "%s = %d: must be %s", name, value, range_text);
    return 1;
}

/* Declared.checked for a str with choices. */
int check_string(message_buffer *out, const char *name, const char *value, const char *const *choices,
                 const char *range_text)
{
    char text[2 * STRING_SIZE];
    if (choices == NULL) return 0;
    for (const char *const *choice = choices; *choice; choice++)
        if (strcmp(*choice, value) == 0) return 0;
    python_str_repr(value, text, sizeof text);
    message_append(out, "%s = %s: must be %s", name, text, range_text);
    return 1;
}

/* plant_fmu.model.ArmParameters.__post_init__: lc <= l. */
int check_arm_lengths(message_buffer *out, double lc1, double l1, double lc2, double l2)
{
    double lc[2] = {lc1, lc2}, l[2] = {l1, l2};
    for (int i = 0; i < 2; i++)
        if (lc[i] > l[i]) {
            char a[40], b[40];
            python_float_repr(lc[i], a, sizeof a);
            python_float_repr(l[i], b, sizeof b);
            message_append(out, "lc%d = %s: must be <= l%d = %s", i + 1, a, i + 1, b);
            return 1;
        }
    return 0;
}

/* controller_fmu.core.ControllerSettings.__post_init__ after check(self) (the solver is ldp: checked before). */
int check_controller_horizons(message_buffer *out, int N1, int N2, int Nu, double lam, double tau_min1,
                              double tau_min2, double tau_max1, double tau_max2, const char *backend)
{
    double lo[2] = {tau_min1, tau_min2}, hi[2] = {tau_max1, tau_max2};
    if (N2 < N1) {
        message_append(out, "N2 = %d: must be >= N1 = %d", N2, N1);
        return 1;
    }
    if (Nu > N2) {
        message_append(out, "Nu = %d: must be <= N2 = %d", Nu, N2);
        return 1;
    }
    for (int i = 0; i < 2; i++)
        if (lo[i] >= hi[i]) {
            char a[40], b[40];
            python_float_repr(lo[i], a, sizeof a);
            python_float_repr(hi[i], b, sizeof b);
            message_append(out, "tau_min[%d] = %s: must be < tau_max[%d] = %s", i + 1, a, i + 1, b);
            return 1;
        }
    if (backend[0]) {
        char text[2 * STRING_SIZE];
        python_str_repr(backend, text, sizeof text);
        message_append(out, "backend = %s: only the cvxpy solver has a backend", text);
        return 1;
    }
    if (lam == 0 && N2 - N1 + 1 < Nu) {
        message_append(out, "lambda = 0: needs N2 - N1 + 1 >= Nu, or Gamma = [H; 0] is rank deficient");
        return 1;
    }
    return 0;
}

/* -- a restored state's fields: twolink_shared/data.py's checks, with its messages ------------------------- */

/* data.real: a finite number (or, not `finite`, any but NaN) within [low, high]. */
int check_state_real(message_buffer *out, const char *name, double value, double low, double high, int finite)
{
    char text[40];
    python_float_repr(value, text, sizeof text);
    if (finite && !isfinite(value)) {
        message_append(out, "%s = %s: must be a finite number", name, text);
        return 1;
    }
    if (low <= value && value <= high) return 0;  /* a NaN fails */
    message_append(out, "%s = %s: must be within [%g, %g]", name, text, low, high);
    return 1;
}

/* data.integer for a count kept in a double: an integer within [low, high]. */
int check_state_count(message_buffer *out, const char *name, double value, double low, double high)
{
    char text[40];
    python_float_repr(value, text, sizeof text);
    if (!(isfinite(value) && value == floor(value))) {
        message_append(out, "%s = %s: must be an integer", name, text);
        return 1;
    }
    if (low <= value && value <= high) return 0;
    message_append(out, "%s = %s: must be within [%.17g, %.17g]", name, text, low, high);
    return 1;
}

/* data.integer: within [low, high]. */
int check_state_integer(message_buffer *out, const char *name, int value, int low, int high)
{
    if (low <= value && value <= high) return 0;
    message_append(out, "%s = %d: must be within [%d, %d]", name, value, low, high);
    return 1;
}

/* data.text: a NUL within the buffer. */
int check_state_text(message_buffer *out, const char *name, const char *value, size_t size)
{
    if (memchr(value, '\0', size) != NULL) return 0;
    message_append(out, "%s: must be a string of at most %zu bytes", name, size - 1);
    return 1;
}

/* The values of a restored state as the FMI types allow them (data.boolean, data.text): each Boolean 0 or 1
   (fmi2SetBoolean stores no other), each String ended within its buffer, each given flag 0 or 1. */
int check_state_values(message_buffer *out, const values *v)
{
    for (int k = 0; k < N_VARIABLES; k++) {
        const variable_info *info = &VARIABLES[k];
        if (info->type == TYPE_BOOLEAN && v->b[info->slot] != 0 && v->b[info->slot] != 1) {
            message_append(out, "%s = %d: must be true or false", info->name, v->b[info->slot]);
            return 1;
        }
        if (info->type == TYPE_STRING && check_state_text(out, info->name, v->s[info->slot], STRING_SIZE)) return 1;
        if (v->given[k] > 1) {
            message_append(out, "%s: its given flag = %d: must be 0 or 1", info->name, v->given[k]);
            return 1;
        }
    }
    return 0;
}
