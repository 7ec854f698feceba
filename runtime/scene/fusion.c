/* A second look: association of another camera's segments with a track, and
 * fusion of the views' answers by summed log-likelihoods (fusion.h). */
#include "fusion.h"

#include <math.h>
#include <string.h>

void scene_fusion_reset(scene_fusion *f) { memset(f, 0, sizeof *f); }

static int find(const scene_fusion *f, const char *label)
{
    for (int i = 0; i < f->n; i++)
        if (!strcmp(f->label[i], label))
            return i;
    return -1;
}

static int view_ok(const scene_fusion *f, const char (*labels)[SCENE_FUSION_LABEL_MAX], const double *scores, int n)
{
    if (n < 1 || n > SCENE_FUSION_LABELS)
        return 0;
    int fresh = 0;
    for (int i = 0; i < n; i++) {
        if (!labels[i][0] || memchr(labels[i], 0, SCENE_FUSION_LABEL_MAX) == NULL || !isfinite(scores[i]))
            return 0;
        for (int k = 0; k < i; k++)
            if (!strcmp(labels[k], labels[i]))
                return 0;
        fresh += find(f, labels[i]) < 0;
    }
    return f->n + fresh <= SCENE_FUSION_LABELS;
}

int scene_fusion_add(scene_fusion *f, const char (*labels)[SCENE_FUSION_LABEL_MAX], const double *scores, int n)
{
    if (!view_ok(f, labels, scores, n))
        return -1;
    for (int i = 0; i < n; i++) {
        int k = find(f, labels[i]);
        if (k < 0) {
            k = f->n++;
            memcpy(f->label[k], labels[i], SCENE_FUSION_LABEL_MAX);
            f->sum_nats[k] = 0;
            f->ranked_by[k] = 0;
            f->confidence[k] = NAN;
        }
        f->sum_nats[k] += scores[i];
        f->ranked_by[k]++;
    }
    f->views++;
    return 0;
}

int scene_fusion_best(const scene_fusion *f, double *margin_nats)
{
    int best = -1, second = -1;
    for (int i = 0; i < f->n; i++) {
        if (f->ranked_by[i] != f->views)
            continue;
        if (best < 0 || f->sum_nats[i] > f->sum_nats[best]) {
            second = best;
            best = i;
        } else if (second < 0 || f->sum_nats[i] > f->sum_nats[second]) {
            second = i;
        }
    }
    if (margin_nats)
        *margin_nats = best < 0 || second < 0 ? HUGE_VAL : f->sum_nats[best] - f->sum_nats[second];
    return best;
}

scene_say scene_fusion_say(const scene_fusion *f, int unknown_views, double commit_margin_nats, int *best,
                           double *margin_nats)
{
    *best = scene_fusion_best(f, margin_nats);
    if (f->views > 0 && unknown_views == f->views)
        return SCENE_SAY_NOVEL;
    return *best >= 0 && *margin_nats >= commit_margin_nats ? SCENE_SAY_NAME : SCENE_SAY_UNSURE;
}

void scene_fusion_note(scene_fusion *f, const char *label, double confidence)
{
    const int k = find(f, label);
    if (k >= 0 && isfinite(confidence) && !(f->confidence[k] >= confidence))
        f->confidence[k] = confidence;
}

scene_say scene_fusion_say_sure(const scene_fusion *f, int unknown_views, double commit_margin_nats,
                                double commit_confidence, int *best, double *margin_nats)
{
    const scene_say say = scene_fusion_say(f, unknown_views, commit_margin_nats, best, margin_nats);
    if (say == SCENE_SAY_NOVEL || commit_confidence <= 0 || *best < 0 || !isfinite(f->confidence[*best]))
        return say;
    return f->confidence[*best] >= commit_confidence ? SCENE_SAY_NAME : SCENE_SAY_UNSURE;
}

int scene_fusion_ambiguous(const scene_fusion *f, double threshold_nats)
{
    double margin;
    return f->views == 1 && scene_fusion_best(f, &margin) >= 0 && margin < threshold_nats;
}

int scene_same_object(const robot_scene_object *a, const robot_scene_object *b, double radius_m, double height_tol_m,
                      double *dist_m)
{
    const double d = hypot(a->center[0] - b->center[0], a->center[1] - b->center[1]);
    if (dist_m)
        *dist_m = d;
    return d < radius_m && fabs(2 * (a->half[2] - b->half[2])) <= height_tol_m;
}

int scene_fusion_associate(const robot_scene_object *box, const robot_scene_object *objs, int n, double radius_m,
                           double height_tol_m)
{
    int best = -1;
    double best_m = radius_m, d;
    for (int k = 0; k < n; k++)
        if (scene_same_object(box, &objs[k], radius_m, height_tol_m, &d) && d < best_m) {
            best = k;
            best_m = d;
        }
    return best;
}
