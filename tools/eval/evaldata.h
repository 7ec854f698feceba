/* What both evaluation tools share: reading the views (a bag-of-words TSV, a
 * view manifest, or a <class>/<file>.pcd folder, the last two through
 * hdp-dict and hdp-bow), the per-method configuration, the options common to
 * both tools, and a small thread pool. docs/evaluation.md has the formats. */
#ifndef EV_EVALDATA_H
#define EV_EVALDATA_H

#include <stddef.h>
#include <stdint.h>

#include "bowfile.h"
#include "hdp/hdp.h"

/* Feature parameters of the spin-image pipeline (the paper's IW, VS, SL, V). */
typedef struct ev_features {
    uint32_t image_width;     /* IW, bins */
    double voxel_size_m;      /* VS */
    double support_length_m;  /* SL */
    uint32_t words;           /* V, dictionary size */
    uint32_t shape_bins;      /* the global-shape channel (features.h): D2 bins, 0 = off */
    uint32_t extent_bins;     /* bins of each principal extent */
    double shape_tokens;      /* tokens of each of its two parts */
    double shape_max_m;       /* range of the D2 distances and the extents */
} ev_features;

/* Options common to both tools. */
typedef struct ev_options {
    const char *input;        /* BoW TSV, manifest TSV or class folder */
    const char *work;         /* folder for normalised manifests, dictionaries, BoWs */
    const char *tools;        /* folder of hdp-dict and hdp-bow ("" = next to this program) */
    const char *out;          /* output folder */
    ev_features feat;
    uint32_t methods;         /* bit m set: evaluate hdp_method m */
    uint64_t seed;
    uint32_t jobs;            /* threads */
    /* learner settings given on the command line, applied over each
     * method's defaults in the order given (ablations) */
    uint32_t n_knobs;
    struct ev_knob_value {
        uint32_t knob;        /* index in the tool's table of settings */
        double value;         /* enums as their numeric value */
    } knobs[48];
} ev_options;

/* Defaults, then argv[*i] (and its value) if it is a common option: 1 when
 * consumed, 0 when not common, -1 on a bad value (err filled). */
void ev_options_default(ev_options *o);
int ev_parse_option(ev_options *o, int argc, char **argv, int *i, char *err, size_t err_bytes);
extern const char ev_options_usage[];
/* The settings of the command line, as "--flag value" pairs in one line
 * (for the tools' reports); "" when none. */
void ev_knobs_describe(const ev_options *o, char *buf, size_t bytes);

/* The views, grouped by class, with an instance per view. */
typedef struct ev_data {
    tp_owned_dataset set;      /* set.data is what the open-ended protocol takes */
    uint32_t n_views;
    uint32_t *view_class;      /* [n_views] class index, views in set.views order */
    uint32_t *view_instance;   /* [n_views] instance index */
    uint32_t n_instances;
    uint32_t unknown_instances; /* views without an instance: each its own instance */
    uint32_t vocab;            /* V: the dictionary's size (header), else max id + 1 */
    uint32_t max_view_words;   /* most distinct words in one view */
    uint32_t max_view_tokens;  /* most tokens (rounded counts) in one view */
    char bow_path[4608];       /* the BoW TSV read */
} ev_data;

/* Reads o->input, computing features with o->feat unless it is a BoW TSV
 * (cached in o->work by the manifest's content and the parameters). Prints
 * what it runs. 0, or -1 with err filled. */
int ev_load(const ev_options *o, ev_data *d, char *err, size_t err_bytes);
void ev_free(ev_data *d);
/* 1 when path is a bag-of-words TSV (its first line is "# hdp-bow ..."). */
int ev_is_bow(const char *path);
/* Marks views with an empty or "?" instance as their own instances, indexes
 * the instances; used by ev_load, exposed for the tests. */
int ev_index(ev_data *d);

/* The one-line account of the data (classes, views, instances, unknown ones). */
void ev_describe(const ev_data *d, char *buf, size_t bytes);

/* Method keys: local_hdp, local_lda, lda, hdp, bow, bow_category (hdp_method
 * order), then EV_METHOD_PEER, gensim_local_hdp: the lab's gensim Local-HDP,
 * an external learner (peer.h), evaluated when named ("all" is the core's). */
#define EV_METHOD_PEER HDP_METHOD_COUNT
#define EV_METHOD_COUNT (HDP_METHOD_COUNT + 1)
const char *ev_method_key(hdp_method m);
int ev_method_parse(const char *key, hdp_method *m);

/* The configuration of method m for d under the options. */
void ev_config(const ev_options *o, const ev_data *d, hdp_method m, hdp_config *cfg);

/* A model in its own arena. */
typedef struct ev_model {
    void *arena;
    size_t bytes;
    hdp_model *m;
} ev_model;
hdp_status ev_model_init(ev_model *em, const hdp_config *cfg);
void ev_model_free(ev_model *em);

/* Runs task(user, k) for k in [0, n) on jobs threads. */
void ev_parallel(uint32_t n, uint32_t jobs, void (*task)(void *user, uint32_t k), void *user);

/* Wall-clock seconds (monotonic). */
double ev_now(void);
/* 1 when stderr is a terminal (progress lines). */
int ev_progress_on(void);

#endif
