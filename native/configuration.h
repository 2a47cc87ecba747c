/* A configured copy's defaults (configuration.c). */
#ifndef CONFIGURATION_H
#define CONFIGURATION_H

#include "model.h"

typedef struct {
    int present;                    /* the FMU's resources hold twolink_configuration.json */
    int has_parameters;
    char configured_from[64];       /* the GUID of the FMU it was configured from */
    char unknown[256];              /* the first (sorted) configured name that is no parameter */
    char error[512];                /* why it cannot be used ("" if it can), the Python's words */
} configuration;

/* The configuration file of the resources at resource_uri into v's start values (what fits); out says what
   was found. No file: out->present is 0 and nothing changes. */
void read_configuration(const char *resource_uri, values *v, configuration *out);

#endif
