/* Private to the core: the model's layout in the arena and the math kernels.
 * Names: hdp_ public API, hdpi_ internal functions (the math utilities too: every symbol libhdp.a exports is hdp_ or hdpi_). */
#ifndef HDP_INTERNAL_H
#define HDP_INTERNAL_H

#include "hdp/hdp.h"

#include <math.h>
#include <stdbool.h>

/* 2: no shared-HDP proportions (derived, see baselines.c); 3: the teach
 * schedule in the config block, the category BoW; 4: no ask options in the
 * config block; 5: the dictionary id, each category's provenance. Versions 1
 * (but its shared HDP) to 4 still read. */
#define HDP_SNAPSHOT_VERSION 5u
/* A category blob's format (hdp_category_export), its own numbering. */
#define HDP_BLOB_VERSION 1u

/* ---- math (hmath.c) ---- */
/* The rounding allowance of the pruned ask's bounds, per unit of what they
 * bound: 1024 ulps of 1 in hdp_real (2.3e-13 in double, 1.2e-4 in float). */
#define HDPI_BOUND_SLACK (1024.0 * (sizeof(hdp_real) == sizeof(float) ? 0x1.0p-23 : 0x1.0p-52))
/* exp(x), with the 0 that exp gives below -746 returned without libm's
 * underflow path (the E-steps' exp of log-probabilities far below the top). */
static inline double hdpi_exp(double x)
{
    return x < -746.0 ? 0.0 : exp(x);
}
double hdpi_digamma(double x);              /* x > 0 */
double hdpi_lgamma(double x);               /* x > 0 */
double hdpi_logsumexp(const hdp_real *x, uint32_t n);
/* x <- x - logsumexp(x) in place (log of a normalised distribution) and p <-
 * the distribution exp(x) itself, from the exponentials the normaliser sums
 * (one exp a term, not two); returns the log normaliser. */
hdp_real hdpi_log_normalize(hdp_real *x, uint32_t n, hdp_real *p);
/* Stick expectations of Beta(p_i, q_i), i < n-1, into elog[n]:
 * E[log sigma_i] = E[log W_i] + sum_{l<i} E[log(1-W_l)], W_{n-1} = 1. */
void hdpi_expect_log_sticks(const hdp_real *p, const hdp_real *q, uint32_t n, hdp_real *elog);

/* ---- random numbers (rng.c): splitmix64, deterministic per seed ---- */
uint64_t hdpi_rng_next(uint64_t *state);
double hdpi_rng_exponential(uint64_t *state); /* Gamma(1, 1) */

/* ---- one category (model.c owns the state, snapshot.c encodes it) ---- */
typedef struct hdpi_category {
    char label[HDP_LABEL_MAX];
    uint32_t views_taught;  /* |c| */
    uint32_t corrections;
    uint32_t updates;       /* t_c: M-steps applied */
    uint32_t ring_count;    /* stored views, <= max_stored_views */
    uint32_t ring_next;     /* ring slot the next stored view goes to */
    /* learned state */
    hdp_real *lambda;       /* [K][V] row-major: lambda_kw - eta (gensim's convention) */
    hdp_real *lambda_sum;   /* [K]: sum_w of the stored row */
    hdp_real *stick_ss;     /* [K]: running average of |c| sum_t varphi_tk;
                               u_k = 1 + ss_k, v_k = gamma + sum_{l>k} ss_l */
    uint32_t *ring_n;       /* [S]: words of each stored view */
    uint32_t *ring_ids;     /* [S][W] */
    hdp_real *ring_counts;  /* [S][W] */
    hdp_real *ring_top;     /* Local-HDP: [V] the largest normalised count of each word
                             * over the stored views (derived; the pruned ask's bound) */
    /* derived from the learned state by hdpi_refresh(), never encoded */
    hdp_real *lda_alpha;    /* [K]: alpha0 E[sigma_k] */
    uint32_t *active;       /* [K]: topics ask() evaluates, in order */
    uint32_t n_active;
    hdp_real *lda_beta_t;   /* [V][n_active]: beta of active topic a for word w at w*n_active + a */
    double *lda_log_top;    /* [V]: log(max_a beta_aw + floor), the pruned ask's bound */
    uint32_t topics_used;
    /* Local-HDP: [S] the stored views' leave-one-out scores, oldest first
     * (hdp_score_stored_view), kept for the open-set reading of every ask;
     * valid while self_fresh, which hdpi_refresh() clears */
    hdp_real *self_scores;
    bool self_fresh;
    /* the baselines (baselines.c); NULL where the method has no use for them */
    uint64_t rng;           /* LDA: the category's (or shared model's) Gibbs stream */
    uint16_t *z;            /* LDA: [S][max_view_tokens] topic of each token of each stored view */
    uint32_t *nkw;          /* LDA: [K][V] token counts (derived from z and the ring) */
    uint32_t *nk;           /* LDA: [K] (derived) */
    hdp_real *word_total;   /* category BoW: [V + 1] counts of each word over every view
                             * taught, then their sum */
    hdp_real *theta;        /* shared HDP: [S][K] topic proportions of each stored view, a
                             * cache recomputed at ask after the shared topics changed */
    hdp_provenance prov;    /* where it came from (fleet.c) */
} hdpi_category;

/* Per-view scratch, reused by every call (the "data" of the MuJoCo split). */
typedef struct hdp_scratch {
    hdp_real *elogbeta;   /* [N][K]: E[log beta_{k, w_n}] for the view's words */
    hdp_real *elog_top;   /* [K]: E[log sigma_k(u, v)] */
    hdp_real *elog_view;  /* [T]: E[log pi_t(a, b)] */
    hdp_real *varphi;     /* [T][K] */
    hdp_real *varphi_t;   /* [K][T]: varphi transposed, for the word map's dot products */
    hdp_real *log_varphi; /* [T][K] */
    hdp_real *zeta;       /* [N][T] */
    hdp_real *zeta_w;     /* [T][N]: zeta_nt count_n, transposed for varphi's sums */
    hdp_real *log_zeta;   /* [N][T] */
    hdp_real *data;       /* [N][T]: sum_k varphi_tk E[log beta_{k, w_n}] */
    hdp_real *a, *b;      /* [T] */
    hdp_real *ss_lambda;  /* [K][N] */
    hdp_real *ss_sticks;  /* [K] */
    hdp_real *gamma, *last_gamma, *exp_theta, *elog_theta; /* [K] */
    hdp_real *phinorm;    /* [N] */
    hdp_real *scores;     /* [C] */
    uint32_t *order;      /* [C] */
    double *bounds;       /* [C]: the pruned ask's upper bounds of the scores */
    uint32_t *top;        /* [C]: the pruned ask's best categories so far, best first */
    uint32_t evaluated;   /* categories the last ask scored exactly (tests read it) */
    uint32_t *perm;       /* [K] */
    hdp_real *row;        /* [max(K, V)] */
    uint32_t *seen;       /* [V]: duplicate-word check, epoch-stamped */
    size_t *label_at;     /* [C]: snapshot offsets of labels, for the duplicate check */
    uint32_t seen_epoch;
    uint32_t live;        /* topics in the current E-step: k < live */
    /* baselines */
    hdp_real *view_theta; /* [K]: the asked view's topic proportions */
    hdp_real *hist;       /* [V]: the asked view's normalised histogram */
    uint16_t *zq;         /* [max_view_tokens]: topics of the asked view's tokens */
    uint32_t *words;      /* [max_view_tokens]: word of each token */
    uint32_t *import_ids; /* [max_view_words]: a blob's stored view being merged */
    hdp_real *import_counts; /* [max_view_words] */
    uint32_t *ndk;        /* [K] */
    hdp_real *prob;       /* [K] */
    /* Local-HDP's teach: the plan of one pass and the state it may restore */
    uint32_t *plan;       /* [S + 1] ring slots */
    hdp_real *keep_lambda; /* [K][V] */
    hdp_real *keep_sums;  /* [2K]: lambda_sum, then stick_ss */
    uint32_t keep_updates;
    double view_tokens;   /* the asked view's total count (HDP_SCORE_LDA_NEAREST) */
    const hdpi_category *chi2_of; /* NULL, or the category whose nearest distance to the */
    double chi2;                  /* asked view refine() has just computed (Local-HDP) */
} hdp_scratch;

struct hdp_model {
    hdp_config cfg;
    uint32_t n_categories;
    uint32_t views_seen;   /* shared methods: views taught to the shared model (its |c|) */
    bool thetas_fresh;     /* shared HDP: every stored view's theta is under the current topics */
    hdpi_category *cat;    /* [C] */
    hdpi_category *shared; /* shared methods: the one topic model of all categories */
    /* fleet (fleet.c): per-category methods only, else NULL. spare[undo_slot]
     * holds the category the last teach or correct changed, as it was before
     * (undo_label's; undo_new: that teach created it); the other spare backs
     * up a category while a teach or a merge runs. */
    hdpi_category *spare;  /* [2] */
    uint32_t undo_slot;
    bool undo_valid, undo_new;
    char undo_label[HDP_LABEL_MAX];
    char origin[HDP_ORIGIN_MAX];
    uint64_t clock_ms;
    uint64_t dictionary;
    hdp_config taught;     /* what the learned state was taught with (hdp_model_taught) */
    hdp_scratch s;
};

/* ---- methods (methods.c): what each hdp_method does, in one table ---- */
typedef struct hdpi_method_ops {
    void (*init)(hdp_model *m); /* NULL or the model-wide state (a shared model) at init */
    /* A fresh slot for a category whose random stream is key (hdpi_label_key) */
    void (*slot_init)(const hdp_model *m, hdpi_category *c, uint64_t key);
    /* Teach one view into category c, the ring store and replays included;
     * scale is c's |c| after it. All or nothing. */
    hdp_status (*teach)(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale);
    void (*prepare)(hdp_model *m, const hdp_bow *view); /* NULL or the per-ask work of every category */
    hdp_real (*score)(hdp_model *m, const hdpi_category *c, const hdp_bow *view);
    /* NULL or an upper bound of score() (after prepare), cheaper than it: the
     * pruned ask scores categories in bound order until no bound can win. */
    double (*bound)(hdp_model *m, const hdpi_category *c, const hdp_bow *view);
    /* NULL or a tighter upper bound of score() than bound() and dearer, asked
     * only of categories bound() did not exclude; what it computes may serve
     * the score() of the same category that follows it. */
    double (*refine)(hdp_model *m, const hdpi_category *c, const hdp_bow *view);
    void (*rebuild)(hdp_model *m); /* NULL or the derived state, after a decode or hdp_set_ask */
    bool tokens;                   /* views are Gibbs tokens: max_view_tokens applies */
} hdpi_method_ops;

extern const hdpi_method_ops hdpi_local_hdp_ops, hdpi_local_lda_ops, hdpi_shared_lda_ops, hdpi_shared_hdp_ops,
    hdpi_bow_ops, hdpi_bow_category_ops;
const hdpi_method_ops *hdpi_ops(const hdp_model *m);

/* ---- stored views (ring.c) ---- */
/* Stores the view in the ring slot ring_next, evicting the oldest. */
void hdpi_ring_store(const hdp_model *m, hdpi_category *c, const hdp_bow *view);
hdp_bow hdpi_ring_view(const hdp_model *m, const hdpi_category *c, uint32_t slot);
/* The ring slot of stored view j, j = 0 the oldest (hdp_category_view's order). */
uint32_t hdpi_ring_slot(const hdp_model *m, const hdpi_category *c, uint32_t j);
/* The asked view's normalised histogram into scratch (hist), read where
 * seen[] holds the view's stamp (after hdpi_check_view). */
void hdpi_hist_prepare(hdp_model *m, const hdp_bow *view);
double hdpi_chi2(double p, double q); /* (p - q)^2 / (p + q), 0 at 0 */
/* The chi-squared distance of the prepared histogram to one stored view. */
double hdpi_chi2_to(const hdp_model *m, const hdp_bow *stored);
/* ... to category c's nearest stored view (+inf when none) ... */
double hdpi_nearest_chi2(const hdp_model *m, const hdpi_category *c);
/* ... and to its nearest but ring slot skip (none when no other is left). */
double hdpi_nearest_chi2_but(const hdp_model *m, const hdpi_category *c, uint32_t skip, double none);
/* ring_top of c from its stored views (ring_store keeps it, a decode calls it). */
void hdpi_ring_top(const hdp_model *m, hdpi_category *c);
/* A lower bound of hdpi_nearest_chi2(c) in O(view->n), from ring_top; the
 * view's histogram prepared. */
double hdpi_nearest_lower(const hdp_model *m, const hdpi_category *c, const hdp_bow *view);

/* ---- baselines (baselines.c) ---- */
/* Tokens of a view for the Gibbs methods: max(1, round(count)) per word. */
uint32_t hdpi_view_tokens(const hdp_bow *view);
uint32_t hdpi_count_tokens(hdp_real count);

/* ---- arena (arena.c) ---- */
/* Places every region of the model for cfg at base (or only measures when
 * base is NULL) and returns the bytes used. */
size_t hdpi_layout(const hdp_config *cfg, unsigned char *base, hdp_model *m);

/* ---- view E-step (estep.c) ---- */
typedef struct hdpi_estep_out {
    hdp_real bound;        /* the view's lower bound (ELBO) after the last iteration */
    hdp_real gensim_bound; /* the same as gensim computes it (see estep.c) */
    uint32_t iterations;
} hdpi_estep_out;

/* E[sigma_k] of the category's sticks into weight[K]. */
void hdpi_stick_weights(const hdp_model *m, const hdpi_category *c, hdp_real *weight);
/* The E-step's topics (scratch.live), E[log beta] of the view's words and
 * E[log sigma] of the category into scratch. */
void hdpi_category_expectations(hdp_model *m, const hdpi_category *c, const hdp_bow *view);
/* Coordinate ascent on (varphi, zeta, a, b) for the view, from scratch's
 * expectations; bound_trace (NULL or [estep_max_iter]) receives the bound per
 * iteration. Fills ss_lambda and ss_sticks. */
hdpi_estep_out hdpi_view_estep(hdp_model *m, const hdp_bow *view, hdp_real *bound_trace);

/* ---- ask scores (lda.c) ---- */
/* Converted LDA of the category: lda_alpha, active, lda_beta_t, topics_used. */
void hdpi_refresh(const hdp_model *m, hdpi_category *c);
/* Bound of the LDA E-step of the view against category c. */
hdp_real hdpi_lda_score(hdp_model *m, const hdpi_category *c, const hdp_bow *view, uint32_t *iterations);
/* An upper bound of hdpi_lda_score(c, view) from lda_log_top, O(view->n). */
double hdpi_lda_upper(const hdpi_category *c, const hdp_bow *view);

/* ---- online HDP (online_hdp.c), of Local-HDP and the shared HDP ---- */
/* Random initial topics (lambda) of an HDP slot for a corpus of corpus_views
 * views, drawn from the random stream key. */
void hdpi_topics_init(const hdp_model *m, hdpi_category *c, uint64_t key, double corpus_views);
/* The learning rate of c's next M-step, (tau0 + t + 1)^-kappa, t as rate_step says. */
double hdpi_rho(const hdp_model *m, const hdpi_category *c);
/* E-step and M-step of one view with the scale |c|; nothing changes on error. */
hdp_status hdpi_update(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale);

/* ---- Local-HDP (local_hdp.c) ---- */
/* The views one pass of a teach into c updates with, in order (Algorithm 1
 * repeats "use an object view to update the parameters"): ring slots, the
 * view being taught as HDPI_NEW_VIEW; plan has room for S + 1. Returns their
 * number. Computed before the new view is stored. */
#define HDPI_NEW_VIEW UINT32_MAX
uint32_t hdpi_pass_plan(const hdp_model *m, const hdpi_category *c, uint32_t *plan);
/* HDP_SCORE_LDA_NEAREST from its parts: the LDA score per token of the
 * prepared view minus the nearest weight times the chi-squared distance. */
double hdpi_nearest_score(const hdp_model *m, double lda_score, double chi2);
/* The score of a view stored in c at ring slot skip, its nearest-view term
 * over c's other stored views (2 when none is left). */
hdp_real hdpi_local_hdp_score_but(hdp_model *m, const hdpi_category *c, const hdp_bow *view, uint32_t skip);

/* ---- model (model.c) ---- */
/* Slot index made a fresh category of label (its random stream from the label). */
void hdpi_category_init(const hdp_model *m, uint32_t index, const char *label);
/* The random stream of label's category: the model's seed and the label, not
 * the slot, so that the same views taught in the same order give the same
 * category on any robot, whichever slot it holds (docs/fleet.md). */
uint64_t hdpi_label_key(const hdp_model *m, const char *label);
hdp_status hdpi_check_view(hdp_model *m, const hdp_bow *view);
hdp_status hdpi_check_label(const char *label);
/* A fresh stamp for the scratch seen[] array (duplicate checks, the asked
 * view's histogram). */
uint32_t hdpi_next_epoch(hdp_model *m);

/* Ask: the per-view work shared by all categories (after hdpi_check_view),
 * then the view's score against one category. */
void hdpi_ask_prepare(hdp_model *m, const hdp_bow *view);
hdp_real hdpi_ask_score(hdp_model *m, const hdpi_category *c, const hdp_bow *view);
/* Ranks the categories by m->s.scores into ans (best first, stable): its
 * first min(capacity, C) entries. */
void hdpi_rank(hdp_model *m, hdp_answer *ans);

/* Copies category slot src's whole state (learned and derived) into dst. */
void hdpi_slot_copy(const hdp_config *cfg, hdpi_category *dst, const hdpi_category *src);

/* ---- fleet (fleet.c) ---- */
bool hdpi_portable(const hdp_config *cfg); /* a per-category method: blobs and undo */
/* Index of a known label, UINT32_MAX for none. */
uint32_t hdpi_find_label(const hdp_model *m, const char *label);
/* Removes category index, moving the later ones down (their slots with them). */
void hdpi_remove_category(hdp_model *m, uint32_t index);
/* Adds id to the category's merged[] (the oldest dropped when full). */
void hdpi_note_merged(hdpi_category *c, uint64_t id);
uint32_t hdpi_settings_differ(const hdp_config *a, const hdp_config *b);

/* ---- snapshot (snapshot.c) ---- */
uint32_t hdpi_crc32(const void *data, size_t bytes);

#endif
