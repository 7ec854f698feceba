/* The depth-camera model of libhdp/sensor/depth_sensor.h. */
#include "depth_sensor.h"

#include <math.h>

#define PI_D 3.14159265358979323846

static const char *const depth_status_text[HDP_DEPTH_STATUS_COUNT] = {
    [HDP_DEPTH_OK] = "ok",
    [HDP_DEPTH_ERR_NULL] = "a required pointer argument is NULL",
    [HDP_DEPTH_ERR_RESOLUTION] = "width_px and height_px must be 1..8192",
    [HDP_DEPTH_ERR_FOV] = "hfov_rad must be in (0, 3)",
    [HDP_DEPTH_ERR_RANGE] = "need 0 <= min_range_m < max_range_m, finite",
    [HDP_DEPTH_ERR_NOISE] = "noise_a_m, noise_b_per_m and quant_per_m must be finite and >= 0",
    [HDP_DEPTH_ERR_GRAZE] = "need 0 <= graze_start_rad <= graze_max_rad <= pi/2",
    [HDP_DEPTH_ERR_BUFFER_SMALL] = "the output buffer has fewer than width_px * height_px slots",
};

const char *hdp_depth_status_str(hdp_depth_status status)
{
    if ((unsigned)status >= HDP_DEPTH_STATUS_COUNT)
        return "unknown status";
    return depth_status_text[status];
}

void hdp_depth_camera_default(hdp_depth_camera *cam)
{
    if (!cam)
        return;
    cam->width_px = 320;
    cam->height_px = 240;
    cam->hfov_rad = 57.0 * PI_D / 180.0;
    cam->min_range_m = 0.5;
    cam->max_range_m = 4.0;
    cam->noise_a_m = 0.0012;
    cam->noise_b_per_m = 0.0019;
    cam->quant_per_m = 0.0028;
    cam->graze_start_rad = 70.0 * PI_D / 180.0;
    cam->graze_max_rad = 85.0 * PI_D / 180.0;
    cam->seed = 1;
}

static int finite_nonneg(double x) { return isfinite(x) && x >= 0.0; }

hdp_depth_status hdp_depth_camera_check(const hdp_depth_camera *cam)
{
    if (!cam)
        return HDP_DEPTH_ERR_NULL;
    if (cam->width_px < 1 || cam->width_px > 8192 || cam->height_px < 1 || cam->height_px > 8192)
        return HDP_DEPTH_ERR_RESOLUTION;
    if (!(cam->hfov_rad > 0.0 && cam->hfov_rad < 3.0))
        return HDP_DEPTH_ERR_FOV;
    if (!finite_nonneg(cam->min_range_m) || !isfinite(cam->max_range_m) ||
        !(cam->min_range_m < cam->max_range_m))
        return HDP_DEPTH_ERR_RANGE;
    if (!finite_nonneg(cam->noise_a_m) || !finite_nonneg(cam->noise_b_per_m) ||
        !finite_nonneg(cam->quant_per_m))
        return HDP_DEPTH_ERR_NOISE;
    if (!(cam->graze_start_rad >= 0.0 && cam->graze_start_rad <= cam->graze_max_rad &&
          cam->graze_max_rad <= PI_D / 2.0 + 1e-12))
        return HDP_DEPTH_ERR_GRAZE;
    return HDP_DEPTH_OK;
}

void hdp_depth_ray(const hdp_depth_camera *cam, uint32_t u, uint32_t v, double dir[3])
{
    /* focal length in pixels from the horizontal FOV */
    double f = 0.5 * cam->width_px / tan(0.5 * cam->hfov_rad);
    double x = ((double)u + 0.5 - 0.5 * cam->width_px) / f;
    double y = ((double)v + 0.5 - 0.5 * cam->height_px) / f;
    double norm = sqrt(x * x + y * y + 1.0);
    dir[0] = x / norm;
    dir[1] = y / norm;
    dir[2] = 1.0 / norm;
}

/* splitmix64: a good 64-bit mix, so that each (seed, key, draw) is independent */
static uint64_t mix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/* uniform in (0, 1) */
static double uniform(uint64_t seed, uint64_t key, uint64_t draw)
{
    uint64_t h = mix64(seed ^ mix64(key ^ mix64(draw)));
    return ((double)(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static double gaussian(uint64_t seed, uint64_t key)
{
    double u1 = uniform(seed, key, 1), u2 = uniform(seed, key, 2);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * PI_D * u2);
}

/* Drop-out probability at incidence cosine c (either side); cos_start is
 * cos(graze_start_rad), so that the many rays below the grazing band need no
 * acos. */
static double drop_probability(const hdp_depth_camera *cam, double cos_start, double c)
{
    c = fabs(c);
    if (c >= cos_start)
        return 0.0;
    double theta = acos(c > 1.0 ? 1.0 : c);
    if (theta <= cam->graze_start_rad)
        return 0.0;
    if (theta >= cam->graze_max_rad)
        return 1.0;
    return (theta - cam->graze_start_rad) / (cam->graze_max_rad - cam->graze_start_rad);
}

/* The model of hdp_depth_measure, with cos(graze_start_rad) given. A drop-out
 * of probability 0 or 1 needs no draw: the uniform draw is in (0, 1). */
static int measure(const hdp_depth_camera *cam, double cos_start, double z_m, double cos_incidence,
                   uint64_t key, double *z_out)
{
    if (!isfinite(z_m) || z_m < cam->min_range_m || z_m > cam->max_range_m)
        return 0;
    double p = drop_probability(cam, cos_start, cos_incidence);
    if (p >= 1.0 || (p > 0.0 && uniform(cam->seed, key, 0) < p))
        return 0;
    double sigma = cam->noise_a_m + cam->noise_b_per_m * z_m * z_m;
    double z = z_m + sigma * gaussian(cam->seed, key);
    if (cam->quant_per_m > 0.0 && z > 0.0) {
        double inv = round((1.0 / z) / cam->quant_per_m) * cam->quant_per_m;
        if (inv <= 0.0)
            return 0;
        z = 1.0 / inv;
    }
    if (z <= 0.0)
        return 0;
    *z_out = z;
    return 1;
}

double hdp_depth_error_bound_m(const hdp_depth_camera *cam, double z_m)
{
    double noise = HDP_DEPTH_NOISE_BOUND_SIGMA * (cam->noise_a_m + cam->noise_b_per_m * z_m * z_m);
    double z = z_m + noise, half = 0.5 * cam->quant_per_m * z; /* half a step of 1/z, times z */
    if (half >= 1.0)
        return INFINITY;
    return noise + z * half / (1.0 - half); /* |1/(1/z + e) - z| for |e| <= q / 2 */
}

int hdp_depth_measure(const hdp_depth_camera *cam, double z_m, double cos_incidence,
                      uint64_t key, double *z_out)
{
    return measure(cam, cos(cam->graze_start_rad), z_m, cos_incidence, key, z_out);
}

size_t hdp_depth_measure_n(const hdp_depth_camera *cam, const double *z_m, const double *cos_incidence,
                           uint64_t key0, size_t n, double *z_out)
{
    double cos_start = cos(cam->graze_start_rad);
    size_t returns = 0;
    for (size_t i = 0; i < n; i++) {
        int ok = measure(cam, cos_start, z_m[i], cos_incidence[i], key0 + i, &z_out[i]);
        if (!ok)
            z_out[i] = 0.0;
        returns += (size_t)ok;
    }
    return returns;
}

static void rotate(const double R[9], const double a[3], double out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = R[3 * i] * a[0] + R[3 * i + 1] * a[1] + R[3 * i + 2] * a[2];
}

/* One pixel: 1 and the camera-frame point when the sensor returns it. */
static int render_pixel(const hdp_depth_camera *cam, double cos_start, const double R[9], const double t[3],
                        hdp_depth_cast_fn cast, void *user, uint64_t key, uint32_t u, uint32_t v,
                        float p[3])
{
    double dc[3], dw[3], dist, normal[3], z;
    hdp_depth_ray(cam, u, v, dc);
    rotate(R, dc, dw);
    if (!cast(user, t, dw, &dist, normal) || !(dist > 0.0))
        return 0;
    double cos_inc = dw[0] * normal[0] + dw[1] * normal[1] + dw[2] * normal[2];
    if (!measure(cam, cos_start, dist * dc[2], cos_inc, key, &z))
        return 0;
    for (int i = 0; i < 3; i++)
        p[i] = (float)(dc[i] * z / dc[2]);
    return 1;
}

hdp_depth_status hdp_depth_render(const hdp_depth_camera *cam, const double R[9], const double t[3],
                                  hdp_depth_cast_fn cast, void *user, uint64_t frame,
                                  float *xyz, uint32_t *pixel, size_t cap, size_t *n_out)
{
    if (!cam || !R || !t || !cast || !xyz || !n_out)
        return HDP_DEPTH_ERR_NULL;
    hdp_depth_status st = hdp_depth_camera_check(cam);
    if (st != HDP_DEPTH_OK)
        return st;
    size_t pixels = (size_t)cam->width_px * cam->height_px;
    if (cap < pixels)
        return HDP_DEPTH_ERR_BUFFER_SMALL;
    size_t n = 0;
    double cos_start = cos(cam->graze_start_rad);
    for (uint32_t v = 0; v < cam->height_px; v++) {
        for (uint32_t u = 0; u < cam->width_px; u++) {
            uint32_t pix = v * cam->width_px + u;
            uint64_t key = (frame << 32) ^ pix;
            if (!render_pixel(cam, cos_start, R, t, cast, user, key, u, v, xyz + 3 * n))
                continue;
            if (pixel)
                pixel[n] = pix;
            n++;
        }
    }
    *n_out = n;
    return HDP_DEPTH_OK;
}
