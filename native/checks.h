/* The parameters' checks of declarations.Declared.checked and the models' cross-field rules, with the
   Python messages; Python's repr of the values they quote. No FMI in here. */
#ifndef CHECKS_H
#define CHECKS_H

#include <stddef.h>

/* A one-line message being written. */
typedef struct {
    char text[512];
} message_buffer;

void copy_string(char *buffer, const char *text);  /* into a STRING_SIZE buffer, truncated */
void python_float_repr(double value, char *out, size_t size);   /* repr(float) */
void python_str_repr(const char *value, char *out, size_t size); /* repr(str) */
void message_append(message_buffer *out, const char *format, ...);

int check_real(message_buffer *out, const char *name, double value, int has_min, double min, int exclusive_min,
               int has_max, double max, const char *range_text);
int check_integer(message_buffer *out, const char *name, int value, int has_min, double min, int exclusive_min,
                  int has_max, double max, const char *range_text);
int check_string(message_buffer *out, const char *name, const char *value, const char *const *choices,
                 const char *range_text);
int check_arm_lengths(message_buffer *out, double lc1, double l1, double lc2, double l2);
int check_controller_horizons(message_buffer *out, int N1, int N2, int Nu, double lam, double tau_min1,
                              double tau_min2, double tau_max1, double tau_max2, const char *backend);

/* A restored state's fields (twolink_shared/data.py): 1 and the message in out if the value does not fit. */
int check_state_real(message_buffer *out, const char *name, double value, double low, double high, int finite);
int check_state_count(message_buffer *out, const char *name, double value, double low, double high);
int check_state_integer(message_buffer *out, const char *name, int value, int low, int high);
int check_state_text(message_buffer *out, const char *name, const char *value, size_t size);

#endif
