/*
 * libhdp - open-ended object category learning with Local-HDP in fixed memory.
 *
 * One online-variational hierarchical Dirichlet process per object category
 * (Ayoobi et al., "Local-HDP", after Wang, Paisley & Blei 2011). A view of an
 * object is a bag of visual words; teaching a view updates only its category's
 * model; asking scores the view against every category and ranks them.
 *
 * Memory: the caller asks hdp_arena_bytes() for the exact size, hands a buffer
 * of that size to hdp_init(), and the library never allocates after that. It
 * never prints, exits or aborts: every call returns an hdp_status, and a call
 * that fails leaves the model exactly as it was.
 *
 * Threads: a model is not thread-safe; use one model per thread, or a lock.
 *
 * Names follow the paper's roles, not Wang's code: max_topics is K, the
 * category-level truncation (gensim's T); max_view_topics is T, the view-level
 * truncation (gensim's K).
 */
#ifndef HDP_HDP_H
#define HDP_HDP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The real type of the whole core, chosen at build time (HDP_REAL_FLOAT=1 for float). */
#if defined(HDP_REAL_FLOAT) && HDP_REAL_FLOAT
typedef float hdp_real;
#else
typedef double hdp_real;
#endif

#define HDP_LABEL_MAX 32u /* bytes of a label, including the terminating NUL */

/* This header's version: raised whenever a public struct or enum changes. */
#define HDP_HEADER_VERSION 3u
/* The interface a caller is compiled against: the header's version and the
 * width of hdp_real in bytes. hdp_init passes it to the library, which refuses
 * a caller whose value is not its own (HDP_ERR_ABI). */
#define HDP_ABI (((uint32_t)HDP_HEADER_VERSION << 8) | (uint32_t)sizeof(hdp_real))

/* What every call returns: HDP_OK, or why it did nothing. Numbers are
 * stable: new statuses are added before HDP_STATUS_COUNT. */
typedef enum hdp_status {
    HDP_OK = 0,
    HDP_ERR_NULL,                 /* a required pointer argument is NULL */
    /* configuration, one per field */
    HDP_ERR_CFG_MAX_CATEGORIES,   /* max_categories must be 1..4096 */
    HDP_ERR_CFG_MAX_TOPICS,       /* max_topics (K) must be 2..1000 */
    HDP_ERR_CFG_MAX_VIEW_TOPICS,  /* max_view_topics (T) must be 2..max_topics */
    HDP_ERR_CFG_VOCAB,            /* vocab_size (V) must be 2..1000000 */
    HDP_ERR_CFG_MAX_VIEW_WORDS,   /* max_view_words must be 1..vocab_size */
    HDP_ERR_CFG_MAX_STORED_VIEWS, /* max_stored_views must be 1..1000 */
    HDP_ERR_CFG_ALPHA0,           /* alpha0 must be finite and > 0 */
    HDP_ERR_CFG_GAMMA,            /* gamma must be finite and > 0 */
    HDP_ERR_CFG_ETA,              /* eta must be finite and > 0 */
    HDP_ERR_CFG_TAU0,             /* tau0 must be finite and > 0 */
    HDP_ERR_CFG_KAPPA,            /* kappa must be in (0.5, 1] */
    HDP_ERR_CFG_TOLERANCE,        /* estep_tolerance, ask.tolerance > 0, ask.score_tolerance >= 0, finite */
    HDP_ERR_CFG_MAX_ITER,         /* estep_max_iter and ask.max_iter must be 1..10000 */
    HDP_ERR_CFG_REPLAY,           /* replay_views must be 0..max_stored_views */
    HDP_ERR_CFG_THRESHOLD,        /* ask.topic_threshold and the prune weights must be in [0, 1) */
    HDP_ERR_CFG_SCORE,            /* ask.score is not an hdp_score value, or ask.nearest_weight < 0 */
    HDP_ERR_CFG_METHOD,           /* method is not an hdp_method value */
    HDP_ERR_CFG_GIBBS,            /* gibbs_sweeps must be 1..10000, max_view_tokens 1..65535 */
    /* init */
    HDP_ERR_ARENA_SMALL,          /* the arena is smaller than hdp_arena_bytes() */
    HDP_ERR_ARENA_ALIGN,          /* the arena is not aligned to HDP_ARENA_ALIGN bytes */
    /* views */
    HDP_ERR_VIEW_EMPTY,           /* a view with no words */
    HDP_ERR_VIEW_TOO_MANY_WORDS,  /* more distinct words than max_view_words */
    HDP_ERR_WORD_ID,              /* a word id >= vocab_size */
    HDP_ERR_WORD_DUPLICATE,       /* a word id appears twice in one view */
    HDP_ERR_COUNT,                /* a count that is zero, negative, NaN or infinite */
    HDP_ERR_VIEW_TOO_MANY_TOKENS, /* LDA baselines: more rounded tokens than max_view_tokens */
    /* labels and categories */
    HDP_ERR_LABEL_EMPTY,          /* an empty label */
    HDP_ERR_LABEL_TOO_LONG,       /* a label of HDP_LABEL_MAX bytes or more */
    HDP_ERR_TABLE_FULL,           /* a new label but all max_categories slots are taken */
    HDP_ERR_UNKNOWN_LABEL,        /* correct() to a label that was never taught */
    HDP_ERR_NO_CATEGORIES,        /* ask() before anything was taught */
    HDP_ERR_CATEGORY_INDEX,       /* a category index >= hdp_num_categories() */
    HDP_ERR_NUMERIC,              /* a result was not finite; the update was not applied */
    /* buffers and snapshots */
    HDP_ERR_BUFFER_SMALL,         /* an output buffer is too small */
    HDP_ERR_SNAP_TRUNCATED,       /* snapshot shorter than its header or its stated size */
    HDP_ERR_SNAP_MAGIC,           /* not a libhdp snapshot */
    HDP_ERR_SNAP_VERSION,         /* a snapshot format version this build does not read */
    HDP_ERR_SNAP_CHECKSUM,        /* checksum mismatch: the bytes are corrupt */
    HDP_ERR_SNAP_CONFIG,          /* snapshot taken with another configuration or real type */
    HDP_ERR_SNAP_CORRUPT,         /* checksum ok but the content is inconsistent */
    /* inspection */
    HDP_ERR_VIEW_INDEX,           /* a stored-view index >= the category's views_stored */
    HDP_ERR_NO_TOPICS,            /* the method (a BoW) has no topics */
    /* configuration, fields added later */
    HDP_ERR_CFG_TEACH,            /* replay_order or rate_step not an enum value, teach_passes not 1..100 */
    HDP_ERR_CFG_INIT,             /* init_mass must be finite and > 0 */
    /* init, added later */
    HDP_ERR_ABI,                  /* the caller was built with another hdp.h version or hdp_real */
    /* fleet: snapshots and category blobs of another layout, person's operations (issue 31) */
    HDP_ERR_SNAP_VOCAB,           /* snapshot or blob of another vocabulary size V */
    HDP_ERR_SNAP_TOPICS,          /* snapshot or blob of another topic count K */
    HDP_ERR_SNAP_DICTIONARY,      /* snapshot or blob of another dictionary (hdp_set_dictionary) */
    HDP_ERR_SNAP_FIT,             /* more categories, stored views, words or tokens per view than
                                     this model's arena holds */
    HDP_ERR_NOT_PORTABLE,         /* a shared-topic method: its categories cannot be exported,
                                     imported or undone one by one */
    HDP_ERR_NO_UNDO,              /* the model's last teach or correct was not of this label (or
                                     was undone, forgotten, merged into or decoded over since) */
    HDP_ERR_LABEL_TAKEN,          /* rename to a label the model already has */
    HDP_STATUS_COUNT
} hdp_status;

/* A short English reason for a status; never NULL. */
const char *hdp_status_str(hdp_status status);
/* The status's enumerator name ("HDP_ERR_COUNT"); "HDP_STATUS_UNKNOWN" for a
 * value outside the enum. Never NULL. */
const char *hdp_status_name(hdp_status status);

/* The learning method. Every method has the same teach / ask / correct
 * interface and obeys the same fixed-memory rules, so tools treat them alike.
 * The topic-model baselines use max_topics as their fixed topic count. */
typedef enum hdp_method {
    HDP_METHOD_LOCAL_HDP = 0, /* one online HDP per category (the paper) */
    HDP_METHOD_LOCAL_LDA,     /* one LDA per category, collapsed Gibbs (Kasaei et al. 2019);
                                 ask: the view's likelihood under each category's LDA */
    HDP_METHOD_SHARED_LDA,    /* one LDA over all categories (collapsed Gibbs); ask: nearest
                                 stored view by topic proportions */
    HDP_METHOD_SHARED_HDP,    /* one online HDP over all categories; ask: nearest stored
                                 view by topic proportions */
    HDP_METHOD_BOW,           /* ask: nearest stored view by normalised bag of words */
    HDP_METHOD_BOW_CATEGORY,  /* one word histogram per category, every view taught
                                 (multinomial naive Bayes, Kasaei et al. 2015); ask: the
                                 view's log-likelihood, counts smoothed by eta */
    HDP_METHOD_COUNT
} hdp_method;

/* How ask() scores a view against a category. */
typedef enum hdp_score {
    HDP_SCORE_LDA = 0,  /* the paper's: convert the category to an LDA, bound of its E-step */
    HDP_SCORE_HDP_BOUND, /* the view-level HDP lower bound of the category's E-step */
    HDP_SCORE_LDA_NEAREST, /* beyond the paper: the LDA score per token of the view minus
                              nearest_weight times the chi-squared distance of its
                              normalised words to the category's nearest stored view */
    HDP_SCORE_COUNT
} hdp_score;

/* Which views one teach updates the category with, in order (Algorithm 1
 * repeats "use an object view to update the parameters"). "Others" are up to
 * replay_views stored views of the category besides the new one. */
typedef enum hdp_replay {
    HDP_REPLAY_NEWEST = 0, /* the new view, then the others newest first */
    HDP_REPLAY_NEW_LAST,   /* the newest others oldest first, then the new view */
    HDP_REPLAY_RANDOM,     /* others drawn at random from the ring, in random order
                              (seeded by seed, category and teach), then the new view */
    HDP_REPLAY_COUNT
} hdp_replay;

/* What the learning-rate counter t of rho = (tau0 + t)^-kappa counts. */
typedef enum hdp_rate {
    HDP_RATE_PER_UPDATE = 0, /* every M-step, replays included (gensim's updatect) */
    HDP_RATE_PER_VIEW,       /* views taught: every update of one teach takes one rho */
    HDP_RATE_COUNT
} hdp_rate;

/* How ask() answers: options that may change per process or between calls
 * (hdp_set_ask) without touching what the model learned. A snapshot does not
 * record them: one written under some options loads and answers under others. */
typedef struct hdp_ask_options {
    hdp_score score;           /* ask() score */
    double nearest_weight;     /* HDP_SCORE_LDA_NEAREST: weight of the nearest-view distance
                                  (a chi-squared distance, 0..2) against the mean
                                  log-likelihood per token; >= 0 */
    double tolerance;          /* LDA E-step of ask(): stop when mean |d gamma| is below */
    uint32_t max_iter;         /* and after at most this many iterations */
    double score_tolerance;    /* or when the score's relative change over 4 iterations
                                  is below this; 0 = off (gensim's rule only) */
    double prune_weight;       /* ask() skips topics with E[sigma_k] below this; 0 = exact */
    double topic_threshold;    /* a topic is "used" (hdp_category_info) when E[sigma_k]
                                  exceeds this */
} hdp_ask_options;

/* The one spelling of each value of the enums above, for every tool, binding
 * and file (command lines, ini keys, Python, JSON): index i names value i, and
 * a NULL ends each table. */
extern const char *const hdp_method_names[HDP_METHOD_COUNT + 1]; /* "local_hdp", ... "bow_category" */
extern const char *const hdp_score_names[HDP_SCORE_COUNT + 1];   /* "lda", "hdp_bound", "lda_nearest" */
extern const char *const hdp_replay_names[HDP_REPLAY_COUNT + 1]; /* "newest", "new_last", "random" */
extern const char *const hdp_rate_names[HDP_RATE_COUNT + 1];     /* "per_update", "per_view" */
/* The value that names (one of the tables above) gives to name, reading '-'
 * as '_' (the spelling of older Python code: "local-hdp"); -1 when none. */
int hdp_name_find(const char *const *names, const char *name);

/* Everything fixed at init: the truncations and sizes the arena is laid out
 * for, the priors, the learning rate and the stopping rules of teach (what a
 * snapshot must match), and the ask options the model starts with (what it
 * need not). */
typedef struct hdp_config {
    uint32_t max_categories;   /* C_max: category slots, preallocated */
    uint32_t max_topics;       /* K: topics per category (gensim's T) */
    uint32_t max_view_topics;  /* T: topics per view (gensim's K) */
    uint32_t vocab_size;       /* V: dictionary size (visual words) */
    uint32_t max_view_words;   /* distinct words per view */
    uint32_t max_stored_views; /* ring of stored views per category (oldest evicted) */
    double alpha0;             /* view-level concentration */
    double gamma;              /* category-level concentration */
    double eta;                /* topic Dirichlet prior */
    double tau0;               /* learning-rate offset: rho_t = (tau0 + t)^-kappa, t = 1, 2, ... */
    double kappa;              /* learning-rate decay, in (0.5, 1] */
    double estep_tolerance;    /* stop the view E-step when the bound's relative change is below */
    uint32_t estep_max_iter;   /* and after at most this many iterations */
    double estep_prune_weight; /* teach's E-step truncates after the last topic with
                                  E[sigma_k] >= this (used ones and spares); 0 = all K */
    uint32_t replay_views;     /* stored views of the category replayed after each teach */
    uint64_t seed;             /* with a category's label, seeds its random start (any slot, any robot) */
    hdp_method method;         /* HDP_METHOD_LOCAL_HDP unless comparing with a baseline */
    uint32_t gibbs_sweeps;     /* LDA baselines: Gibbs sweeps per teach over the new view
                                  and the replayed ones, and per ask over the view */
    uint32_t max_view_tokens;  /* LDA baselines: tokens (rounded counts) per view */
    hdp_replay replay_order;   /* which stored views a teach replays, in what order */
    uint32_t teach_passes;     /* passes over that sequence per teach, 1..100 */
    hdp_rate rate_step;        /* what the learning-rate counter counts */
    double init_mass;          /* the random start of a category's topics: Gamma(1, 1)
                                  pseudo-counts, init_mass / (K V) per entry and view of
                                  corpus (gensim: 100, with D = 1 view for a category) */
    hdp_ask_options ask;       /* not part of a snapshot's identity */
} hdp_config;

/* The defaults: the paper's settings (alpha0 = gamma = 1, K = 100, T = 10),
 * gensim HdpModel's learning rate (tau0 64, kappa 1), and three choices of
 * the study of docs/core.md: the score HDP_SCORE_LDA_NEAREST with
 * ask.nearest_weight 3 (cfg.ask.score = HDP_SCORE_LDA is the paper's), that
 * rate rather than Wang's (tau0 1, kappa 0.6), and 50 stored views per
 * category rather than 20 (set the old values to load a model stored before
 * a change). */
void hdp_config_default(hdp_config *cfg);

/* The defaults for one method: hdp_config_default() with cfg->method set,
 * except the category BoW, whose eta is 1 (Laplace smoothing of word counts),
 * and the shared HDP, whose E-step stops at gensim's tolerance of 1e-4. */
void hdp_config_method_default(hdp_config *cfg, hdp_method method);

/* HDP_OK, or the status naming the first invalid field (cfg->ask included). */
hdp_status hdp_config_check(const hdp_config *cfg);
/* HDP_OK, or the status naming the first invalid ask option. */
hdp_status hdp_ask_check(const hdp_ask_options *ask);

#define HDP_ARENA_ALIGN 64u /* bytes: the arena's required alignment (a cache line) */

/* Exact arena size for a valid configuration, in bytes; 0 when cfg is invalid. */
size_t hdp_arena_bytes(const hdp_config *cfg);

typedef struct hdp_model hdp_model; /* lives at the start of the arena */

/* Lays out the arena and returns the model inside it. The arena must be
 * HDP_ARENA_ALIGN-aligned and at least hdp_arena_bytes(cfg) long, and it must
 * outlive the model; there is nothing to free. Call it as hdp_init(cfg, arena,
 * arena_bytes, out): the macro passes the caller's HDP_ABI, and a library
 * built with another header version or hdp_real returns HDP_ERR_ABI. */
hdp_status hdp_init_abi(const hdp_config *cfg, void *arena, size_t arena_bytes, hdp_model **out, uint32_t abi);
#define hdp_init(cfg, arena, arena_bytes, out) hdp_init_abi((cfg), (arena), (arena_bytes), (out), HDP_ABI)
/* The library's own HDP_ABI, as it was built. */
uint32_t hdp_abi(void);

/* One view: n distinct word ids with positive counts (two arrays of n). */
typedef struct hdp_bow {
    const uint32_t *ids;
    const hdp_real *counts;
    uint32_t n;
} hdp_bow;

/* Teach a view of the category named label, creating the category when new. */
hdp_status hdp_teach(hdp_model *m, const char *label, const hdp_bow *view);

/* Corrective feedback: the view belongs to the already known category true_label. */
hdp_status hdp_correct(hdp_model *m, const char *true_label, const hdp_bow *view);

/* The answer of ask(): arrays of `capacity` entries supplied by the caller. */
typedef struct hdp_answer {
    uint32_t *ranked;   /* category indices, best first */
    hdp_real *scores;   /* score of ranked[i]: log-likelihood bound, higher is better */
    uint32_t capacity;  /* entries of ranked and scores, >= 1: the top-N the caller needs */
    uint32_t n;         /* out: entries written, min(capacity, hdp_num_categories()) */
    uint32_t best;      /* out: ranked[0] */
} hdp_answer;

/* Score the view against every category and rank them. Does not change what
 * the model has learned (it uses only scratch memory in the arena).
 * The answer's n entries are exactly the first n of the exhaustive answer
 * (capacity >= hdp_num_categories(): every category scored): the same
 * categories in the same order with the same scores, ties by lower index.
 * With a smaller capacity the ask is pruned where the score has an upper
 * bound (Local-HDP's LDA scores, the shipped one included): categories are
 * scored in the order of their bounds until the n-th best score found beats
 * every bound left, so asking for the top 1 costs a few categories' scores.
 * A caller that needs every score (a sum over views, a threshold on the
 * k-th) passes capacity hdp_num_categories() or more; a pruned ask fails
 * with HDP_ERR_NUMERIC only when a category it scored is not finite. */
hdp_status hdp_ask(hdp_model *m, const hdp_bow *view, hdp_answer *answer);

/* One category as hdp_category() reports it. */
typedef struct hdp_category_info {
    const char *label;     /* points into the model; valid until the next decode, import,
                              forget, undo or rename */
    uint32_t views_taught; /* |c|: views taught or corrected into this category */
    uint32_t corrections;  /* of which corrections */
    uint32_t views_stored; /* views held in the category's ring */
    uint32_t updates;      /* t_c: M-steps applied (views taught plus replays) */
    uint32_t topics_used;  /* Local-HDP: topics with E[sigma_k] > topic_threshold;
                              Local-LDA: topics holding tokens; 0 for the other methods */
} hdp_category_info;

/* Categories taught so far; their indices are 0..n-1 in the order first taught. */
uint32_t hdp_num_categories(const hdp_model *m);
/* The category at index (HDP_ERR_CATEGORY_INDEX past the last). */
hdp_status hdp_category(const hdp_model *m, uint32_t index, hdp_category_info *info);
/* HDP_OK and *index for a known label, HDP_ERR_UNKNOWN_LABEL otherwise. */
hdp_status hdp_find(const hdp_model *m, const char *label, uint32_t *index);
/* The model's configuration (NULL for NULL): the one it was initialised with,
 * its ask options as hdp_set_ask last set them. */
const hdp_config *hdp_model_config(const hdp_model *m);
/* Changes how the model answers from the next ask() on; what it learned and
 * its snapshot stay as they were. Costs one pass over every category's topics
 * (the pruned LDA it asks is rebuilt). On error the options are unchanged. */
hdp_status hdp_set_ask(hdp_model *m, const hdp_ask_options *ask);

/* What a category has learned, for inspection (read-only; nothing changes).
 * Topics of category `index`, K = max_topics of them, into weight[K] and
 * word[K][V] (row-major; either may be NULL):
 *   Local-HDP: weight = E[sigma_k], the expected stick weights; word = the
 *     topics' Dirichlet parameters lambda_kw (the prior eta included).
 *   Local-LDA: weight = the share of the category's tokens on topic k;
 *     word = token counts n_kw.
 *   Shared HDP / shared LDA: the one shared model's, whatever the index.
 *   BoW, category BoW: HDP_ERR_NO_TOPICS. */
hdp_status hdp_category_topics(const hdp_model *m, uint32_t index, hdp_real *weight, hdp_real *word);
/* Stored view j of category `index`, j = 0 the oldest of its views_stored.
 * The arrays point into the model: valid until the next teach, correct or
 * decode. */
hdp_status hdp_category_view(const hdp_model *m, uint32_t index, uint32_t j, hdp_bow *view);

/* Snapshots: the whole learned state, versioned and checksummed (CRC-32),
 * little-endian whatever the host. */
size_t hdp_encoded_bytes(const hdp_model *m);
/* An upper bound of hdp_encoded_bytes() for any model of this configuration
 * (0 when cfg is invalid): size a snapshot buffer once, at start. */
size_t hdp_encoded_bytes_max(const hdp_config *cfg);
/* Writes the snapshot into buf (HDP_ERR_BUFFER_SMALL when capacity is less
 * than hdp_encoded_bytes()); *written (may be NULL) receives its size. */
hdp_status hdp_encode(const hdp_model *m, void *buf, size_t capacity, size_t *written);
/* Replaces m's learned state with the snapshot's; m keeps its own ask options
 * and configuration. A snapshot of another layout loads where it fits (its
 * categories, stored views, words and tokens per view within m's), one taught
 * under other learning settings loads too (hdp_model_taught() says which).
 * Refused: another V (HDP_ERR_SNAP_VOCAB), K (HDP_ERR_SNAP_TOPICS),
 * dictionary id (HDP_ERR_SNAP_DICTIONARY), method or real type
 * (HDP_ERR_SNAP_CONFIG), what does not fit (HDP_ERR_SNAP_FIT). On any error
 * m is unchanged. */
hdp_status hdp_decode(hdp_model *m, const void *buf, size_t bytes);
/* The configuration a snapshot was taken with (its header and checksum
 * verified), to size and init a model that decodes it; cfg->ask is
 * hdp_config_default()'s (a snapshot does not record ask options). HDP_ERR_SNAP_CONFIG
 * when it was written by a build of another real type. */
hdp_status hdp_snapshot_config(const void *buf, size_t bytes, hdp_config *cfg);

/* ---- Fleet: a category as a portable unit, and a person's operations ----
 * (issue 31; docs/core.md "Fleet"). Local-HDP keeps each category's model
 * independent of the others, so one category travels alone: exported as a
 * versioned, checksummed blob (its topics, stored views, counts and
 * provenance), imported into another model of the same V, K and dictionary.
 * The shared-topic baselines (shared LDA, shared HDP) return
 * HDP_ERR_NOT_PORTABLE for export, import and undo. Every call here changes
 * nothing when it fails, and none allocates. */

#define HDP_ORIGIN_MAX 48u /* bytes of an origin id (a robot's name), including the NUL */
#define HDP_MERGED_MAX 8u  /* ids of imported blobs a category remembers */

/* The model's identity and clock, set by the caller (the library has no
 * clock and no name of its own). None is learned state: a snapshot records
 * the dictionary id, not the origin or the clock. */
/* Origin id of what this model is taught from now on: 1..HDP_ORIGIN_MAX-1
 * bytes, or "" (the default: unknown); HDP_ERR_LABEL_TOO_LONG when longer. */
hdp_status hdp_set_origin(hdp_model *m, const char *origin);
/* The time provenance records for the following teaches, corrects and
 * imports: milliseconds since the Unix epoch of the caller's clock (0, the
 * default: unknown). */
hdp_status hdp_set_clock(hdp_model *m, uint64_t unix_ms);
/* The dictionary the model's views are words of (hdp_dict_checksum(); 0, the
 * default: unknown). Recorded in snapshots and blobs: a snapshot or blob of
 * another non-zero id is refused (HDP_ERR_SNAP_DICTIONARY); one of id 0 is
 * accepted. A model that has categories and a non-zero id keeps it
 * (HDP_ERR_SNAP_DICTIONARY for another). */
hdp_status hdp_set_dictionary(hdp_model *m, uint64_t dictionary_id);
uint64_t hdp_dictionary(const hdp_model *m); /* 0 for NULL */

/* Where a category's knowledge came from. */
typedef struct hdp_provenance {
    char origin[HDP_ORIGIN_MAX]; /* the origin id of the model that first taught it ("" unknown) */
    uint64_t created_ms;         /* hdp_set_clock time of that first teach (0 unknown) */
    uint64_t changed_ms;         /* of its last teach, correct, import or undo */
    uint32_t views_imported;     /* of views_taught: those replayed from imported blobs */
    uint32_t imports;            /* imported blobs that changed it */
    uint32_t n_merged;           /* entries of merged[] */
    uint64_t merged[HDP_MERGED_MAX]; /* ids (hdp_import_report.blob_id) of the last n_merged
                                        blobs imported into it, oldest first */
} hdp_provenance;

/* The provenance of category `index` (HDP_ERR_CATEGORY_INDEX past the
 * last). With hdp_num_categories() and hdp_category(), the list of what a
 * robot knows: labels, views, corrections, provenance. */
hdp_status hdp_category_provenance(const hdp_model *m, uint32_t index, hdp_provenance *out);

/* An upper bound of any blob's size for this configuration (0 when cfg is
 * invalid): a category with a full ring of views of max_view_words words. */
size_t hdp_category_export_bytes_max(const hdp_config *cfg);
/* One category as a blob into buf (HDP_ERR_BUFFER_SMALL when cap is less
 * than its size; *len, may be NULL, receives the size; with buf NULL and cap
 * 0 only *len is set). HDP_ERR_UNKNOWN_LABEL for a label the model lacks.
 * The blob records the exporting model's origin and clock, its dictionary id
 * and configuration. Its bytes are a function of the category and those. */
hdp_status hdp_category_export(const hdp_model *m, const char *label, uint8_t *buf, size_t cap, size_t *len);

/* What an import did (hdp_import_report.action). */
typedef enum hdp_import_action {
    HDP_IMPORT_ADDED = 0, /* a new label: the category as exported */
    HDP_IMPORT_MERGED,    /* a label both have: the category taught anew, from its initial
                             topics, with its own stored views and the blob's that it does
                             not store, interleaved oldest first (the merge rule, chosen by
                             measurement: docs/core.md "Fleet"); |c| = its own + added */
    HDP_IMPORT_UNCHANGED, /* nothing new: the blob's id is in the category's merged[], or
                             it stores every view of the blob; the model is unchanged */
    HDP_IMPORT_ACTION_COUNT
} hdp_import_action;

/* What hdp_category_import did, or (hdp_category_blob_info) what a blob holds. */
typedef struct hdp_import_report {
    hdp_import_action action;
    uint32_t index;             /* the category's index in the model */
    char label[HDP_LABEL_MAX];  /* the blob's label */
    uint64_t blob_id;           /* 64-bit FNV-1a of the blob's bytes: its provenance id */
    uint32_t views_added;       /* stored views taught (merged) or added (a new label) */
    uint32_t views_taught;      /* the blob's category: |c| ... */
    uint32_t corrections;       /* ... its corrections ... */
    uint32_t views_stored;      /* ... and its stored views */
    hdp_provenance provenance;  /* the blob's category's provenance as exported */
    char exporter[HDP_ORIGIN_MAX]; /* origin id of the model that exported it */
    uint64_t exported_ms;       /* its clock then */
    uint32_t taught_differs;    /* bits (1u << i, hdp_setting_names[i]) of the learning
                                   settings the blob was taught with that differ from
                                   the importing model's */
} hdp_import_report;

/* Imports a blob (its checksum and content verified in full first; report
 * may be NULL): a new label is added (HDP_ERR_TABLE_FULL when no slot is
 * free), a known one merged, a blob already merged changes nothing. Refused,
 * the model unchanged: a corrupt blob (HDP_ERR_SNAP_TRUNCATED, _MAGIC,
 * _VERSION, _CHECKSUM, _CORRUPT), another V (HDP_ERR_SNAP_VOCAB), K
 * (HDP_ERR_SNAP_TOPICS), dictionary (HDP_ERR_SNAP_DICTIONARY), method or real
 * type (HDP_ERR_SNAP_CONFIG), more stored views, words or tokens per view than
 * this model holds (HDP_ERR_SNAP_FIT), a non-finite merge (HDP_ERR_NUMERIC).
 * Other learning settings are accepted (report->taught_differs). A merge
 * ends the undo record of that category. */
hdp_status hdp_category_import(hdp_model *m, const uint8_t *buf, size_t len, hdp_import_report *report);
/* The report of a blob without importing it (checksum and header verified;
 * action HDP_IMPORT_ADDED, index 0, taught_differs 0): its label, id,
 * counts and provenance, for a caller that routes or journals blobs. */
hdp_status hdp_category_blob_info(const uint8_t *buf, size_t len, hdp_import_report *report);

/* Removes the category; the categories after it move down one index.
 * HDP_ERR_UNKNOWN_LABEL when there is none. */
hdp_status hdp_category_forget(hdp_model *m, const char *label);
/* Reverts the model's last teach or correct when it was of this label: the
 * category as it was before it (a category that teach created is removed).
 * One undo record per model, kept in the arena (not in snapshots): the
 * state of the category the last teach or correct changed, before it.
 * HDP_ERR_UNKNOWN_LABEL for an unknown label, HDP_ERR_NO_UNDO when the
 * record is of another label or spent (an undo, a merge into it, a forget,
 * a decode), HDP_ERR_NOT_PORTABLE for the shared-topic methods. */
hdp_status hdp_category_undo(hdp_model *m, const char *label);
/* Renames a category (its index, model and provenance stay). HDP_ERR_UNKNOWN_LABEL
 * for from, HDP_ERR_LABEL_* for a bad to, HDP_ERR_LABEL_TAKEN when the model
 * has to already (from == to included). */
hdp_status hdp_category_rename(hdp_model *m, const char *from, const char *to);

/* What a snapshot the model decoded was taught with. A snapshot of another
 * layout loads wherever it fits (fewer categories, stored views, words or
 * tokens per view than the model holds) and one taught under other learning
 * settings loads too; V, K, dictionary, method and real type must match.
 * The learning settings, one bit each in `differs` (1u << i names
 * hdp_setting_names[i], the hdp_config field of that name): */
extern const char *const hdp_setting_names[]; /* NULL-terminated: "max_categories",
                                                 "max_view_topics", "max_view_words",
                                                 "max_stored_views", "alpha0", ... */
/* *taught: the configuration the model's knowledge was taught with (the
 * last decoded snapshot's, ask options the model's; the model's own after
 * init); *differs (may be NULL): the bits of its fields that differ from
 * hdp_model_config(m)'s. */
hdp_status hdp_model_taught(const hdp_model *m, hdp_config *taught, uint32_t *differs);

#ifdef __cplusplus
}
#endif
#endif /* HDP_HDP_H */
