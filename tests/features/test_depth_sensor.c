/* The depth-sensor model on an analytic sphere: points on the surface within
 * the noise bounds, returns falling with range as the resolution says, range
 * limits, grazing drop-outs, determinism. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "depth_sensor.h"

#define RADIUS_M 0.15
#define PI_D 3.14159265358979323846

typedef struct sphere {
    double c[3]; /* centre, world frame, metres */
    double r;
} sphere;

/* Nearest intersection of the ray with the sphere; the outward normal. */
static int sphere_cast(void *user, const double o[3], const double d[3], double *dist, double n[3])
{
    const sphere *s = user;
    double oc[3] = {o[0] - s->c[0], o[1] - s->c[1], o[2] - s->c[2]};
    double b = oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2];
    double c = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - s->r * s->r;
    double disc = b * b - c;
    if (disc < 0)
        return 0;
    double t = -b - sqrt(disc);
    if (t <= 0)
        return 0;
    *dist = t;
    for (int k = 0; k < 3; k++)
        n[k] = (o[k] + t * d[k] - s->c[k]) / s->r;
    return 1;
}

static const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
static const double origin[3] = {0, 0, 0};

static float *render(const hdp_depth_camera *cam, const sphere *s, uint64_t frame, size_t *n)
{
    size_t cap = (size_t)cam->width_px * cam->height_px;
    float *xyz = malloc(3 * cap * sizeof(float));
    if (hdp_depth_render(cam, identity, origin, sphere_cast, (void *)s, frame, xyz, NULL, cap, n) != HDP_DEPTH_OK)
        *n = 0;
    return xyz;
}

static double sigma_at(const hdp_depth_camera *cam, double z)
{
    return cam->noise_a_m + cam->noise_b_per_m * z * z;
}

/* True depth of the ray through point p (camera at the origin, identity pose). */
static int true_depth(const sphere *s, const float p[3], double *z)
{
    double len = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
    double d[3] = {p[0] / len, p[1] / len, p[2] / len}, dist, n[3];
    if (!sphere_cast((void *)s, origin, d, &dist, n))
        return 0;
    *z = dist * d[2];
    return 1;
}

static void sphere_view_on_surface_within_noise(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    sphere s = {{0.05, -0.02, 1.2}, RADIUS_M};
    size_t n;
    float *xyz = render(&cam, &s, 0, &n);
    CHECK(n > 500);
    double sum = 0, sum2 = 0;
    for (size_t i = 0; i < n; i++) {
        double z;
        CHECK_MSG(true_depth(&s, xyz + 3 * i, &z), "point %zu is off the sphere's silhouette", i);
        double bound = 5 * sigma_at(&cam, z) + cam.quant_per_m * z * z;
        double e = xyz[3 * i + 2] - z;
        CHECK_MSG(fabs(e) <= bound, "point %zu: depth error %g m beyond %g m", i, e, bound);
        sum += e / sigma_at(&cam, z);
        sum2 += e * e / (sigma_at(&cam, z) * sigma_at(&cam, z));
    }
    double mean = sum / (double)n, sd = sqrt(sum2 / (double)n - mean * mean);
    /* noise ~ N(0, sigma) plus a quantisation of 0.0028 z^2 (~1.4 sigma at 1.2 m): loose bounds */
    CHECK_MSG(fabs(mean) < 0.2, "mean normalised error %g", mean);
    CHECK_MSG(sd > 0.8 && sd < 1.6, "normalised spread %g", sd);
    free(xyz);
}

static void noise_spread_matches_sigma_without_quantisation(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    cam.quant_per_m = 0;
    sphere s = {{0, 0, 2.5}, RADIUS_M};
    size_t n;
    float *xyz = render(&cam, &s, 3, &n);
    double sum = 0, sum2 = 0;
    for (size_t i = 0; i < n; i++) {
        double z;
        CHECK(true_depth(&s, xyz + 3 * i, &z));
        double e = (xyz[3 * i + 2] - z) / sigma_at(&cam, z);
        sum += e;
        sum2 += e * e;
    }
    double mean = sum / (double)n, sd = sqrt(sum2 / (double)n - mean * mean);
    CHECK_MSG(n > 100 && fabs(mean) < 4.0 / sqrt((double)n) && fabs(sd - 1) < 0.12, "n %zu mean %g sd %g", n, mean, sd);
    free(xyz);
}

static void quantised_depths_lie_on_inverse_depth_steps(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    sphere s = {{0, 0, 1.5}, RADIUS_M};
    size_t n;
    float *xyz = render(&cam, &s, 1, &n);
    CHECK(n > 100);
    for (size_t i = 0; i < n; i++) {
        double k = 1.0 / xyz[3 * i + 2] / cam.quant_per_m;
        CHECK_MSG(fabs(k - round(k)) < 1e-3, "point %zu: 1/z is %g steps", i, k);
    }
    free(xyz);
}

static void returns_fall_with_range_as_resolution_says(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    cam.graze_start_rad = cam.graze_max_rad = 1.5707963267948966; /* no drop-outs: pure geometry */
    double ranges[3] = {0.8, 1.6, 3.2};
    size_t counts[3];
    for (int k = 0; k < 3; k++) {
        sphere s = {{0, 0, ranges[k]}, RADIUS_M};
        float *xyz = render(&cam, &s, 0, &counts[k]);
        free(xyz);
        /* pixels in the sphere's solid angle: pi (f tan(asin(r/d)))^2 */
        double f = 0.5 * cam.width_px / tan(0.5 * cam.hfov_rad);
        double expect = PI_D * pow(f * tan(asin(RADIUS_M / ranges[k])), 2);
        CHECK_MSG(fabs((double)counts[k] - expect) < 0.05 * expect + 20, "at %g m: %zu returns, resolution says %g",
                  ranges[k], counts[k], expect);
    }
    CHECK(counts[0] > 3 * counts[1] && counts[1] > 3 * counts[2]);
    cam.width_px *= 2;
    cam.height_px *= 2;
    sphere s = {{0, 0, 1.6}, RADIUS_M};
    size_t hi;
    free(render(&cam, &s, 0, &hi));
    CHECK_MSG((double)hi > 3.6 * (double)counts[1] && (double)hi < 4.4 * (double)counts[1], "doubling the resolution: %zu vs %zu", hi, counts[1]);
}

static void no_returns_outside_range_limits(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    size_t n;
    sphere near = {{0, 0, 0.4}, 0.05}, far = {{0, 0, 4.5}, 0.3};
    free(render(&cam, &near, 0, &n));
    CHECK(n == 0);
    free(render(&cam, &far, 0, &n));
    CHECK(n == 0);
}

static void grazing_returns_drop_out(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    sphere s = {{0, 0, 1.0}, RADIUS_M};
    size_t n, n_all;
    float *xyz = render(&cam, &s, 0, &n);
    for (size_t i = 0; i < n; i++) {
        /* incidence from the true hit: the angle between the ray and the normal */
        const float *p = xyz + 3 * i;
        double len = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
        double d[3] = {p[0] / len, p[1] / len, p[2] / len}, dist, nrm[3];
        CHECK(sphere_cast(&s, origin, d, &dist, nrm));
        double theta = acos(fabs(d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2]));
        CHECK_MSG(theta <= cam.graze_max_rad + 1e-9, "a return at %g rad incidence", theta);
    }
    free(xyz);
    cam.graze_start_rad = cam.graze_max_rad = 1.5707963267948966;
    free(render(&cam, &s, 0, &n_all));
    CHECK_MSG(n < n_all, "drop-outs removed nothing (%zu vs %zu)", n, n_all);
}

static void deterministic_for_seed_and_frame(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    sphere s = {{0, 0, 1.0}, RADIUS_M};
    size_t na, nb, nc;
    float *a = render(&cam, &s, 5, &na), *b = render(&cam, &s, 5, &nb), *c = render(&cam, &s, 6, &nc);
    CHECK(na == nb && memcmp(a, b, 3 * na * sizeof(float)) == 0);
    CHECK(na != nc || memcmp(a, c, 3 * na * sizeof(float)) != 0);
    cam.seed = 2;
    float *d = render(&cam, &s, 5, &nc);
    CHECK(na != nc || memcmp(a, d, 3 * na * sizeof(float)) != 0);
    free(a);
    free(b);
    free(c);
    free(d);
}

static void invalid_cameras_are_rejected(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    CHECK(hdp_depth_camera_check(&cam) == HDP_DEPTH_OK);
    cam.width_px = 0;
    CHECK(hdp_depth_camera_check(&cam) == HDP_DEPTH_ERR_RESOLUTION);
    hdp_depth_camera_default(&cam);
    cam.hfov_rad = 0;
    CHECK(hdp_depth_camera_check(&cam) == HDP_DEPTH_ERR_FOV);
    hdp_depth_camera_default(&cam);
    cam.max_range_m = cam.min_range_m;
    CHECK(hdp_depth_camera_check(&cam) == HDP_DEPTH_ERR_RANGE);
    hdp_depth_camera_default(&cam);
    cam.noise_b_per_m = NAN;
    CHECK(hdp_depth_camera_check(&cam) == HDP_DEPTH_ERR_NOISE);
    hdp_depth_camera_default(&cam);
    cam.graze_start_rad = 1.5;
    cam.graze_max_rad = 1.0;
    CHECK(hdp_depth_camera_check(&cam) == HDP_DEPTH_ERR_GRAZE);
    hdp_depth_camera_default(&cam);
    float xyz[3];
    size_t n;
    sphere s = {{0, 0, 1.0}, RADIUS_M};
    CHECK(hdp_depth_render(&cam, identity, origin, sphere_cast, &s, 0, xyz, NULL, 1, &n) == HDP_DEPTH_ERR_BUFFER_SMALL);
    CHECK(hdp_depth_render(&cam, identity, origin, NULL, &s, 0, xyz, NULL, 1, &n) == HDP_DEPTH_ERR_NULL);
    for (int k = 0; k <= HDP_DEPTH_STATUS_COUNT; k++)
        CHECK(hdp_depth_status_str((hdp_depth_status)k) != NULL);
}

static void rays_pass_through_pixel_centres(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    double d[3];
    hdp_depth_ray(&cam, 0, cam.height_px / 2, d);
    /* the left-most pixel centre is half a pixel inside the field of view */
    double f = 0.5 * cam.width_px / tan(0.5 * cam.hfov_rad);
    CHECK(fabs(d[0] / d[2] + (0.5 * cam.width_px - 0.5) / f) < 1e-12);
    CHECK(fabs(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - 1) < 1e-12);
    hdp_depth_ray(&cam, cam.width_px - 1, cam.height_px - 1, d);
    CHECK(d[0] > 0 && d[1] > 0 && d[2] > 0);
}

/* The batch is the single-ray model ray by ray: depths across the range and
 * beyond it, incidences on both sides of the grazing band, rays with no hit. */
static void batch_measures_as_single_rays(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    enum { N = 4000 };
    static double z[N], c[N], out[N];
    for (int i = 0; i < N; i++) {
        z[i] = i % 97 == 0 ? NAN : 0.3 + 4.0 * (double)(i % 211) / 211.0;
        c[i] = (i % 2 ? -1.0 : 1.0) * cos((PI_D / 2.0) * (double)(i % 389) / 388.0);
    }
    size_t returns = hdp_depth_measure_n(&cam, z, c, 1000, N, out), single = 0, graze_drops = 0;
    for (int i = 0; i < N; i++) {
        double one = 0;
        int ok = hdp_depth_measure(&cam, z[i], c[i], 1000 + (uint64_t)i, &one);
        CHECK(ok ? out[i] == one : out[i] == 0.0);
        single += (size_t)ok;
        double theta = acos(fabs(c[i]));
        graze_drops += !ok && isfinite(z[i]) && z[i] >= cam.min_range_m && z[i] <= cam.max_range_m &&
                       theta > cam.graze_start_rad && theta < cam.graze_max_rad;
    }
    CHECK(returns == single);
    CHECK(returns > N / 2 && returns < N);
    CHECK(graze_drops > 0); /* the band's random drop-outs were drawn */
}

/* Every measured depth lies within hdp_depth_error_bound_m of the true one,
 * and the bound is tight enough to use (a few cm at 1 m). */
static void measured_depths_lie_within_the_error_bound(void)
{
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    double worst = 0; /* the largest error, as a share of the bound */
    for (int k = 0; k < 200000; k++) {
        double z = cam.min_range_m + (cam.max_range_m - cam.min_range_m) * (double)(k % 101) / 100.0, out;
        if (!hdp_depth_measure(&cam, z, 1.0, (uint64_t)k, &out))
            continue;
        double share = fabs(out - z) / hdp_depth_error_bound_m(&cam, z);
        worst = share > worst ? share : worst;
    }
    CHECK_MSG(worst > 0.3 && worst <= 1.0, "worst error %g of the bound", worst);
    CHECK(hdp_depth_error_bound_m(&cam, 1.0) < 0.05);
    cam.quant_per_m = 1.0; /* half a step of 1/z reaches the depth */
    CHECK(isinf(hdp_depth_error_bound_m(&cam, 2.5)));
}

int main(void)
{
    RUN(sphere_view_on_surface_within_noise);
    RUN(noise_spread_matches_sigma_without_quantisation);
    RUN(quantised_depths_lie_on_inverse_depth_steps);
    RUN(returns_fall_with_range_as_resolution_says);
    RUN(no_returns_outside_range_limits);
    RUN(grazing_returns_drop_out);
    RUN(deterministic_for_seed_and_frame);
    RUN(invalid_cameras_are_rejected);
    RUN(rays_pass_through_pixel_centres);
    RUN(batch_measures_as_single_rays);
    RUN(measured_depths_lie_within_the_error_bound);
    CHECK_EXIT();
}
