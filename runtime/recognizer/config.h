/* The recognizer's configuration: an INI file (inih) and command-line flags.
 *
 *   [recognizer]  lcm_url, model_dir, dictionary, snapshot_every, dedup_entries,
 *                 unknown_threshold, cloud_scale, key, keyring, open_asks, ask_ranked
 *   [core]        every field of hdp_config by name (score = lda | hdp_bound)
 *   [fleet]       name, robot, batch_ms, lcm_url (issue 31, fleet.h)
 *
 * Flags: --config FILE (all sections), --core-config FILE ([core] only),
 * --lcm-url URL, --model-dir DIR, --dictionary FILE, --key FILE, --keyring FILE,
 * --set SECTION.KEY=VALUE.
 * Files are read first, in the order given, then the other flags in order. */
#ifndef REC_CONFIG_H
#define REC_CONFIG_H

#include <stdint.h>

#include "hdp/hdp.h"
#include "status.h"

typedef struct rec_config {
    char lcm_url[256];       /* "" = LCM's default (udpm://239.255.76.67:7667?ttl=0 or $LCM_DEFAULT_URL) */
    char model_dir[512];     /* snapshots and journal */
    char dictionary[512];    /* visual-word dictionary for clouds; "" = clouds refused */
    uint32_t snapshot_every; /* changes between snapshots, >= 1 */
    uint32_t dedup_entries;  /* (client, request) pairs remembered for retries, >= 1 */
    int unknown_on;          /* 1: an ask whose unknown score exceeds unknown_threshold is "unknown" */
    double unknown_threshold; /* hdp_unknown_score units (standard deviations), REC_UNKNOWN_MIN..MAX */
    double cloud_scale;      /* a cloud's points are scaled by this about the viewpoint before its
                              * words: a sensor's objects at another size than the dictionary's
                              * training views (REC_CLOUD_SCALE_MIN..MAX; 1 = as sent) */
    char key[512];           /* its key file; "" = $HDP_KEY (robot/auth.h) */
    char keyring[512];       /* the cell's keyring; "" = $HDP_KEYRING, else beside the key */
    int open_asks;           /* 1: unsigned asks and status requests are answered (0) */
    uint32_t ask_ranked;     /* ranked labels and scores an ask answers with, 1..REC_RANKED_MAX:
                              * the core's exact top N, pruned when fewer than every category */
    char fleet_name[32];     /* [fleet] name: the fleet it shares categories with; "" = none */
    char fleet_robot[48];    /* [fleet] robot: its origin id in provenance (its principal's name) */
    uint32_t fleet_batch_ms; /* [fleet] batch_ms: changes shared at most this often, >= 1 (50) */
    char fleet_lcm_url[256]; /* [fleet] lcm_url: where the cell's recognizers share; "" = lcm_url */
    hdp_config core;
} rec_config;

/* The range of recognizer.unknown_threshold, standard deviations. */
#define REC_UNKNOWN_MIN (-10.0)
#define REC_UNKNOWN_MAX 100.0
/* The range of recognizer.cloud_scale. */
#define REC_CLOUD_SCALE_MIN 0.01
#define REC_CLOUD_SCALE_MAX 100.0
/* The most ranked labels a result carries (hdpmsg_result_t.MAX_RANKED). */
#define REC_RANKED_MAX 16u
/* The shipped threshold (docs/core.md, "Open set": chosen on the selection seeds). */
#define REC_UNKNOWN_DEFAULT 0.963

/* Defaults: LCM's URL, model_dir "hdp-model", no dictionary, a snapshot every
 * 100 changes, 4096 dedup entries, unknown answers on at REC_UNKNOWN_DEFAULT,
 * REC_RANKED_MAX ranked labels, hdp_config_default() with V = 90. */
void rec_config_default(rec_config *c);
/* One setting; REC_ERR_CONFIG names an unknown key or a bad value. */
rec_status rec_config_set(rec_config *c, const char *section, const char *key, const char *value,
                          rec_why *why);
/* Reads an INI file; only_section NULL reads every section. */
rec_status rec_config_load(rec_config *c, const char *path, const char *only_section,
                           rec_why *why);
/* Applies argv[first..argc) as described above; then checks the result. */
rec_status rec_config_args(rec_config *c, int argc, char **argv, int first, rec_why *why);
/* Checks the recognizer settings and the core configuration. */
rec_status rec_config_check(const rec_config *c, rec_why *why);
/* Fills the sizes left 0 ("from the dictionary", the defaults): vocab_size
 * from the dictionary's vocabulary (hdp_dict_vocab; dictionary_vocab 0: no
 * dictionary, then 90), max_view_words from vocab_size. */
void rec_config_resolve(hdp_config *core, uint32_t dictionary_vocab);

#endif
