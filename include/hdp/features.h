/*
 * libhdp features: a point cloud of one object -> a bag of visual words.
 *
 * The paper's pre-processing layers: voxel-grid key-points (the cloud point
 * nearest each occupied voxel's centre), a surface normal at each key-point,
 * a spin image at each key-point over the whole cloud, and the nearest word of
 * a dictionary of V words (k-means++ over training spin images); and,
 * beyond the paper, a global-shape channel: words V.. of the view's whole-cloud
 * shape (a D2 distance histogram and the three principal extents), appended to
 * every bag of words (docs/features.md).
 *
 * Built as build/libhdp_features.a (C++17 over PCL 1.13 and Eigen); link it
 * with $(FEATURES_LIBS) of libhdp/features/module.mk, i.e. `pkg-config
 * --libs pcl_common pcl_features` and the C++ runtime (-lstdc++ -lm).
 * Unlike the core (hdp.h), this part allocates memory: the objects it
 * returns are owned by the caller and freed with the matching *_free
 * function. It never prints, exits or lets an exception escape: every call
 * returns an hdp_feat_status.
 *
 * Units: coordinates in metres; float arrays of points are [n][3] row-major
 * (x, y, z). Formats, algorithms and measured costs: docs/features.md.
 * Threads: distinct objects may be used from distinct threads; a dictionary
 * may be shared read-only by many threads.
 */
#ifndef HDP_FEATURES_H
#define HDP_FEATURES_H

#include <stddef.h>
#include <stdint.h>

#include "hdp/hdp.h" /* hdp_real, hdp_bow */

#ifdef __cplusplus
extern "C" {
#endif

/* What every call of the pipeline returns: HDP_FEAT_OK, or why it failed. */
typedef enum hdp_feat_status {
    HDP_FEAT_OK = 0,
    HDP_FEAT_ERR_NULL,            /* a required pointer argument is NULL */
    HDP_FEAT_ERR_PARAM,           /* a parameter is out of its documented range */
    HDP_FEAT_ERR_CLOUD_EMPTY,     /* a cloud with no points */
    HDP_FEAT_ERR_CLOUD_NONFINITE, /* a point with a NaN or infinite coordinate */
    HDP_FEAT_ERR_VOXEL_RANGE,     /* the cloud spans too many voxels for 21-bit indices (leaf too small) */
    HDP_FEAT_ERR_NO_MEMORY,       /* an allocation failed */
    HDP_FEAT_ERR_BUFFER_SMALL,    /* an output buffer is smaller than stated */
    HDP_FEAT_ERR_TOO_FEW_DESCRIPTORS, /* dictionary build with fewer distinct descriptors than words */
    HDP_FEAT_ERR_DIM,             /* descriptor length or shape words differ from the dictionary's */
    HDP_FEAT_ERR_IO_OPEN,         /* a file could not be opened */
    HDP_FEAT_ERR_IO_READ,         /* reading failed or the file ended early */
    HDP_FEAT_ERR_IO_WRITE,        /* writing failed (disk full, permissions) */
    HDP_FEAT_ERR_PCD_HEADER,      /* PCD header malformed or missing x, y, z fields */
    HDP_FEAT_ERR_PCD_UNSUPPORTED, /* PCD variant not read (binary_compressed, TYPE/SIZE combination) */
    HDP_FEAT_ERR_PCD_DATA,        /* PCD data malformed (bad number, fewer points than POINTS) */
    HDP_FEAT_ERR_DICT_MAGIC,      /* not a libhdp dictionary file */
    HDP_FEAT_ERR_DICT_VERSION,    /* a dictionary format version this build does not read */
    HDP_FEAT_ERR_DICT_TRUNCATED,  /* dictionary file shorter than its header states */
    HDP_FEAT_ERR_DICT_CHECKSUM,   /* checksum mismatch: the file is corrupt */
    HDP_FEAT_ERR_DICT_CORRUPT,    /* checksum ok but content inconsistent (sizes, NaN words) */
    HDP_FEAT_ERR_INTERNAL,        /* a library (PCL, Eigen, C++ runtime) failed unexpectedly */
    HDP_FEAT_STATUS_COUNT
} hdp_feat_status;

/* A short English reason for a status; never NULL. */
const char *hdp_feat_status_str(hdp_feat_status status);
/* The status's enumerator name ("HDP_FEAT_ERR_PCD_DATA"); "HDP_FEAT_STATUS_UNKNOWN"
 * for a value outside the enum. Never NULL. */
const char *hdp_feat_status_name(hdp_feat_status status);

/* ---- parameters of the descriptor pipeline ---------------------------- */

/* The pipeline's parameters (the paper's IW, VS, SL and the normals' radius)
 * and the global-shape channel's. */
typedef struct hdp_feat_params {
    uint32_t image_width;     /* IW: spin-image bins along the radial axis, 2..32;
                                 a descriptor has (IW+1)*(2*IW+1) values (153 for 8) */
    double voxel_size_m;      /* VS: key-point voxel edge, metres, > 0 */
    double support_length_m;  /* SL: spin-image support radius, metres, > 0 */
    double support_angle_cos; /* neighbours whose normal is within acos() of the key-point's
                                 (either sign) count; 0 = all (the default), in [0, 1) */
    double normal_radius_m;   /* radius of the neighbourhood for normals, metres, > 0 */
    /* Global-shape channel (not in the paper): shape words numbered after the V
     * spin-image words. D2 word V+j (j < shape_bins): the share of 2000 seeded
     * random point pairs of the whole cloud whose distance falls in bin j of
     * shape_bins linear bins over [0, shape_max_m) (longer ones in the last bin),
     * scaled to sum shape_tokens. Extent word V+shape_bins+i*extent_bins+q: the
     * cloud's i-th largest principal extent (PCA axes, 3rd-to-97th percentile
     * range) falls in bin q of extent_bins linear bins over [0, shape_max_m)
     * (longer in the last); each of the 3 counts shape_tokens/3. */
    uint32_t shape_bins;      /* D2 bins, 0..1024; 0 = channel off (no shape words) */
    uint32_t extent_bins;     /* bins per principal extent, 0..1024 (0 = D2 only) */
    double shape_tokens;      /* tokens of the D2 words, and of the extent words, (0, 1e6] */
    double shape_max_m;       /* range of the D2 and extent bins, metres, > 0 */
} hdp_feat_params;

/* IW 8, VS 0.025 m, SL 0.1 m, support angle 0 (cos = 0), normal radius
 * 0.03 m, and the shape channel on: 16 D2 bins, 8 extent bins, 30 tokens,
 * 0.45 m (40 shape words). The paper's best but for VS, whose 0.03 m the
 * product made denser (docs/core.md, "The key-point voxel"). */
void hdp_feat_params_default(hdp_feat_params *p);

/* HDP_FEAT_OK or HDP_FEAT_ERR_PARAM / HDP_FEAT_ERR_NULL. */
hdp_feat_status hdp_feat_params_check(const hdp_feat_params *p);

/* Values in one spin image: (IW+1)*(2*IW+1); 0 when p is NULL. */
uint32_t hdp_feat_descriptor_len(const hdp_feat_params *p);

/* Shape words of the parameters: shape_bins + 3*extent_bins, 0 when the
 * channel is off (shape_bins 0) or p is NULL. */
uint32_t hdp_feat_shape_words(const hdp_feat_params *p);

/* ---- one view's descriptors --------------------------------------------- */

typedef struct hdp_feat_view hdp_feat_view; /* opaque; owned by the caller */

/* Key-points, normals and spin images of one cloud (xyz [n_points][3],
 * metres). viewpoint ([3], metres, same frame as the cloud; NULL = the
 * origin, i.e. a cloud in the sensor's frame) orients the normals towards the
 * sensor. On success *out is a new view; free it with hdp_feat_view_free. */
hdp_feat_status hdp_feat_describe(const float *xyz, size_t n_points, const float *viewpoint,
                                  const hdp_feat_params *p, hdp_feat_view **out);

void hdp_feat_view_free(hdp_feat_view *v); /* NULL is fine */

/* Number of key-points K of the view. */
uint32_t hdp_feat_view_keypoints(const hdp_feat_view *v);
/* Index into the input cloud of each key-point, [K]. */
const uint32_t *hdp_feat_view_keypoint_index(const hdp_feat_view *v);
/* Unit normal at each key-point, [K][3], oriented towards the viewpoint. */
const float *hdp_feat_view_normals(const hdp_feat_view *v);
/* Spin images, [K][hdp_feat_descriptor_len()] row-major; each image is
 * [IW+1 radial rows][2*IW+1 elevation columns] and sums to 1, or is all zero when no
 * other point lies in its support (PCL's layout). */
const float *hdp_feat_view_descriptors(const hdp_feat_view *v);
/* The view's shape-word counts, [hdp_feat_shape_words(p)] (entry s is word
 * V+s of a dictionary); NULL when the channel is off. Computed from every
 * point of the cloud; the same cloud gives the same counts. */
const hdp_real *hdp_feat_view_shape(const hdp_feat_view *v);

/* Key-points only: the index of the cloud point nearest the centre of each
 * occupied voxel of edge voxel_size_m (voxels aligned to the origin, like
 * PCL's VoxelGrid), in increasing voxel order. idx has room for cap indices
 * (n_points is always enough); *n_out is the number written. */
hdp_feat_status hdp_feat_keypoints(const float *xyz, size_t n_points, double voxel_size_m,
                                   uint32_t *idx, size_t cap, size_t *n_out);

/* ---- dictionary of visual words ----------------------------------------- */

typedef struct hdp_dict hdp_dict; /* opaque; owned by the caller */

/* k-means++ seeding then Lloyd iterations (at most max_iter, stop when no
 * assignment changes) over n descriptors [n][dim]; dim must equal
 * hdp_feat_descriptor_len(p). Deterministic for (descriptors, words, seed)
 * on one build. The dictionary records p, so a view described with it uses
 * the same pipeline. words (V) in 2..100000. */
hdp_feat_status hdp_dict_build(const float *descriptors, size_t n, uint32_t dim,
                               const hdp_feat_params *p, uint32_t words, uint64_t seed,
                               uint32_t max_iter, hdp_dict **out);

/* Little-endian file with a magic, a version (2), the parameters, the words and
 * a 64-bit FNV-1a checksum; written to path.tmp then renamed. */
hdp_feat_status hdp_dict_save(const hdp_dict *d, const char *path);
/* Reads a file written by hdp_dict_save; a bad file gives a status, never a
 * crash. A version-1 file (before the shape channel) loads with the channel off. */
hdp_feat_status hdp_dict_load(const char *path, hdp_dict **out);
void hdp_dict_free(hdp_dict *d); /* NULL is fine */

uint32_t hdp_dict_words(const hdp_dict *d);            /* V: spin-image words */
/* V + the shape words: the size of every bag of words' id space, i.e. the
 * vocab_size a core model (hdp_config) must have. */
uint32_t hdp_dict_vocab(const hdp_dict *d);
uint32_t hdp_dict_dim(const hdp_dict *d);              /* descriptor length */
const float *hdp_dict_centres(const hdp_dict *d);      /* [V][dim] */
void hdp_dict_params(const hdp_dict *d, hdp_feat_params *p); /* the pipeline it was built for */
uint64_t hdp_dict_checksum(const hdp_dict *d);         /* identifies the dictionary's content */

/* Nearest word (squared Euclidean distance, lowest id on ties) of each of n
 * descriptors [n][dim] into word[n]. */
hdp_feat_status hdp_dict_nearest(const hdp_dict *d, const float *descriptors, size_t n,
                                 uint32_t *word);

/* ---- bag of words -------------------------------------------------------- */

/* The bag of words of a described view: distinct word ids in increasing
 * order with their counts: key-points assigned to each spin-image word (ids
 * < V), then the view's non-zero shape words (ids V.., real counts). ids and
 * counts have room for cap entries; cap >= hdp_dict_vocab(d) is always
 * enough. The spin-image counts sum to the view's key-point count. The view
 * must have been described with the dictionary's parameters (hdp_dict_params):
 * HDP_FEAT_ERR_DIM otherwise. Use as hdp_bow { ids, counts, *n_out }. */
hdp_feat_status hdp_feat_view_bow(const hdp_dict *d, const hdp_feat_view *v, uint32_t *ids,
                                  hdp_real *counts, uint32_t cap, uint32_t *n_out);

/* The whole pipeline with the dictionary's parameters: cloud -> bag of words.
 * viewpoint as in hdp_feat_describe. n_keypoints (may be NULL) receives the
 * key-point count. */
hdp_feat_status hdp_feat_cloud_bow(const hdp_dict *d, const float *xyz, size_t n_points,
                                   const float *viewpoint, uint32_t *ids, hdp_real *counts,
                                   uint32_t cap, uint32_t *n_out, uint32_t *n_keypoints);

/* ---- PCD files ------------------------------------------------------------ */

/* A point cloud as hdp_pcd_read() returns it. */
typedef struct hdp_cloud {
    float *xyz;   /* [n][3] metres */
    uint8_t *rgb; /* [n][3] 0..255, or NULL when the file has no colour */
    size_t n;
    float viewpoint[3]; /* the file's VIEWPOINT translation, metres (0 when absent) */
} hdp_cloud;

/* Reads a PCD file (VERSION 0.7, DATA ascii or binary; any fields, of which
 * x y z are required and rgb/rgba is read when present; other fields skipped).
 * Points with a NaN coordinate are dropped. On success out owns malloc'ed
 * arrays; free them with hdp_cloud_free. */
hdp_feat_status hdp_pcd_read(const char *path, hdp_cloud *out);

/* Writes fields x y z (and rgb when c->rgb is set), DATA binary when binary
 * is non-zero, else ascii. */
hdp_feat_status hdp_pcd_write(const char *path, const hdp_cloud *c, int binary);

void hdp_cloud_free(hdp_cloud *c); /* frees the arrays and zeroes *c; NULL is fine */

#ifdef __cplusplus
}
#endif

#endif
