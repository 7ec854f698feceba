/* The perception benchmark (issue 14, item 3): seeded table-top scenes of the
 * sim's objects, placed as the demo places them (a 3 x 5 grid, 1 cm jitter,
 * any yaw), one cube in each scene standing against a taller object.
 *  1. The sim camera, 640 x 480, in the work cell's box as the sim renders
 *     it: each scene cast by Embree (the sim's default, 2 threads and 1), and
 *     by the reference it replaced (mj_ray + the meshes' BVH); wall and CPU
 *     time, and how many pixels agree. Then every pixel (as for a picture):
 *     its time, and whether the box's returns are the same, bit for bit.
 *  2. Segmentation in this process: time, and each placed object found once.
 *  3. The product's part, in its real processes: a published depth frame to
 *     labelled objects. hdp_scene (started here, a new one per frame, so that
 *     every object is new) gets each scene's cloud on ROBOT_SCENE_CLOUD and
 *     asks the recognizer (started by bench/perception/run) for each object;
 *     the time is from just before the cloud's publication to the object
 *     list's published_us. One instance of each category is taught first,
 *     three views, through hdp_scene as the demo does.
 * Writes the figures as JSON to OUT (keys in docs/robot.md).
 * CPU time of the product's part: the scene process's and the recognizer's
 * threads over that interval (/proc/PID/task/TID/schedstat).
 *   perception_bench SCENE_BIN INVENTORY RECOGNIZER_PID OUT [SCENES] */
#define _GNU_SOURCE
#include <lcm/lcm.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "sim.h"
#include "robot/auth_lcm.h"
#include "robot/robot_lcm.h"
#include "robot/scene.h"
#include "robot/workcell.h"
#include "hdpmsg_robot_object_list_t.h"
#include "hdpmsg_robot_scene_cloud_t.h"
#include "hdpmsg_robot_teach_t.h"

#define PI 3.14159265358979323846
#define MAX_SCENES 64
#define MAX_SAMPLES (MAX_SCENES * SIM_MAX_OBJECTS)
#define TAUGHT_X 0.55
#define TAUGHT_Y 0.0

static const double home[6] = ROBOT_WC_HOME_Q;
static sim_object inv[SIM_MAX_OBJECTS];
static sim_world W;
static sim_camera cam, ref;
static float seg[640 * 480 * 3], full_xyz[640 * 480 * 3];
static unsigned rng = 12345;

static double urand(void)
{
    rng = rng * 1664525u + 1013904223u;
    return (rng >> 8) / 16777216.0;
}

static double clock_s(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int64_t wall_us(void) { return (int64_t)(clock_s(CLOCK_REALTIME) * 1e6); }

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The q-quantile (nearest rank) of v[n]; sorts v. */
static double quantile(double *v, int n, double q)
{
    if (n <= 0)
        return -1;
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    int k = (int)ceil(q * n) - 1;
    return v[k < 0 ? 0 : k >= n ? n - 1 : k];
}

/* ---- scenes ---- */

typedef struct placed {
    int obj;
    double x, y, yaw;
} placed;

typedef struct scene {
    placed p[SIM_MAX_OBJECTS];
    int n, tall, cube; /* indices into p of the touching pair, -1 when none */
} scene;

static void settle(void)
{
    for (int k = 0; k < 300; k++)
        sim_world_step(&W, home, (double[6]){0}, 0.08);
}

static void show(const scene *s)
{
    for (int i = 0; i < W.nobj; i++)
        sim_world_park(&W, i);
    for (int i = 0; i < s->n; i++)
        sim_world_place(&W, s->p[i].obj, s->p[i].x, s->p[i].y, s->p[i].yaw);
    settle();
}

static int is_cube(int i) { return !strcmp(W.obj[i].label, "cube"); }

static int skipped(int i, const int *skip, int nskip)
{
    for (int k = 0; k < nskip; k++)
        if (skip[k] == i)
            return 1;
    return 0;
}

/* A free cell of the demo's grid (and, with pair, the cell after it in y). */
static placed on_free_cell(int obj, int *used, int pair)
{
    int c;
    do
        c = (int)(urand() * 15);
    while (used[c] || (pair && (c % 5 == 4 || used[c + 1])));
    used[c] = 1;
    if (pair)
        used[c + 1] = 1;
    return (placed){obj, 0.42 + 0.13 * (c / 5) + 0.02 * (urand() - 0.5), -0.24 + 0.12 * (c % 5) + 0.02 * (urand() - 0.5),
                    2 * PI * urand()};
}

/* The untaught objects (all but skip[]) on free cells of the demo's grid; one
 * cube, square to the axes, stands 1 mm from the tallest other object, on its
 * +y side. */
static void make_scene(scene *s, const int *skip, int nskip)
{
    int used[15] = {0}, cube = -1, tall = -1;
    s->n = 0;
    s->tall = s->cube = -1;
    for (int i = 0; i < W.nobj; i++) {
        if (skipped(i, skip, nskip))
            continue;
        if (is_cube(i) && cube < 0)
            cube = i;
        else if (!is_cube(i) && (tall < 0 || W.obj[i].size[2] > W.obj[tall].size[2]))
            tall = i;
    }
    if (cube >= 0 && tall >= 0) {
        s->tall = s->n;
        s->p[s->n++] = on_free_cell(tall, used, 1);
        placed t = s->p[s->tall];
        s->cube = s->n;
        s->p[s->n++] = (placed){cube, t.x, t.y + 0.5 * (W.obj[tall].size[1] + W.obj[cube].size[1]) + 0.001, 0};
    }
    for (int i = 0; i < W.nobj; i++)
        if (!skipped(i, skip, nskip) && i != cube && i != tall)
            s->p[s->n++] = on_free_cell(i, used, 0);
}

/* ---- 1. the camera ---- */

/* The renders in the work cell's box (as the sim sends them), and of every pixel (as for a picture). */
typedef struct render_stats {
    double wall2[MAX_SCENES], cpu2[MAX_SCENES], wall1[MAX_SCENES], cpu1[MAX_SCENES];
    double wall_ref[MAX_SCENES], cpu_ref[MAX_SCENES], wall_full[MAX_SCENES], cpu_full[MAX_SCENES];
    double pixels_differing, returns_differing; /* summed over the scenes */
    double roi_returns_differing;               /* the box's returns against every pixel's, kept to the box */
} render_stats;

static void time_render(sim_camera *c, int threads, int frame, double *wall, double *cpu)
{
    c->threads = threads;
    double w0 = clock_s(CLOCK_MONOTONIC), c0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
    sim_camera_render(c, W.m, W.d, (uint64_t)frame);
    *wall = 1e3 * (clock_s(CLOCK_MONOTONIC) - w0);
    *cpu = 1e3 * (clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0);
}

/* Pixels whose hits differ by more than 0.1 mm (or one has none; the geom may
 * differ where two faces coincide), and pixels whose returns differ. */
static void compare(const sim_camera *a, const sim_camera *b, double *px_differ, double *ret_differ)
{
    size_t n = (size_t)a->cam.width_px * a->cam.height_px;
    for (size_t i = 0; i < n; i++) {
        *px_differ += (a->hit_geom[i] >= 0) != (b->hit_geom[i] >= 0) || fabsf(a->hit_dist[i] - b->hit_dist[i]) >= 1e-4f;
        *ret_differ += a->depth[i] != b->depth[i];
    }
}

/* The returns of c that are not those of full[n], bit for bit, in order. */
static double returns_differing(const sim_camera *c, const float *full, size_t n)
{
    size_t common = c->n < n ? c->n : n;
    double differ = (double)(c->n > n ? c->n - n : n - c->n);
    for (size_t i = 0; i < common; i++)
        differ += memcmp(c->xyz + 3 * i, full + 3 * i, 3 * sizeof *full) != 0;
    return differ;
}

/* ---- 2. segmentation ---- */

/* Placed objects found once (one segment within 3 cm, nearest to it), and
 * segments near no object. */
static void score_segments(const scene *s, const robot_scene_object *o, int k, int *found, int *extra,
                           int *pair_found)
{
    int owner[32];
    for (int j = 0; j < k; j++) {
        owner[j] = -1;
        double best = 0.03;
        for (int i = 0; i < s->n; i++) {
            double d = hypot(o[j].center[0] - s->p[i].x, o[j].center[1] - s->p[i].y);
            if (d < best) {
                best = d;
                owner[j] = i;
            }
        }
        *extra += owner[j] < 0;
    }
    for (int i = 0; i < s->n; i++) {
        int segs = 0;
        for (int j = 0; j < k; j++)
            segs += owner[j] == i;
        *found += segs == 1;
        *pair_found += segs == 1 && (i == s->tall || i == s->cube);
        if (segs != 1) {
            fprintf(stderr, "  %s at %.3f %.3f: %d segments;", W.obj[s->p[i].obj].name, s->p[i].x, s->p[i].y, segs);
            for (int j = 0; j < k; j++)
                fprintf(stderr, " (%.3f %.3f h %.3f n %zu)", o[j].center[0], o[j].center[1], 2 * o[j].half[2], o[j].n);
            fprintf(stderr, "\n");
        }
    }
}

/* ---- 3. the product's part over LCM ---- */

typedef struct bench_lcm {
    lcm_t *lcm, *cloud;
    robot_auth sim, user;             /* the cell's sim (clouds) and user (teaches): $HDP_CELL */
    char scene_key[512];
    hdpmsg_robot_object_list_t *list; /* the newest */
    int32_t frame;                    /* of the next cloud */
} bench_lcm;

static bench_lcm L;
static float *rows[640 * 480]; /* row pointers into a camera's returns for the message */

static void on_list(const robot_auth_msg *msg, const hdpmsg_robot_object_list_t *l, void *u)
{
    (void)msg;
    (void)u;
    if (L.list)
        hdpmsg_robot_object_list_t_destroy(L.list);
    L.list = hdpmsg_robot_object_list_t_copy(l);
}

ROBOT_AUTH_DECODED(on_list_msg, hdpmsg_robot_object_list_t, on_list)

/* Plays the cell's sim and user with their keys from the cell directory dir. */
static int open_keys(const char *dir)
{
    char key[512];
    robot_auth_why why;
    snprintf(L.scene_key, sizeof L.scene_key, "%s/scene.key", dir);
    snprintf(key, sizeof key, "%s/sim.key", dir);
    if (robot_auth_start(&L.sim, key, NULL, &why) != ROBOT_AUTH_E_OK)
        return fprintf(stderr, "perception_bench: %s\n", why.text), -1;
    snprintf(key, sizeof key, "%s/user.key", dir);
    if (robot_auth_start(&L.user, key, NULL, &why) != ROBOT_AUTH_E_OK)
        return fprintf(stderr, "perception_bench: %s\n", why.text), -1;
    return 0;
}

/* Publishes the last render as the next frame; returns its number and the wall time just before. */
static int32_t publish_cloud(const sim_camera *c, int64_t *t_us)
{
    hdpmsg_robot_scene_cloud_t m;
    memset(&m, 0, sizeof m);
    m.frame = ++L.frame;
    m.width_px = (int32_t)c->cam.width_px;
    m.height_px = (int32_t)c->cam.height_px;
    memcpy(m.camera_pos, c->t, sizeof m.camera_pos);
    memcpy(m.camera_rot, c->R, sizeof m.camera_rot);
    m.n = (int32_t)c->n; /* the returns in the work cell's box, as the sim sends them */
    for (int32_t i = 0; i < m.n; i++)
        rows[i] = c->xyz + 3 * i;
    m.xyz = rows;
    *t_us = wall_us();
    m.utime = m.capture_us = m.published_us = *t_us;
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &L.sim, L.cloud, "ROBOT_SCENE_CLOUD", hdpmsg_robot_scene_cloud_t, &m);
    (void)rc; /* a lost frame: wait_list times out */
    return m.frame;
}

/* Handles LCM until a list of frame f (with taught >= taught_min) arrives, or timeout. */
static int wait_list(int32_t f, int32_t taught_min, double timeout_s)
{
    double end = clock_s(CLOCK_MONOTONIC) + timeout_s;
    while (clock_s(CLOCK_MONOTONIC) < end) {
        lcm_handle_timeout(L.lcm, 20);
        if (L.list && L.list->frame >= f && L.list->taught >= taught_min)
            return 0;
    }
    return -1;
}

static pid_t start_scene(const char *bin)
{
    pid_t pid = fork();
    if (pid == 0) {
        if (!freopen("/dev/null", "w", stdout))
            _exit(127);
        /* one frame, one view: no side camera here to answer a second look */
        execl(bin, bin, "--look-margin", "0", "--teach-side", "0", "--key", L.scene_key, (char *)NULL);
        _exit(127);
    }
    return pid;
}

static void stop_scene(pid_t pid)
{
    if (pid > 0) {
        kill(pid, SIGTERM);
        waitpid(pid, NULL, 0);
    }
}

/* A new scene process, ready: it answered a frame of the empty table. */
static pid_t fresh_scene(const char *bin, pid_t old)
{
    stop_scene(old);
    if (L.list)
        hdpmsg_robot_object_list_t_destroy(L.list);
    L.list = NULL;
    pid_t pid = start_scene(bin);
    scene empty = {.n = 0, .tall = -1, .cube = -1};
    show(&empty);
    sim_camera_render(&cam, W.m, W.d, 1);
    for (int tries = 0; tries < 50; tries++) {
        int64_t t;
        if (wait_list(publish_cloud(&cam, &t), 0, 0.2) == 0)
            return pid;
    }
    stop_scene(pid);
    return -1;
}

/* CPU time of every thread of process pid (the first field of each
 * /proc/PID/task/TID/schedstat), nanoseconds; -1 when unreadable. */
static double proc_cpu_ns(pid_t pid)
{
    char path[64];
    snprintf(path, sizeof path, "/proc/%d/task", (int)pid);
    DIR *d = opendir(path);
    if (!d)
        return -1;
    double sum = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        char f[sizeof path + sizeof e->d_name + 16];
        unsigned long long ns;
        snprintf(f, sizeof f, "%s/%s/schedstat", path, e->d_name);
        FILE *in = e->d_name[0] != '.' ? fopen(f, "r") : NULL;
        if (in && fscanf(in, "%llu", &ns) == 1)
            sum += (double)ns;
        if (in)
            fclose(in);
    }
    closedir(d);
    return sum;
}

static const hdpmsg_robot_object_t *object_near(double x, double y)
{
    const hdpmsg_robot_object_t *best = NULL;
    double bd = 0.03;
    for (int i = 0; L.list && i < L.list->n; i++) {
        double d = hypot(L.list->objects[i].center[0] - x, L.list->objects[i].center[1] - y);
        if (d < bd) {
            bd = d;
            best = &L.list->objects[i];
        }
    }
    return best;
}

/* Teaches three views of object i through the scene process. */
static int teach(int i, int32_t *seq)
{
    for (int v = 0; v < 3; v++) {
        for (int k = 0; k < W.nobj; k++)
            sim_world_park(&W, k);
        sim_world_place(&W, i, TAUGHT_X, TAUGHT_Y, v * 2 * PI / 3);
        settle();
        sim_camera_render(&cam, W.m, W.d, (uint64_t)L.frame + 1);
        int64_t t;
        int32_t f = publish_cloud(&cam, &t);
        if (wait_list(f, 0, 10) != 0)
            return -1;
        const hdpmsg_robot_object_t *o = object_near(TAUGHT_X, TAUGHT_Y);
        if (!o)
            return -1;
        int32_t want = L.list->taught + 1;
        hdpmsg_robot_teach_t m = {++*seq, o->id, L.list->frame, W.obj[i].label, 0};
        int rc;
        ROBOT_AUTH_PUBLISH(rc, &L.user, L.lcm, "ROBOT_TEACH", hdpmsg_robot_teach_t, &m);
        (void)rc; /* an unsent teach: wait_list times out */
        if (wait_list(f, want, 10) != 0)
            return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: %s SCENE_BIN INVENTORY RECOGNIZER_PID OUT [SCENES [SEED]]\n", argv[0]);
        return 2;
    }
    pid_t rec_pid = (pid_t)atoi(argv[3]);
    int nscenes = argc > 5 ? atoi(argv[5]) : 20, ninv = 0;
    if (argc > 6)
        rng = (unsigned)strtoul(argv[6], NULL, 10); /* the scenes' seed */
    if (nscenes < 1 || nscenes > MAX_SCENES) {
        fprintf(stderr, "perception_bench: SCENES must be 1..%d\n", MAX_SCENES);
        return 2;
    }
    char err[512] = "";
    if (sim_read_inventory(argv[2], inv, SIM_MAX_OBJECTS, &ninv, err, sizeof err) != 0 ||
        sim_world_load(&W, inv, ninv, home, err, sizeof err) != 0 || sim_camera_init(&cam, 640, 480) != 0 ||
        sim_camera_bind(&cam, W.m) != 0 || sim_camera_init(&ref, 640, 480) != 0 || sim_camera_bind(&ref, W.m) != 0 ||
        sim_camera_set_workcell_roi(&cam) != 0 || sim_camera_set_workcell_roi(&ref) != 0) {
        fprintf(stderr, "perception_bench: %s\n", err[0] ? err : "camera");
        return 1;
    }
    ref.cast = SIM_CAST_REFERENCE;
    cam.reuse_hits = 0; /* each timed render casts its box anew, as after a frame where everything moved */
    L.lcm = lcm_create(ROBOT_LCM_URL);
    L.cloud = lcm_create(ROBOT_CLOUD_URL);
    if (!L.lcm || !L.cloud) {
        fprintf(stderr, "perception_bench: cannot open LCM\n");
        return 1;
    }
    const char *cell = getenv("HDP_CELL");
    if (!cell || open_keys(cell) != 0 ||
        !robot_auth_subscribe(&L.user, L.lcm, "ROBOT_OBJECTS", 0, on_list_msg, NULL)) {
        fprintf(stderr, "perception_bench: needs HDP_CELL, a cell made by hdp-keys init\n");
        return 1;
    }

    /* the taught instances: the first object of each category */
    int taught[SIM_MAX_OBJECTS], ntaught = 0;
    for (int i = 0; i < W.nobj; i++) {
        int seen = 0;
        for (int k = 0; k < ntaught; k++)
            seen |= !strcmp(W.obj[taught[k]].label, W.obj[i].label);
        if (!seen)
            taught[ntaught++] = i;
    }
    pid_t scene_pid = fresh_scene(argv[1], -1);
    int32_t seq = 0;
    for (int k = 0; k < ntaught; k++)
        if (scene_pid < 0 || teach(taught[k], &seq) != 0) {
            fprintf(stderr, "perception_bench: teaching %s failed\n", W.obj[taught[k]].name);
            stop_scene(scene_pid);
            return 1;
        }

    static render_stats rs;
    static double seg_ms[MAX_SCENES], lat_frame[MAX_SCENES], lat_obj[MAX_SAMPLES], cpu_frame[MAX_SCENES];
    int found = 0, extra = 0, placed_n = 0, pair_found = 0, nlat_obj = 0, nlat_frame = 0, asked = 0, right = 0;
    int unanswered = 0;
    for (int s = 0; s < nscenes; s++) {
        scene_pid = fresh_scene(argv[1], scene_pid); /* every object new to it */
        if (scene_pid < 0) {
            fprintf(stderr, "perception_bench: hdp_scene did not start\n");
            return 1;
        }
        scene sc;
        make_scene(&sc, taught, ntaught);
        show(&sc);
        int frame = 100 + s;
        time_render(&ref, 1, frame, &rs.wall_ref[s], &rs.cpu_ref[s]);
        cam.render_all = 1; /* every pixel, as for a picture */
        time_render(&cam, 2, frame, &rs.wall_full[s], &rs.cpu_full[s]);
        size_t n_full = cam.n;
        memcpy(full_xyz, cam.xyz, 3 * n_full * sizeof *full_xyz);
        cam.render_all = 0;
        time_render(&cam, 1, frame, &rs.wall1[s], &rs.cpu1[s]);
        time_render(&cam, 2, frame, &rs.wall2[s], &rs.cpu2[s]);
        compare(&cam, &ref, &rs.pixels_differing, &rs.returns_differing);
        rs.roi_returns_differing += returns_differing(&cam, full_xyz, n_full);

        robot_scene_params sp;
        robot_scene_params_default(&sp);
        robot_scene_object o[32];
        int k = 0;
        double c0 = clock_s(CLOCK_THREAD_CPUTIME_ID);
        robot_status st = robot_scene_segment(&sp, cam.xyz, cam.n, seg, o, 32, &k, NULL);
        seg_ms[s] = 1e3 * (clock_s(CLOCK_THREAD_CPUTIME_ID) - c0);
        if (st == ROBOT_OK)
            score_segments(&sc, o, k, &found, &extra, &pair_found);
        placed_n += sc.n;

        int64_t t_pub; /* the last render, published */
        double cpu_s0 = proc_cpu_ns(scene_pid), cpu_r0 = proc_cpu_ns(rec_pid);
        int32_t f = publish_cloud(&cam, &t_pub);
        if (wait_list(f, 0, 20) != 0 || L.list->frame != f) {
            unanswered++;
            continue;
        }
        double ms = (double)(L.list->published_us - t_pub) / 1e3;
        double cpu_s = (proc_cpu_ns(scene_pid) - cpu_s0) / 1e6, cpu_r = (proc_cpu_ns(rec_pid) - cpu_r0) / 1e6;
        cpu_frame[nlat_frame] = cpu_s + cpu_r;
        lat_frame[nlat_frame++] = ms;
        for (int i = 0; i < sc.n; i++) {
            const hdpmsg_robot_object_t *ob = object_near(sc.p[i].x, sc.p[i].y);
            if (!ob || ob->source != HDPMSG_ROBOT_OBJECT_T_SOURCE_RECOGNIZER)
                continue;
            lat_obj[nlat_obj++] = ms;
            asked++;
            right += !strcmp(ob->label, W.obj[sc.p[i].obj].label);
        }
        fprintf(stderr, "scene %d: %d objects, %d segments, render %.1f ms (reference %.1f), frame to labels %.1f ms "
                "(CPU: scene %.1f ms, recognizer %.1f ms)\n", s + 1, sc.n, k, rs.wall2[s], rs.wall_ref[s], ms, cpu_s, cpu_r);
    }
    stop_scene(scene_pid);

    FILE *out = fopen(argv[4], "w");
    if (!out)
        return 1;
    fprintf(out, "{\n");
    fprintf(out, " \"perception_p99_ms\": %.1f,\n", quantile(lat_obj, nlat_obj, 0.99));
    fprintf(out, " \"perception_median_ms\": %.1f,\n", quantile(lat_obj, nlat_obj, 0.5));
    fprintf(out, " \"perception_max_ms\": %.1f,\n", quantile(lat_frame, nlat_frame, 1.0));
    fprintf(out, " \"perception_samples\": %d,\n", nlat_obj);
    fprintf(out, " \"perception_cpu_median_ms\": %.1f,\n", quantile(cpu_frame, nlat_frame, 0.5));
    fprintf(out, " \"perception_cpu_max_ms\": %.1f,\n", quantile(cpu_frame, nlat_frame, 1.0));
    fprintf(out, " \"perception_frames\": %d,\n", nlat_frame);
    fprintf(out, " \"perception_frames_unanswered\": %d,\n", unanswered);
    fprintf(out, " \"perception_asks_right_rate\": %.6g,\n", asked ? (double)right / asked : 0);
    fprintf(out, " \"segment_cpu_median_ms\": %.1f,\n", quantile(seg_ms, nscenes, 0.5));
    fprintf(out, " \"segment_found_rate\": %.6g,\n", placed_n ? (double)found / placed_n : 0);
    fprintf(out, " \"segment_extra_segments\": %d,\n", extra);
    fprintf(out, " \"segment_touching_found_rate\": %.6g,\n", (double)pair_found / (2.0 * nscenes));
    fprintf(out, " \"render_p99_ms\": %.1f,\n", quantile(rs.wall2, nscenes, 0.99));
    fprintf(out, " \"render_median_ms\": %.1f,\n", quantile(rs.wall2, nscenes, 0.5));
    fprintf(out, " \"render_cpu_median_ms\": %.1f,\n", quantile(rs.cpu2, nscenes, 0.5));
    fprintf(out, " \"render_1thread_median_ms\": %.1f,\n", quantile(rs.wall1, nscenes, 0.5));
    fprintf(out, " \"render_1thread_cpu_median_ms\": %.1f,\n", quantile(rs.cpu1, nscenes, 0.5));
    fprintf(out, " \"render_full_p99_ms\": %.1f,\n", quantile(rs.wall_full, nscenes, 0.99));
    fprintf(out, " \"render_full_median_ms\": %.1f,\n", quantile(rs.wall_full, nscenes, 0.5));
    fprintf(out, " \"render_full_cpu_median_ms\": %.1f,\n", quantile(rs.cpu_full, nscenes, 0.5));
    fprintf(out, " \"render_roi_returns_differing\": %.0f,\n", rs.roi_returns_differing);
    fprintf(out, " \"render_reference_p99_ms\": %.1f,\n", quantile(rs.wall_ref, nscenes, 0.99));
    fprintf(out, " \"render_reference_median_ms\": %.1f,\n", quantile(rs.wall_ref, nscenes, 0.5));
    fprintf(out, " \"render_reference_cpu_median_ms\": %.1f,\n", quantile(rs.cpu_ref, nscenes, 0.5));
    fprintf(out, " \"render_pixels\": %.0f,\n", 640.0 * 480.0 * nscenes);
    fprintf(out, " \"render_pixels_differing\": %.0f,\n", rs.pixels_differing);
    fprintf(out, " \"render_returns_differing\": %.0f,\n", rs.returns_differing);
    fprintf(out, " \"scenes\": %d\n}\n", nscenes);
    fclose(out);
    sim_camera_free(&cam);
    sim_camera_free(&ref);
    sim_world_free(&W);
    lcm_destroy(L.lcm);
    lcm_destroy(L.cloud);
    return 0;
}
