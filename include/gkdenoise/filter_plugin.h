// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
/*
 * gkdenoise filter plugin ABI, version 2.
 *
 * A filter plugin is a shared module that exports one C function,
 * GKD_FILTER_ENTRY_NAME, returning a static descriptor. The host checks the
 * descriptor (API version, struct sizes, parameter and layer tables) before it
 * calls anything else, and validates every user parameter against the
 * declared type and range, so a plugin's `run` only ever sees values inside
 * its declared ranges and every layer it declared as required.
 *
 * The ABI is plain C so that plugins may be built by another compiler or
 * standard library than the host, and this header compiles as C and C++.
 *
 * Growing the ABI. Every struct starts with `struct_size`, set by whoever
 * fills it in (sizeof at its build). A new field is only ever appended; a
 * reader checks struct_size before touching a field past the ones it knew,
 * and arrays of structs are walked with the struct_size of their elements.
 * So fields can be added without a version bump. GKD_FILTER_API_VERSION
 * changes only when a field's meaning changes; the host refuses every other
 * version, naming both.
 */
#ifndef GKDENOISE_FILTER_PLUGIN_H
#define GKDENOISE_FILTER_PLUGIN_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GKD_FILTER_API_VERSION 2
#define GKD_FILTER_ENTRY_NAME "gkd_filter_plugin_entry"

typedef enum gkd_param_type {
    GKD_PARAM_FLOAT = 1, /* any real value in [min, max] */
    GKD_PARAM_INT   = 2  /* an integer value in [min, max] */
} gkd_param_type;

typedef struct gkd_param_desc {
    size_t struct_size; /* sizeof(gkd_param_desc) */
    const char* name;   /* modifier name, e.g. "sigma_d" */
    gkd_param_type type;
    double default_value;
    double min_value;  /* inclusive unless min_exclusive */
    double max_value;  /* inclusive */
    int min_exclusive; /* nonzero: value must be > min_value (sigmas) */
    const char* help;  /* one line, printed by --help-filter */
} gkd_param_desc;

/*
 * Layers are named images: `channels` interleaved floats per pixel, row-major,
 * pixel (x, y) at (y * width + x) * channels. The names a plugin may declare,
 * and what the host puts in them (all finite):
 *
 *   indirect_lab      3  the indirect light in CIE L*, a*, b* (the paper's input)
 *   gradient          3  unit density gradient, or (0,0,0) where there is none
 *   mask              1  fraction of the pixel that shows the medium, in [0, 1]
 *   depth             1  distance to the medium's surface
 *   optical_depth     1  optical depth along the camera ray
 *   direct, indirect  3  linear RGB light after one / after several scatterings
 *   direct_a, direct_b, indirect_a, indirect_b
 *                     3  linear RGB means of two disjoint halves of the samples
 *   direct_variance, indirect_variance
 *                     3  variance of the pixel means of direct / indirect
 *   guide_direct, guide_indirect
 *                     3  noise-free estimates of direct / indirect (linear RGB)
 *   guide_transmitted 3  noise-free background seen through the medium (part
 *                        of guide_direct)
 *   remainder         3  colour - direct - indirect, for a production
 *                        renderer's frame, whose light layers leave the
 *                        background out (in gkrender's, direct holds it)
 *   remainder_a, remainder_b, remainder_variance
 *                     3  the same of the half buffers, and its variance
 *
 * The host makes the remainder layers; the others come from the file.
 * Outputs are "indirect_lab" (then the host converts it back to linear), or
 * "direct", "indirect" and "remainder" in linear RGB; an optional output may
 * be passed NULL (no remainder output without a remainder input).
 * docs/aovs.md has the details.
 */
#define GKD_LAYER_OPTIONAL 1 /* the host may pass NULL pixels */

typedef struct gkd_layer_desc {
    size_t struct_size; /* sizeof(gkd_layer_desc) */
    const char* name;   /* from the list above */
    int channels;       /* must match the list */
    int flags;          /* GKD_LAYER_* */
} gkd_layer_desc;

typedef struct gkd_layer {
    size_t struct_size; /* sizeof(gkd_layer) */
    const char* name;
    int channels;
    float* pixels; /* width*height*channels; read-only for inputs; NULL for an
                      optional input the image does not have */
} gkd_layer;

/* Called by the plugin now and then with its progress in [0, 1], from any
 * thread but from one at a time (the host's callback is not reentrant). A
 * nonzero return asks it to stop: it returns GKD_RUN_CANCELLED as soon as it
 * can. */
typedef int (*gkd_progress_fn)(void* context, double fraction);

#define GKD_RUN_OK 0
#define GKD_RUN_FAILED 1    /* after writing job->error */
#define GKD_RUN_CANCELLED 2 /* the progress callback asked to stop */

/* One filtering job: a whole image. `inputs` and `outputs` follow the order
 * of the descriptor's tables, one entry each. */
typedef struct gkd_filter_job {
    size_t struct_size; /* sizeof(gkd_filter_job) */
    int width;
    int height;
    const gkd_layer* inputs;
    int num_inputs;
    const gkd_layer* outputs;
    int num_outputs;
    const double* params; /* num_params values in descriptor order */
    int nthreads;         /* 0 = all hardware threads, 1 = no threading */
    gkd_progress_fn progress;
    void* progress_context;
    char* error; /* on failure, a NUL-terminated message here */
    size_t error_size;
    /* The pixels whose result the host uses: columns [region_x_begin,
     * region_x_end) of rows [region_y_begin, region_y_end), never empty. A
     * plugin may compute only those (reading any pixel it needs); the rest
     * of each output may stay as the host passed it. Appended within
     * version 2: a job whose struct_size ends before region_y_end comes
     * from an older host and covers the whole image (pixel_region.h's
     * job_region() reads it so). */
    int region_x_begin, region_y_begin, region_x_end, region_y_end;
    /* Within that box, the pixels whose result the host uses, if not all: a
     * bit per pixel, set where used, bit x % 8 of byte
     * y * ((width + 7) / 8) + x / 8 (rows start on a byte); NULL for every
     * pixel of the box. (Bits, not bytes: at 4K a byte map was 16 MB of a
     * peak held to 1.6x the input.) For the paper's filters the host marks mask > 0 for the
     * chosen filter and mask < 1 for the bilateral, so neither computes
     * inside the other's part of a cloud. Appended within version 2, like
     * the box (job_region() reads both). */
    const unsigned char* region_pixels;
} gkd_filter_job;

/* The filter covers only the pixels that show the medium, as the paper's
 * filters do: the host runs it where mask > 0, the bilateral where mask < 1,
 * and blends the two by the mask in linear light. */
#define GKD_FILTER_MEDIUM_ONLY 1

typedef struct gkd_filter_plugin {
    size_t struct_size;  /* sizeof(gkd_filter_plugin) */
    int api_version;     /* must equal GKD_FILTER_API_VERSION */
    const char* name;    /* the name --denoise:filter= selects */
    const char* summary; /* one line for --list-filters */
    const char* help;    /* paragraphs for --help-filter: method, units,
                            border handling, reference */
    int num_params;
    const gkd_param_desc* params;
    int num_inputs;
    const gkd_layer_desc* inputs;
    int num_outputs;
    const gkd_layer_desc* outputs;
    int flags; /* GKD_FILTER_* */
    /* Returns GKD_RUN_OK, GKD_RUN_FAILED or GKD_RUN_CANCELLED. */
    int (*run)(const gkd_filter_job* job);
} gkd_filter_plugin;

typedef const gkd_filter_plugin* (*gkd_filter_entry_fn)(void);

#ifdef __cplusplus
}
#endif

/* Put before the definition of the entry point, in C or C++:
 *   GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void) */
#ifdef __cplusplus
#define GKD_EXTERN_C extern "C"
#else
#define GKD_EXTERN_C
#endif
#if defined(__GNUC__)
#define GKD_PLUGIN_EXPORT GKD_EXTERN_C __attribute__((visibility("default")))
#else
#define GKD_PLUGIN_EXPORT GKD_EXTERN_C
#endif

#endif /* GKDENOISE_FILTER_PLUGIN_H */
