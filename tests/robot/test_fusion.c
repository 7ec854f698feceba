/* A second look (issue 14 item 5): the views of one tracked object from the
 * two fixed cameras are associated by position in the world frame, and the
 * fused answer is the argmax of the summed log-likelihoods over the views. */
#include "fusion.h"
#include "sim.h"
#include "check.h"

#include <math.h>
#include <string.h>

#include "robot/scene.h"
#include "robot/workcell.h"

/* The scene process's association tolerances (runtime/scene/scene_proc.c). */
#define RADIUS_M 0.04
#define HEIGHT_TOL_M 0.02
#define MAXO 16

static sim_object inv[SIM_MAX_OBJECTS];
static int ninv;
static sim_world W;
static sim_camera front, side;
static float seg[640 * 480 * 3];
static const double home[6] = ROBOT_WC_HOME_Q;
static uint64_t frame;

static int see(sim_camera *c, robot_scene_object *o)
{
    sim_camera_render(c, W.m, W.d, ++frame);
    robot_scene_params sp;
    robot_scene_params_default(&sp);
    memcpy(sp.viewpoint, c->t, sizeof sp.viewpoint);
    int n = 0;
    return robot_scene_segment(&sp, c->xyz, c->n, seg, o, MAXO, &n, NULL) == ROBOT_OK ? n : -1;
}

static int nearest(const robot_scene_object *o, int n, double x, double y, double *dist)
{
    int best = -1;
    for (int k = 0; k < n; k++)
        if (best < 0 || hypot(o[k].center[0] - x, o[k].center[1] - y) < *dist) {
            best = k;
            *dist = hypot(o[k].center[0] - x, o[k].center[1] - y);
        }
    return best;
}

static void park_all(void)
{
    for (int i = 0; i < W.nobj; i++)
        sim_world_park(&W, i);
    mj_forward(W.m, W.d);
}

/* Object a at (x, y) with object b beside it at (bx, by): the front camera's
 * segment of a (its track) associates with the side camera's segment of a,
 * never with b's. */
static int check_pair(int a, double x, double y, int b, double bx, double by, char *why, size_t len)
{
    park_all();
    sim_world_place(&W, a, x, y, 0.4 * a);
    sim_world_place(&W, b, bx, by, 0.9 * b);
    mj_forward(W.m, W.d);
    robot_scene_object f[MAXO], s[MAXO];
    int nf = see(&front, f), ns = see(&side, s);
    double df = 0, ds = 0, db = 0;
    int track = nearest(f, nf, x, y, &df);
    if (track < 0 || df > 0.02)
        return snprintf(why, len, "%s at %.2f %.2f: no front segment (%d, %.3f m)", W.obj[a].name, x, y, nf, df), 0;
    int k = scene_fusion_associate(&f[track], s, ns, RADIUS_M, HEIGHT_TOL_M);
    if (k < 0) {
        int m = snprintf(why, len, "%s at %.2f %.2f h %.3f: no side segment associated (%d seen:", W.obj[a].name, x,
                         y, 2 * f[track].half[2], ns);
        for (int i = 0; i < ns && m < (int)len; i++)
            m += snprintf(why + m, len - (size_t)m, " %.3f %.3f h %.3f", s[i].center[0], s[i].center[1],
                          2 * s[i].half[2]);
        if (m < (int)len)
            snprintf(why + m, len - (size_t)m, ")");
        return 0;
    }
    ds = hypot(s[k].center[0] - x, s[k].center[1] - y);
    db = hypot(s[k].center[0] - bx, s[k].center[1] - by);
    if (ds > 0.02 || db < ds)
        return snprintf(why, len, "%s at %.2f %.2f: side segment %.3f m from it, %.3f m from %s", W.obj[a].name, x,
                        y, ds, db, W.obj[b].name), 0;
    return 1;
}

static void two_views_of_one_object_are_associated_to_its_track(void)
{
    char why[200];
    int cells = 0;
    for (int cx = 0; cx < 3; cx++)
        for (int cy = 0; cy < 5; cy++) { /* the demo's grid (tools/demo/demo.c spot) */
            double x = 0.42 + 0.13 * cx, y = -0.24 + 0.12 * cy;
            int a = cells % W.nobj, b = (cells + 4) % W.nobj;
            double bx = cx < 2 ? x + 0.13 : x - 0.13; /* the neighbour in the next cell */
            CHECK_MSG(check_pair(a, x, y, b, bx, y, why, sizeof why), "%s", why);
            cells++;
        }
}

/* Touching: a cube 1 mm from a taller bottle. Each one's track finds its own
 * segment in the side view (their heights tell them apart). */
static void touching_objects_are_associated_to_their_own_tracks(void)
{
    int cube = sim_world_find(&W, "rubiks_cube"), bottle = sim_world_find(&W, "beer_bottle");
    CHECK(cube >= 0 && bottle >= 0);
    double gap = (W.obj[cube].size[0] + W.obj[bottle].size[0]) / 2 + 0.001;
    char why[200];
    CHECK_MSG(check_pair(cube, 0.55, 0.0, bottle, 0.55, gap, why, sizeof why), "%s", why);
    CHECK_MSG(check_pair(bottle, 0.55, gap, cube, 0.55, 0.0, why, sizeof why), "%s", why);
}

/* A track whose object is gone (or hidden from the side) associates with nothing. */
static void a_track_with_nothing_in_the_other_view_associates_with_nothing(void)
{
    park_all();
    int i = sim_world_find(&W, "plastic_cup");
    sim_world_place(&W, i, 0.55, 0.12, 0);
    mj_forward(W.m, W.d);
    robot_scene_object s[MAXO];
    int ns = see(&side, s);
    CHECK_MSG(ns == 1, "%d side segments", ns);
    robot_scene_object track = s[0];
    track.center[1] -= 0.10; /* where nothing stands */
    CHECK(scene_fusion_associate(&track, s, ns, RADIUS_M, HEIGHT_TOL_M) == -1);
    track = s[0];
    track.half[2] += 0.02; /* there, but 4 cm taller: another object */
    CHECK(scene_fusion_associate(&track, s, ns, RADIUS_M, HEIGHT_TOL_M) == -1);
    track.half[2] -= 0.02;
    CHECK(scene_fusion_associate(&track, s, ns, RADIUS_M, HEIGHT_TOL_M) == 0);
}

/* The tracker: the same object seen again 1 cm over continues its track; a
 * taller object put in its place (a cube, then a bottle) is another object
 * and gets a track of its own, so it is asked anew. (Objects within 2 cm of
 * each other's height are not told apart: docs/robot.md, Limits.) */
static void an_object_swapped_for_a_taller_one_is_not_its_track(void)
{
    int cube = sim_world_find(&W, "rubiks_cube"), bottle = sim_world_find(&W, "beer_bottle");
    CHECK(cube >= 0 && bottle >= 0);
    CHECK(W.obj[bottle].size[2] - W.obj[cube].size[2] > 2 * SCENE_TRACK_HEIGHT_TOL_M);
    robot_scene_object a[MAXO], b[MAXO];
    park_all();
    sim_world_place(&W, cube, 0.55, 0.12, 0);
    mj_forward(W.m, W.d);
    CHECK(see(&front, a) == 1);
    sim_world_place(&W, cube, 0.56, 0.12, 0.5);
    mj_forward(W.m, W.d);
    CHECK(see(&front, b) == 1);
    CHECK(scene_same_object(&a[0], &b[0], SCENE_TRACK_RADIUS_M, SCENE_TRACK_HEIGHT_TOL_M, NULL));
    park_all();
    sim_world_place(&W, bottle, 0.55, 0.12, 0);
    mj_forward(W.m, W.d);
    CHECK(see(&front, b) == 1);
    double d = 1;
    CHECK(!scene_same_object(&a[0], &b[0], SCENE_TRACK_RADIUS_M, SCENE_TRACK_HEIGHT_TOL_M, &d));
    CHECK_MSG(d < SCENE_TRACK_RADIUS_M, "the swap stands %.3f m away: the height must be what tells them apart", d);
}

typedef char label_t[SCENE_FUSION_LABEL_MAX];

/* Two views whose answers differ: the first says cup by 2 nats, the second
 * bottle by 3 (ranked in another order). Fused: bottle, by 1 nat, the argmax
 * of the sums; a third view for cube does not overturn it. */
static void the_fused_answer_is_the_argmax_of_the_summed_scores(void)
{
    scene_fusion f;
    scene_fusion_reset(&f);
    const label_t a[3] = {"cup", "bottle", "cube"}, b[3] = {"bottle", "cube", "cup"};
    const double sa[3] = {-410.0, -412.0, -430.0}, sb[3] = {-388.0, -391.0, -391.0};
    double m;
    CHECK(scene_fusion_add(&f, a, sa, 3) == 0);
    int k = scene_fusion_best(&f, &m);
    CHECK_MSG(k >= 0 && !strcmp(f.label[k], "cup") && fabs(m - 2.0) < 1e-9, "view 1: %s by %g",
              k >= 0 ? f.label[k] : "-", m);
    CHECK(scene_fusion_ambiguous(&f, 5.0) && !scene_fusion_ambiguous(&f, 2.0));
    CHECK(scene_fusion_add(&f, b, sb, 3) == 0);
    k = scene_fusion_best(&f, &m);
    /* sums: cup -801, bottle -800, cube -821 */
    CHECK_MSG(k >= 0 && !strcmp(f.label[k], "bottle") && fabs(m - 1.0) < 1e-9 && f.views == 2,
              "fused: %s by %g over %d views", k >= 0 ? f.label[k] : "-", m, f.views);
    CHECK(!scene_fusion_ambiguous(&f, 5.0)); /* two views: no third look */
    const label_t c[3] = {"cube", "bottle", "cup"};
    const double sc[3] = {-300.0, -300.5, -301.0};
    CHECK(scene_fusion_add(&f, c, sc, 3) == 0);
    k = scene_fusion_best(&f, &m);
    CHECK_MSG(k >= 0 && !strcmp(f.label[k], "bottle") && fabs(m - 1.5) < 1e-9, "3 views: %s by %g",
              k >= 0 ? f.label[k] : "-", m);
}

/* Two views fused: cup first in one, bottle in the other; bottle leads the
 * summed scores by 1 nat. */
static int bottle_by_one_nat(scene_fusion *f)
{
    scene_fusion_reset(f);
    const label_t a[3] = {"cup", "bottle", "cube"}, b[3] = {"bottle", "cube", "cup"};
    const double sa[3] = {-410.0, -412.0, -430.0}, sb[3] = {-388.0, -391.0, -391.0};
    return scene_fusion_add(f, a, sa, 3) == 0 && scene_fusion_add(f, b, sb, 3) == 0 ? 0 : -1;
}

/* What the robot says: the fused answer (bottle by 1 nat over two views) is
 * named at a commit margin of 1 nat and under, unsure above it; with every
 * view answered "unknown" the track is novel whatever the margin; with one of
 * two it is not. */
static void the_robot_names_only_an_answer_leading_by_the_commit_margin(void)
{
    scene_fusion f;
    CHECK(bottle_by_one_nat(&f) == 0);
    int best = -2;
    double m = 0;
    CHECK(scene_fusion_say(&f, 0, 0.0, &best, &m) == SCENE_SAY_NAME && best >= 0 && !strcmp(f.label[best], "bottle"));
    CHECK(scene_fusion_say(&f, 0, 1.0, &best, &m) == SCENE_SAY_NAME && fabs(m - 1.0) < 1e-9);
    CHECK(scene_fusion_say(&f, 0, 1.01, &best, &m) == SCENE_SAY_UNSURE && !strcmp(f.label[best], "bottle"));
    CHECK(scene_fusion_say(&f, 2, 0.0, &best, &m) == SCENE_SAY_NOVEL);
    CHECK(scene_fusion_say(&f, 1, 0.0, &best, &m) == SCENE_SAY_NAME);
    scene_fusion_reset(&f);
    CHECK(scene_fusion_say(&f, 0, 0.0, &best, &m) == SCENE_SAY_UNSURE && best == -1); /* nothing heard yet */
}

/* The confidence rule: bottle (the fused answer) is named only when a view
 * that ranked it first was at least commit_confidence sure of it; a view sure
 * of cup does not count for bottle; with no confidence heard the margin rule
 * decides; novel stays novel. */
static void the_robot_names_only_an_answer_a_view_was_sure_of(void)
{
    scene_fusion f;
    CHECK(bottle_by_one_nat(&f) == 0);
    int best = -2;
    double m = 0;
    CHECK(scene_fusion_say_sure(&f, 0, 5.0, 0.9, &best, &m) == SCENE_SAY_UNSURE); /* margin rule: 1 < 5 */
    CHECK(scene_fusion_say_sure(&f, 0, 0.5, 0.9, &best, &m) == SCENE_SAY_NAME);
    scene_fusion_note(&f, "cup", 0.99);
    scene_fusion_note(&f, "bottle", 0.7);
    scene_fusion_note(&f, "bottle", NAN);
    scene_fusion_note(&f, "vase", 0.99); /* not in f */
    CHECK(scene_fusion_say_sure(&f, 0, 0.0, 0.9, &best, &m) == SCENE_SAY_UNSURE && !strcmp(f.label[best], "bottle"));
    CHECK(scene_fusion_say_sure(&f, 0, 0.0, 0.7, &best, &m) == SCENE_SAY_NAME);
    CHECK(scene_fusion_say_sure(&f, 0, 5.0, 0.0, &best, &m) == SCENE_SAY_UNSURE); /* 0: the margin rule */
    scene_fusion_note(&f, "bottle", 0.95);
    CHECK(scene_fusion_say_sure(&f, 0, 5.0, 0.9, &best, &m) == SCENE_SAY_NAME); /* the margin no longer decides */
    CHECK(scene_fusion_say_sure(&f, 2, 0.0, 0.9, &best, &m) == SCENE_SAY_NOVEL);
}

static void a_label_missing_from_a_view_and_bad_views_are_refused(void)
{
    scene_fusion f;
    scene_fusion_reset(&f);
    const label_t a[2] = {"vase", "cup"}, b[2] = {"cup", "jar"};
    const double sa[2] = {-10.0, -50.0}, sb[2] = {-20.0, -21.0};
    CHECK(scene_fusion_add(&f, a, sa, 2) == 0 && scene_fusion_add(&f, b, sb, 2) == 0);
    double m;
    int k = scene_fusion_best(&f, &m);
    CHECK_MSG(k >= 0 && !strcmp(f.label[k], "cup") && isinf(m), "%s by %g", k >= 0 ? f.label[k] : "-", m);
    scene_fusion before = f;
    const label_t dup[2] = {"cup", "cup"}, empty[1] = {""};
    const double nan_score[1] = {NAN};
    CHECK(scene_fusion_add(&f, dup, sb, 2) == -1);
    CHECK(scene_fusion_add(&f, empty, sb, 1) == -1);
    CHECK(scene_fusion_add(&f, a, nan_score, 1) == -1);
    CHECK(scene_fusion_add(&f, a, sa, 0) == -1);
    CHECK(memcmp(&before, &f, sizeof f) == 0);
    scene_fusion_reset(&f);
    CHECK(scene_fusion_best(&f, &m) == -1 && !scene_fusion_ambiguous(&f, 1e9));
}

int main(int argc, char **argv)
{
    const char *inventory = argc > 1 ? argv[1] : "build/sim/meshes/inventory.tsv";
    const double eye2[3] = {ROBOT_WC_CAM2_X, ROBOT_WC_CAM2_Y, ROBOT_WC_CAM2_Z};
    const double look[3] = {ROBOT_WC_CAM2_LOOK_X, ROBOT_WC_CAM2_LOOK_Y, ROBOT_WC_CAM2_LOOK_Z};
    char err[512] = "";
    if (sim_read_inventory(inventory, inv, SIM_MAX_OBJECTS, &ninv, err, sizeof err) != 0 ||
        sim_world_load(&W, inv, ninv, home, err, sizeof err) != 0 || sim_camera_init(&front, 640, 480) != 0 ||
        sim_camera_bind(&front, W.m) != 0 || sim_camera_init_at(&side, 640, 480, eye2, look) != 0 ||
        sim_camera_bind(&side, W.m) != 0) {
        printf("FAIL fusion_setup: %s\n", err);
        return 1;
    }
    RUN(the_fused_answer_is_the_argmax_of_the_summed_scores);
    RUN(a_label_missing_from_a_view_and_bad_views_are_refused);
    RUN(the_robot_names_only_an_answer_leading_by_the_commit_margin);
    RUN(the_robot_names_only_an_answer_a_view_was_sure_of);
    RUN(two_views_of_one_object_are_associated_to_its_track);
    RUN(touching_objects_are_associated_to_their_own_tracks);
    RUN(a_track_with_nothing_in_the_other_view_associates_with_nothing);
    RUN(an_object_swapped_for_a_taller_one_is_not_its_track);
    sim_camera_free(&front);
    sim_camera_free(&side);
    sim_world_free(&W);
    CHECK_EXIT();
}
