/*
 * gkdenoise filter plugin ABI.
 *
 * A filter plugin is a shared module that exports one C function,
 * GKD_FILTER_ENTRY_NAME, returning a static descriptor. The host checks the
 * descriptor (API version, parameter table) before it calls anything else, and
 * validates every user parameter against the declared type and range, so a
 * plugin's `run` only ever sees values inside its declared ranges.
 *
 * The ABI is plain C so that plugins may be built by another compiler or
 * standard library than the host. Bump GKD_FILTER_API_VERSION on any change
 * to these structs; the host refuses every other version.
 */
#ifndef GKDENOISE_FILTER_PLUGIN_H
#define GKDENOISE_FILTER_PLUGIN_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GKD_FILTER_API_VERSION 1
#define GKD_FILTER_ENTRY_NAME "gkd_filter_plugin_entry"

typedef enum gkd_param_type {
    GKD_PARAM_FLOAT = 1, /* any real value in [min, max] */
    GKD_PARAM_INT   = 2  /* an integer value in [min, max] */
} gkd_param_type;

typedef struct gkd_param_desc {
    const char* name; /* modifier name, e.g. "sigma_d" */
    gkd_param_type type;
    double default_value;
    double min_value;  /* inclusive unless min_exclusive */
    double max_value;  /* inclusive */
    int min_exclusive; /* nonzero: value must be > min_value (sigmas) */
    const char* help;  /* one line, printed by --help-filter */
} gkd_param_desc;

/* One filtering job: a whole image, interleaved float planes, row-major,
 * pixel (x, y) at index (y * width + x). */
typedef struct gkd_filter_job {
    int width;
    int height;
    const float* lab;      /* width*height*3: CIE L*, a*, b* (finite values) */
    const float* gradient; /* width*height*3: unit gradient or (0,0,0); NULL
                              unless the descriptor sets needs_gradient */
    float* out;            /* width*height*3: filtered L*, a*, b* */
    const double* params;  /* num_params values in descriptor order */
    int nthreads;          /* 0 = all hardware threads, 1 = no threading */
    char* error;           /* on failure, a NUL-terminated message here */
    size_t error_size;
} gkd_filter_job;

typedef struct gkd_filter_plugin {
    int api_version;     /* must equal GKD_FILTER_API_VERSION */
    const char* name;    /* the name --denoise:filter= selects */
    const char* summary; /* one line for --list-filters */
    const char* help;    /* paragraphs for --help-filter: method, units,
                            border handling, reference */
    int num_params;
    const gkd_param_desc* params;
    int needs_gradient; /* nonzero: job.gradient is provided */
    /* Returns 0 on success, nonzero after writing job->error. */
    int (*run)(const gkd_filter_job* job);
} gkd_filter_plugin;

typedef const gkd_filter_plugin* (*gkd_filter_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#if defined(__GNUC__)
#define GKD_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))
#else
#define GKD_PLUGIN_EXPORT extern "C"
#endif

#endif /* GKDENOISE_FILTER_PLUGIN_H */
