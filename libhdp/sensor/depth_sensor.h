/*
 * A depth-camera model: pinhole rays per pixel and a Kinect-like sensor model
 * applied to ray-cast hits that the caller computes (a triangle BVH in the
 * dataset renderer, mj_ray in the MuJoCo sim).
 *
 * Built as build/libhdp_sensor.a: C11, libm only, no allocation, no printing.
 *
 * Frames: the camera frame is x right, y down, z forward along the optical
 * axis (OpenCV's). A pose maps camera to world: p_world = R p_cam + t, with R
 * [3][3] row-major. (A MuJoCo camera looks along its -z with y up: its R
 * columns are (x, -y, -z) of this frame.)
 *
 * The model, per pixel with a hit at true depth z (metres along the optical
 * axis) and incidence angle theta (between the ray and the surface normal):
 *  1. no return when z < min_range_m or z > max_range_m;
 *  2. no return with probability p(theta) rising linearly from 0 at
 *     graze_start_rad to 1 at graze_max_rad (grazing surfaces);
 *  3. z' = z + N(0, sigma(z)), sigma(z) = noise_a_m + noise_b_per_m * z^2;
 *  4. quantisation of inverse depth in steps of quant_per_m (1/m): the depth
 *     step is quant_per_m * z^2 (disparity quantisation, as structured-light
 *     sensors have); 0 disables it.
 * The returned point is the pixel's ray scaled to depth z'. Random numbers
 * come from a hash of (seed, frame, pixel): deterministic and independent of
 * the order the pixels are cast in.
 */
#ifndef HDP_DEPTH_SENSOR_H
#define HDP_DEPTH_SENSOR_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hdp_depth_status {
    HDP_DEPTH_OK = 0,
    HDP_DEPTH_ERR_NULL,        /* a required pointer argument is NULL */
    HDP_DEPTH_ERR_RESOLUTION,  /* width_px and height_px must be 1..8192 */
    HDP_DEPTH_ERR_FOV,         /* hfov_rad must be in (0, 3) */
    HDP_DEPTH_ERR_RANGE,       /* need 0 <= min_range_m < max_range_m, finite */
    HDP_DEPTH_ERR_NOISE,       /* noise_a_m, noise_b_per_m, quant_per_m must be finite and >= 0 */
    HDP_DEPTH_ERR_GRAZE,       /* need 0 <= graze_start_rad <= graze_max_rad <= pi/2 */
    HDP_DEPTH_ERR_BUFFER_SMALL, /* the output has fewer than width_px * height_px slots */
    HDP_DEPTH_STATUS_COUNT
} hdp_depth_status;

/* A short English reason for a status; never NULL. */
const char *hdp_depth_status_str(hdp_depth_status status);

typedef struct hdp_depth_camera {
    uint32_t width_px;      /* image columns */
    uint32_t height_px;     /* image rows; square pixels, so vfov follows from the aspect */
    double hfov_rad;        /* horizontal field of view, radians */
    double min_range_m;     /* nearest depth with a return, metres */
    double max_range_m;     /* farthest depth with a return, metres */
    double noise_a_m;       /* depth noise sigma at z = 0, metres */
    double noise_b_per_m;   /* depth noise growth: sigma += noise_b_per_m * z^2 */
    double quant_per_m;     /* inverse-depth step, 1/m (depth step = quant_per_m * z^2); 0 = off */
    double graze_start_rad; /* incidence angle where returns start to drop out */
    double graze_max_rad;   /* incidence angle beyond which there is never a return */
    uint64_t seed;          /* seeds the noise and drop-outs */
} hdp_depth_camera;

/* Kinect-v1-like at QVGA: 320 x 240 px, 57 deg horizontal FOV, 0.5..4 m,
 * sigma = 0.0012 m + 0.0019 /m * z^2, inverse-depth step 0.0028 /m
 * (2.8 mm at 1 m), drop-outs from 70 to 85 degrees of incidence, seed 1. */
void hdp_depth_camera_default(hdp_depth_camera *cam);

/* HDP_DEPTH_OK or the status naming the first invalid field. */
hdp_depth_status hdp_depth_camera_check(const hdp_depth_camera *cam);

/* Unit ray of pixel (u, v) (column, row; the ray passes through the pixel's
 * centre) in the camera frame into dir[3]. */
void hdp_depth_ray(const hdp_depth_camera *cam, uint32_t u, uint32_t v, double dir[3]);

/* The caller's ray caster: from origin along the unit dir (both world frame,
 * metres), return 1 and set *dist_m (metres along dir) and normal[3] (unit,
 * world frame, either side) for the nearest hit, or 0 for no hit. */
typedef int (*hdp_depth_cast_fn)(void *user, const double origin[3], const double dir[3],
                                 double *dist_m, double normal[3]);

/* The sensor model for one ray: true hit depth z_m (along the optical axis)
 * and cosine of the incidence angle; returns 1 and the measured depth in
 * *z_out, or 0 for no return. key identifies the random draws (frame, pixel). */
int hdp_depth_measure(const hdp_depth_camera *cam, double z_m, double cos_incidence,
                      uint64_t key, double *z_out);

/* The largest |measured - true| depth (m) the model can return for a true
 * depth z_m (>= 0): the noise's draw is at most HDP_DEPTH_NOISE_BOUND_SIGMA
 * standard deviations (its uniform is never below 2^-54), and the
 * quantisation moves a depth by at most half a step of inverse depth.
 * INFINITY when half a step of inverse depth reaches the noisy depth. */
#define HDP_DEPTH_NOISE_BOUND_SIGMA 8.66
double hdp_depth_error_bound_m(const hdp_depth_camera *cam, double z_m);

/* The same model over n rays: true depths z_m[n] (not finite: no hit) and
 * incidence cosines cos_incidence[n], the ray i keyed key0 + i; z_out[i] is
 * the measured depth, or 0 for no return. Returns the number of returns.
 * Exactly hdp_depth_measure ray by ray, at less cost: the grazing band's
 * bound is computed once per call. */
size_t hdp_depth_measure_n(const hdp_depth_camera *cam, const double *z_m, const double *cos_incidence,
                           uint64_t key0, size_t n, double *z_out);

/* Renders one frame: casts every pixel's ray from the camera at pose
 * (R [9] row-major camera-to-world rotation, t [3] camera position, metres)
 * and writes the returns as points [*n_out][3] in the camera frame (metres).
 * xyz has room for cap points (width_px * height_px is always enough);
 * pixel (may be NULL) receives v * width_px + u of each point. frame
 * selects an independent noise draw of the same scene. */
hdp_depth_status hdp_depth_render(const hdp_depth_camera *cam, const double R[9], const double t[3],
                                  hdp_depth_cast_fn cast, void *user, uint64_t frame,
                                  float *xyz, uint32_t *pixel, size_t cap, size_t *n_out);

#ifdef __cplusplus
}
#endif

#endif
