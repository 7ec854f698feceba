/* The depth camera: Embree (or the reference, mj_ray and the meshes' BVH) per
 * pixel for the true hit, the shared sensor model (libhdp/sensor/depth_sensor.h)
 * for noise, quantisation and drop-outs, and PNG pictures of the scene and of
 * the depth image. A primitive's hit has no surface normal, so its pixel's
 * normal comes from its neighbours' hit points. The rays are fixed: computed
 * once. */
#include "sim.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <stb/stb_image_write.h>

#include "robot/workcell.h"

static void normalise(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n > 0)
        for (int i = 0; i < 3; i++)
            v[i] /= n;
}

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* Camera-to-world rotation looking from eye at target. */
static void look_at(double R[9], double t[3], const double eye[3], const double target[3])
{
    double z[3] = {target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]};
    double up[3] = {0, 0, 1}, x[3], y[3];
    normalise(z);
    cross(z, up, x);
    normalise(x);
    cross(z, x, y);
    for (int i = 0; i < 3; i++) {
        R[3 * i] = x[i];
        R[3 * i + 1] = y[i];
        R[3 * i + 2] = z[i];
    }
    memcpy(t, eye, 3 * sizeof *t);
}

int sim_camera_init(sim_camera *c, uint32_t width_px, uint32_t height_px)
{
    const double eye[3] = {ROBOT_WC_CAM_X, ROBOT_WC_CAM_Y, ROBOT_WC_CAM_Z};
    const double target[3] = {ROBOT_WC_CAM_LOOK_X, ROBOT_WC_CAM_LOOK_Y, ROBOT_WC_CAM_LOOK_Z};
    return sim_camera_init_at(c, width_px, height_px, eye, target);
}

int sim_camera_init_at(sim_camera *c, uint32_t width_px, uint32_t height_px, const double eye[3],
                       const double target[3])
{
    memset(c, 0, sizeof *c);
    c->threads = 2;
    c->reuse_hits = 1;
    hdp_depth_camera_default(&c->cam);
    c->cam.width_px = width_px;
    c->cam.height_px = height_px;
    if (hdp_depth_camera_check(&c->cam) != HDP_DEPTH_OK)
        return -1;
    look_at(c->R, c->t, eye, target);
    size_t n = (size_t)width_px * height_px;
    c->cam_dir = malloc(3 * n * sizeof *c->cam_dir);
    c->dir = malloc(3 * n * sizeof *c->dir);
    c->hit_dist = malloc(n * sizeof *c->hit_dist);
    c->hit_geom = malloc(n * sizeof *c->hit_geom);
    c->hit_normal = malloc(3 * n * sizeof *c->hit_normal);
    c->xyz = malloc(3 * n * sizeof *c->xyz);
    c->depth = malloc(n * sizeof *c->depth);
    c->chunk_n = malloc((height_px / SIM_CAMERA_CHUNK_ROWS + 1) * sizeof *c->chunk_n);
    c->chunk_cast = malloc((height_px / SIM_CAMERA_CHUNK_ROWS + 1) * sizeof *c->chunk_cast);
    if (!c->cam_dir || !c->dir || !c->hit_dist || !c->hit_geom || !c->hit_normal || !c->xyz || !c->depth ||
        !c->chunk_n || !c->chunk_cast) {
        sim_camera_free(c);
        return -1;
    }
    for (uint32_t v = 0; v < height_px; v++)
        for (uint32_t u = 0; u < width_px; u++) {
            double *cd = c->cam_dir + 3 * ((size_t)v * width_px + u), *dir = c->dir + 3 * ((size_t)v * width_px + u);
            hdp_depth_ray(&c->cam, u, v, cd);
            for (int i = 0; i < 3; i++)
                dir[i] = c->R[3 * i] * cd[0] + c->R[3 * i + 1] * cd[1] + c->R[3 * i + 2] * cd[2];
        }
    return 0;
}

int sim_camera_bind(sim_camera *c, const mjModel *m)
{
    sim_mesh_rays_free(c->rays);
    free(c->moving);
    free(c->rect);
    free(c->rect_before);
    c->rays = sim_mesh_rays_create(m);
    size_t ng = (size_t)m->ngeom + 1;
    c->moving = malloc(ng * sizeof *c->moving);
    c->rect = malloc(ng * sizeof *c->rect);
    c->rect_before = malloc(ng * sizeof *c->rect_before);
    c->nmoving = 0;
    c->have_before = 0;
    for (int g = 0; g < m->ngeom; g++) /* as sim_mesh_rays_create: welded to the world is static */
        if (m->body_weldid[m->geom_bodyid[g]] != 0)
            c->moving[c->nmoving++] = g;
    return c->rays && c->moving && c->rect && c->rect_before ? 0 : -1;
}

void sim_camera_free(sim_camera *c)
{
    sim_mesh_rays_free(c->rays);
    free(c->cam_dir);
    free(c->dir);
    free(c->hit_normal);
    free(c->hit_dist);
    free(c->hit_geom);
    free(c->xyz);
    free(c->depth);
    free(c->chunk_n);
    free(c->chunk_cast);
    free(c->roi_enter);
    free(c->roi_exit);
    free(c->cast_u0);
    free(c->cast_u1);
    free(c->moving);
    free(c->rect);
    free(c->rect_before);
    memset(c, 0, sizeof *c);
}

/* Where the ray from t along unit dir enters and leaves the box [lo, hi]
 * (metres along it, from 0); 0 when it misses the box. */
static int ray_box(const double t[3], const double dir[3], const double lo[3], const double hi[3], double *enter,
                   double *exit)
{
    double a = 0, b = INFINITY;
    for (int i = 0; i < 3; i++) {
        if (fabs(dir[i]) < 1e-12) {
            if (t[i] < lo[i] || t[i] > hi[i])
                return 0;
            continue;
        }
        double s0 = (lo[i] - t[i]) / dir[i], s1 = (hi[i] - t[i]) / dir[i];
        a = fmax(a, fmin(s0, s1));
        b = fmin(b, fmax(s0, s1));
    }
    *enter = a;
    *exit = b;
    return a <= b;
}

/* Each row's pixels to cast: those whose rays meet the region in it or in
 * the rows beside it, one pixel wider (a pixel's normal needs its neighbours). */
static void roi_cast_spans(sim_camera *c)
{
    uint32_t w = c->cam.width_px, h = c->cam.height_px;
    for (uint32_t v = 0; v < h; v++) {
        uint32_t u0 = w, u1 = 0;
        for (uint32_t r = v > 0 ? v - 1 : 0; r <= v + 1 && r < h; r++)
            for (uint32_t u = 0; u < w; u++)
                if (c->roi_exit[(size_t)r * w + u] >= 0) {
                    u0 = u < u0 ? u : u0;
                    u1 = u + 1 > u1 ? u + 1 : u1;
                }
        c->cast_u0[v] = u0 < u1 ? (u0 > 0 ? u0 - 1 : 0) : 0;
        c->cast_u1[v] = u0 < u1 ? (u1 < w ? u1 + 1 : w) : 0;
    }
}

int sim_camera_set_roi(sim_camera *c, const double lo[3], const double hi[3])
{
    for (int i = 0; i < 3; i++)
        if (!isfinite(lo[i]) || !isfinite(hi[i]) || !(lo[i] < hi[i]))
            return -1;
    size_t n = (size_t)c->cam.width_px * c->cam.height_px;
    if (!c->roi_enter) {
        c->roi_enter = malloc(n * sizeof *c->roi_enter);
        c->roi_exit = malloc(n * sizeof *c->roi_exit);
        c->cast_u0 = malloc(c->cam.height_px * sizeof *c->cast_u0);
        c->cast_u1 = malloc(c->cam.height_px * sizeof *c->cast_u1);
        if (!c->roi_enter || !c->roi_exit || !c->cast_u0 || !c->cast_u1)
            return -1;
    }
    memcpy(c->roi_lo, lo, sizeof c->roi_lo);
    memcpy(c->roi_hi, hi, sizeof c->roi_hi);
    for (size_t px = 0; px < n; px++) {
        double a, b;
        int meets = ray_box(c->t, c->dir + 3 * px, lo, hi, &a, &b);
        c->roi_enter[px] = meets ? (float)a : 0.0f;
        c->roi_exit[px] = meets ? (float)b : -1.0f;
    }
    roi_cast_spans(c);
    c->roi_set = 1;
    c->have_before = 0; /* the next render casts what the new box needs */
    return 0;
}

int sim_camera_set_workcell_roi(sim_camera *c)
{
    const double lo[3] = {ROBOT_WC_ROI_XMIN - 0.02, ROBOT_WC_ROI_YMIN - 0.02, -0.05};
    const double hi[3] = {ROBOT_WC_ROI_XMAX + 0.02, ROBOT_WC_ROI_YMAX + 0.02, ROBOT_WC_ROI_ZMAX};
    return sim_camera_set_roi(c, lo, hi);
}

/* The pixels [*u0, *u1) of row v that this render casts. */
static void cast_span(const sim_camera *c, uint32_t v, uint32_t *u0, uint32_t *u1)
{
    int all = !c->roi_set || c->render_all;
    *u0 = all ? 0 : c->cast_u0[v];
    *u1 = all ? c->cam.width_px : c->cast_u1[v];
}

/* Whether pixel px's return could fall in the region of interest: its true
 * hit, moved along the ray by the sensor's largest error (and 0.1 mm for
 * the returns' float rounding), reaches the ray's stretch inside the box. */
static int may_return_in_roi(const sim_camera *c, size_t px)
{
    if (!c->roi_set || c->render_all)
        return 1;
    double exit = c->roi_exit[px], s = c->hit_dist[px], cz = c->cam_dir[3 * px + 2];
    if (exit < 0)
        return 0;
    double slack = hdp_depth_error_bound_m(&c->cam, s * cz) / cz + 1e-4;
    return s - slack <= exit && s + slack >= c->roi_enter[px];
}

static int in_roi(const sim_camera *c, const float p[3])
{
    for (int k = 0; k < 3; k++)
        if (p[k] < c->roi_lo[k] || p[k] > c->roi_hi[k])
            return 0;
    return 1;
}

static const double *pixel_dir(const sim_camera *c, int u, int v)
{
    return c->dir + 3 * ((size_t)v * c->cam.width_px + (size_t)u);
}

static int hit_point(const sim_camera *c, int u, int v, double p[3])
{
    int w = (int)c->cam.width_px, h = (int)c->cam.height_px;
    if (u < 0 || v < 0 || u >= w || v >= h || c->hit_dist[v * w + u] <= 0)
        return 0;
    const double *dir = pixel_dir(c, u, v);
    for (int i = 0; i < 3; i++)
        p[i] = c->t[i] + c->hit_dist[v * w + u] * dir[i];
    return 1;
}

/* |cos| of the incidence angle at pixel (u, v) from neighbouring hits on the same geom. */
static double incidence(const sim_camera *c, int u, int v, const double dir[3])
{
    int w = (int)c->cam.width_px, g = c->hit_geom[v * w + u];
    const float *hn = c->hit_normal + 3 * (v * w + u);
    if (hn[0] != 0 || hn[1] != 0 || hn[2] != 0) /* a mesh hit knows its face normal */
        return fabs(hn[0] * dir[0] + hn[1] * dir[1] + hn[2] * dir[2]);
    double p[3], a[3], b[3];
    if (!hit_point(c, u, v, p))
        return 1;
    for (int s = 1; s >= -1; s -= 2) {
        int ua = u + s, vb = v + s;
        if (!hit_point(c, ua, v, a) || !hit_point(c, u, vb, b) || c->hit_geom[v * w + ua] != g ||
            c->hit_geom[vb * w + u] != g)
            continue;
        double da[3], db[3], n[3];
        for (int i = 0; i < 3; i++) {
            da[i] = a[i] - p[i];
            db[i] = b[i] - p[i];
        }
        cross(da, db, n);
        normalise(n);
        return fabs(n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2]);
    }
    return 1;
}

/* No hit at the n pixels from px. */
static void clear_pixels(sim_camera *c, size_t px, size_t n)
{
    for (size_t i = px; i < px + n; i++) {
        c->hit_dist[i] = -1;
        c->hit_geom[i] = -1;
        c->hit_normal[3 * i] = c->hit_normal[3 * i + 1] = c->hit_normal[3 * i + 2] = 0;
    }
}

/* The reference: mj_ray for the work cell, the BVH for the object meshes. */
static void cast_reference_pixel(sim_camera *c, const mjModel *m, const mjData *d, size_t px)
{
    const mjtByte groups[mjNGROUP] = {1, 1, 1, 0, 1, 1}; /* not the object meshes */
    double normal[3] = {0, 0, 0};
    int geom = -1;
    mjtNum dist = mj_ray(m, d, c->t, c->dir + 3 * px, groups, 1, -1, &geom);
    if (c->rays)
        sim_mesh_rays_cast(c->rays, m, d, c->t, c->dir + 3 * px, &dist, &geom, normal);
    c->hit_dist[px] = (float)dist;
    c->hit_geom[px] = geom;
    for (int i = 0; i < 3; i++)
        c->hit_normal[3 * px + i] = (float)normal[i];
}

static void cast_reference(sim_camera *c, const mjModel *m, const mjData *d)
{
    uint32_t w = c->cam.width_px;
    c->cast_n = 0;
    for (uint32_t v = 0; v < c->cam.height_px; v++) {
        uint32_t u0, u1;
        size_t row = (size_t)v * w;
        cast_span(c, v, &u0, &u1);
        clear_pixels(c, row, u0);
        clear_pixels(c, row + u1, w - u1);
        for (size_t px = row + u0; px < row + u1; px++)
            cast_reference_pixel(c, m, d, px);
        c->cast_n += u1 - u0;
    }
}

/* One render's rows, handed out SIM_CAMERA_CHUNK_ROWS at a time to whichever
 * of its threads is free: the rows that see the arm and the objects cost
 * several times the rows of bare table, so fixed halves would leave one
 * thread waiting for the other. */
typedef struct job {
    sim_camera *c;
    uint64_t frame;
    atomic_uint next_row;
    void (*rows)(sim_camera *c, uint64_t frame, uint32_t v0, uint32_t v1);
} job;

/* The pixels that the sphere of radius r (m) about world point p can cover,
 * one pixel wider; none when it lies behind the camera, every pixel when it
 * reaches from behind it to in front. The
 * sphere lies in the box of camera-frame x, y in pc +- r and z in pc.z +- r,
 * and x / z and y / z are extreme at that box's corners. */
static sim_camera_rect sphere_rect(const sim_camera *c, const double p[3], double r)
{
    int32_t w = (int32_t)c->cam.width_px, h = (int32_t)c->cam.height_px;
    sim_camera_rect all = {0, w, 0, h};
    double pc[3], q[3] = {p[0] - c->t[0], p[1] - c->t[1], p[2] - c->t[2]};
    for (int j = 0; j < 3; j++)
        pc[j] = c->R[j] * q[0] + c->R[3 + j] * q[1] + c->R[6 + j] * q[2];
    sim_camera_rect none = {0, 0, 0, 0};
    if (r > 0 && pc[2] + r <= 0) /* wholly behind the camera */
        return none;
    if (!(r > 0) || pc[2] - r < 1e-3)
        return all;
    double f = 0.5 * w / tan(0.5 * c->cam.hfov_rad), lo[2], hi[2];
    for (int a = 0; a < 2; a++) {
        lo[a] = fmin((pc[a] - r) / (pc[2] - r), (pc[a] - r) / (pc[2] + r));
        hi[a] = fmax((pc[a] + r) / (pc[2] - r), (pc[a] + r) / (pc[2] + r));
    }
    /* pixel u's ray passes through x / z = (u + 0.5 - w / 2) / f */
    double u0 = floor(f * lo[0] + 0.5 * w - 0.5) - 1, u1 = ceil(f * hi[0] + 0.5 * w - 0.5) + 2;
    double v0 = floor(f * lo[1] + 0.5 * h - 0.5) - 1, v1 = ceil(f * hi[1] + 0.5 * h - 0.5) + 2;
    sim_camera_rect out = {(int32_t)fmax(0, fmin(w, u0)), (int32_t)fmax(0, fmin(w, u1)),
                           (int32_t)fmax(0, fmin(h, v0)), (int32_t)fmax(0, fmin(h, v1))};
    return out;
}

/* Each moving geom's pixels in d, its bounding sphere 1 mm wider. */
static void moving_rects(sim_camera *c, const mjModel *m, const mjData *d)
{
    for (int i = 0; i < c->nmoving; i++) {
        int g = c->moving[i];
        c->rect[i] = sphere_rect(c, d->geom_xpos + 3 * g, m->geom_rbound[g] > 0 ? m->geom_rbound[g] + 1e-3 : 0);
    }
}

/* Marks in cast[] the pixels of row v that cannot keep the hit of the render
 * before: all of them unless reuse is on and there was one; else those it
 * did not cast, and those a moving geom could cover then or now. */
static void mark_casts(const sim_camera *c, uint32_t v, unsigned char *cast)
{
    uint32_t w = c->cam.width_px;
    if (!c->reuse_hits || !c->have_before) {
        memset(cast, 1, w);
        return;
    }
    memset(cast, 0, w);
    if (!c->before_cast_all) { /* it cast the box's spans only */
        memset(cast, 1, c->cast_u0[v]);
        memset(cast + c->cast_u1[v], 1, w - c->cast_u1[v]);
    }
    for (int k = 0; k < 2 * c->nmoving; k++) {
        const sim_camera_rect *r = k < c->nmoving ? &c->rect[k] : &c->rect_before[k - c->nmoving];
        if ((int32_t)v >= r->v0 && (int32_t)v < r->v1 && r->u0 < r->u1)
            memset(cast + r->u0, 1, (size_t)(r->u1 - r->u0));
    }
}

/* Casts pixels [u0, u1) of row v, but for the runs that keep their hits;
 * returns how many it cast. */
static size_t cast_row(sim_camera *c, uint32_t v, uint32_t u0, uint32_t u1)
{
    unsigned char cast[8192]; /* hdp_depth_camera_check: at most 8192 columns */
    size_t row = (size_t)v * c->cam.width_px, n = 0;
    mark_casts(c, v, cast);
    for (uint32_t u = u0; u < u1;) {
        uint32_t end = u + 1;
        while (end < u1 && cast[end] == cast[u])
            end++;
        if (cast[u]) {
            sim_mesh_rays_cast_all(c->rays, c->t, c->dir + 3 * (row + u), end - u, c->hit_dist + row + u,
                                   c->hit_geom + row + u, c->hit_normal + 3 * (row + u));
            n += end - u;
        }
        u = end;
    }
    return n;
}

static void cast_rows(sim_camera *c, uint64_t frame, uint32_t v0, uint32_t v1)
{
    size_t w = c->cam.width_px, n = 0;
    (void)frame;
    for (uint32_t v = v0; v < v1; v++) {
        uint32_t u0, u1;
        cast_span(c, v, &u0, &u1);
        size_t row = (size_t)v * w;
        n += cast_row(c, v, u0, u1);
        clear_pixels(c, row, u0);
        clear_pixels(c, row + u1, w - u1);
    }
    c->chunk_cast[v0 / SIM_CAMERA_CHUNK_ROWS] = n;
}

/* After an Embree render: the rays it cast, and what the next one may keep. */
static void remember_cast(sim_camera *c)
{
    c->cast_n = 0;
    for (uint32_t v0 = 0; v0 < c->cam.height_px; v0 += SIM_CAMERA_CHUNK_ROWS)
        c->cast_n += c->chunk_cast[v0 / SIM_CAMERA_CHUNK_ROWS];
    c->before_cast_all = !c->roi_set || c->render_all;
    sim_camera_rect *t = c->rect_before;
    c->rect_before = c->rect;
    c->rect = t;
    c->have_before = 1;
}

enum { MEASURE_BLOCK = 64 }; /* pixels measured per call of the sensor model */

/* The sensor model over pixels (u0 .. u0 + n - 1, v) of one row (n <=
 * MEASURE_BLOCK): their depths into c->depth, their returns (those in the
 * region of interest, when it is set) appended to xyz;
 * returns how many. */
static size_t measure_block(sim_camera *c, uint64_t frame, uint32_t u0, uint32_t v, size_t n, float *xyz)
{
    uint32_t w = c->cam.width_px, h = c->cam.height_px;
    size_t px0 = (size_t)v * w + u0, returns = 0;
    double z_true[MEASURE_BLOCK], cos_inc[MEASURE_BLOCK], z[MEASURE_BLOCK];
    for (size_t i = 0; i < n; i++) {
        size_t px = px0 + i;
        int hit = c->hit_dist[px] > 0 && may_return_in_roi(c, px);
        z_true[i] = hit ? c->hit_dist[px] * c->cam_dir[3 * px + 2] : NAN;
        cos_inc[i] = hit ? incidence(c, (int)(u0 + i), (int)v, c->dir + 3 * px) : 1;
    }
    hdp_depth_measure_n(&c->cam, z_true, cos_inc, frame * w * h + px0, n, z);
    for (size_t i = 0; i < n; i++) {
        size_t px = px0 + i;
        c->depth[px] = (float)z[i];
        if (z[i] <= 0)
            continue;
        const double *dir = c->dir + 3 * px;
        float *p = xyz + 3 * returns;
        for (int k = 0; k < 3; k++) /* along the ray to depth z */
            p[k] = (float)(c->t[k] + dir[k] * z[i] / c->cam_dir[3 * px + 2]);
        returns += !c->roi_set || in_roi(c, p);
    }
    return returns;
}

/* The sensor model over rows [v0, v1): their returns from pixel v0 * w on,
 * counted in the chunk's chunk_n. */
static void measure_rows(sim_camera *c, uint64_t frame, uint32_t v0, uint32_t v1)
{
    uint32_t w = c->cam.width_px;
    float *xyz = c->xyz + 3 * (size_t)v0 * w;
    size_t n = 0;
    for (uint32_t v = v0; v < v1; v++)
        for (uint32_t u = 0; u < w; u += MEASURE_BLOCK)
            n += measure_block(c, frame, u, v, w - u < MEASURE_BLOCK ? w - u : MEASURE_BLOCK, xyz + 3 * n);
    c->chunk_n[v0 / SIM_CAMERA_CHUNK_ROWS] = n;
}

static void *work(void *arg)
{
    job *j = arg;
    uint32_t h = j->c->cam.height_px;
    for (;;) {
        uint32_t v0 = atomic_fetch_add(&j->next_row, SIM_CAMERA_CHUNK_ROWS);
        if (v0 >= h)
            return NULL;
        j->rows(j->c, j->frame, v0, v0 + SIM_CAMERA_CHUNK_ROWS < h ? v0 + SIM_CAMERA_CHUNK_ROWS : h);
    }
}

/* rows over every row of the camera, on this thread and k - 1 more (fewer
 * if a thread cannot start: this one takes whatever is left). */
static void run_rows(sim_camera *c, uint64_t frame, int k, void (*rows)(sim_camera *, uint64_t, uint32_t, uint32_t))
{
    job j = {.c = c, .frame = frame, .rows = rows};
    atomic_init(&j.next_row, 0);
    pthread_t th[SIM_CAMERA_MAX_THREADS];
    int started[SIM_CAMERA_MAX_THREADS] = {0};
    for (int i = 1; i < k; i++)
        started[i] = pthread_create(&th[i], NULL, work, &j) == 0;
    work(&j);
    for (int i = 1; i < k; i++)
        if (started[i])
            pthread_join(th[i], NULL);
}

void sim_camera_render(sim_camera *c, const mjModel *m, const mjData *d, uint64_t frame)
{
    uint32_t w = c->cam.width_px, h = c->cam.height_px;
    int k = c->threads < 1 ? 1 : c->threads > SIM_CAMERA_MAX_THREADS ? SIM_CAMERA_MAX_THREADS : c->threads;
    if (c->cast == SIM_CAST_EMBREE && c->rays) {
        sim_mesh_rays_update(c->rays, d);
        moving_rects(c, m, d);
        run_rows(c, frame, k, cast_rows);
        remember_cast(c);
    } else {
        cast_reference(c, m, d);
        c->have_before = 0;
    }
    run_rows(c, frame, k, measure_rows); /* after every cast: a pixel's normal needs its neighbours */
    c->n = 0;
    for (uint32_t v0 = 0; v0 < h; v0 += SIM_CAMERA_CHUNK_ROWS) { /* the chunks' returns, in pixel order */
        size_t n = c->chunk_n[v0 / SIM_CAMERA_CHUNK_ROWS];
        memmove(c->xyz + 3 * c->n, c->xyz + 3 * (size_t)v0 * w, 3 * n * sizeof *c->xyz);
        c->n += n;
    }
}

int sim_camera_write_png(const sim_camera *c, const mjModel *m, const char *scene_path,
                         const char *depth_path)
{
    int w = (int)c->cam.width_px, h = (int)c->cam.height_px;
    unsigned char *rgb = malloc((size_t)w * h * 3), *gray = malloc((size_t)w * h);
    if (!rgb || !gray) {
        free(rgb);
        free(gray);
        return -1;
    }
    for (int v = 0; v < h; v++)
        for (int u = 0; u < w; u++) {
            int px = v * w + u, g = c->hit_geom[px];
            double shade = g >= 0 && c->hit_dist[px] > 0 ? 0.25 + 0.75 * incidence(c, u, v, pixel_dir(c, u, v)) : 0;
            for (int k = 0; k < 3; k++)
                rgb[3 * px + k] = g >= 0 ? (unsigned char)(255 * shade * m->geom_rgba[4 * g + k])
                                         : (unsigned char)(k == 2 ? 230 : 200);
            double z = c->depth[px]; /* near is bright, no return is black */
            gray[px] = z > 0 ? (unsigned char)(255 * fmax(0, fmin(1, 1.0 - (z - 0.4) / 1.2))) : 0;
        }
    int ok = stbi_write_png(scene_path, w, h, 3, rgb, w * 3) && stbi_write_png(depth_path, w, h, 1, gray, w);
    free(rgb);
    free(gray);
    return ok ? 0 : -1;
}
