// Status strings and the pipeline parameters.
#include <cmath>

#include "internal.hpp"

// Each status's enumerator name and reason, in the enum's order.
struct status_entry {
    const char *name, *text;
};
#define STATUS(code, text) {#code, text}
static const status_entry status_table[] = {
    STATUS(HDP_FEAT_OK, "ok"),
    STATUS(HDP_FEAT_ERR_NULL, "a required pointer argument is NULL"),
    STATUS(HDP_FEAT_ERR_PARAM, "a parameter is out of its documented range"),
    STATUS(HDP_FEAT_ERR_CLOUD_EMPTY, "the cloud has no points"),
    STATUS(HDP_FEAT_ERR_CLOUD_NONFINITE, "the cloud has a NaN or infinite coordinate"),
    STATUS(HDP_FEAT_ERR_VOXEL_RANGE, "the cloud spans too many voxels for 21-bit voxel indices (voxel too small)"),
    STATUS(HDP_FEAT_ERR_NO_MEMORY, "out of memory"),
    STATUS(HDP_FEAT_ERR_BUFFER_SMALL, "an output buffer is too small"),
    STATUS(HDP_FEAT_ERR_TOO_FEW_DESCRIPTORS, "fewer distinct descriptors than dictionary words"),
    STATUS(HDP_FEAT_ERR_DIM, "descriptor length differs from the dictionary's"),
    STATUS(HDP_FEAT_ERR_IO_OPEN, "cannot open the file"),
    STATUS(HDP_FEAT_ERR_IO_READ, "cannot read the file, or it ended early"),
    STATUS(HDP_FEAT_ERR_IO_WRITE, "cannot write the file"),
    STATUS(HDP_FEAT_ERR_PCD_HEADER, "malformed PCD header, or no x y z fields"),
    STATUS(HDP_FEAT_ERR_PCD_UNSUPPORTED, "unsupported PCD variant (binary_compressed or an odd TYPE/SIZE)"),
    STATUS(HDP_FEAT_ERR_PCD_DATA, "malformed PCD data (bad number, fewer points than POINTS)"),
    STATUS(HDP_FEAT_ERR_DICT_MAGIC, "not a libhdp dictionary file"),
    STATUS(HDP_FEAT_ERR_DICT_VERSION, "a dictionary format version this build does not read"),
    STATUS(HDP_FEAT_ERR_DICT_TRUNCATED, "dictionary file shorter than its header states"),
    STATUS(HDP_FEAT_ERR_DICT_CHECKSUM, "dictionary checksum mismatch: the file is corrupt"),
    STATUS(HDP_FEAT_ERR_DICT_CORRUPT, "dictionary content inconsistent (sizes, parameters or non-finite words)"),
    STATUS(HDP_FEAT_ERR_INTERNAL, "internal library failure"),
};
#undef STATUS
static_assert(sizeof status_table / sizeof status_table[0] == HDP_FEAT_STATUS_COUNT,
              "one entry per hdp_feat_status");

extern "C" const char *hdp_feat_status_str(hdp_feat_status status)
{
    if (static_cast<unsigned>(status) >= HDP_FEAT_STATUS_COUNT)
        return "unknown status";
    return status_table[status].text;
}

extern "C" const char *hdp_feat_status_name(hdp_feat_status status)
{
    if (static_cast<unsigned>(status) >= HDP_FEAT_STATUS_COUNT)
        return "HDP_FEAT_STATUS_UNKNOWN";
    return status_table[status].name;
}

extern "C" void hdp_feat_params_default(hdp_feat_params *p)
{
    if (!p)
        return;
    p->image_width = 8;
    p->voxel_size_m = 0.025;
    p->support_length_m = 0.1;
    p->support_angle_cos = 0.0;
    p->normal_radius_m = 0.03;
    p->shape_bins = 16;
    p->extent_bins = 8;
    p->shape_tokens = 30.0;
    p->shape_max_m = 0.45;
}

constexpr uint32_t max_shape_bins = 1024;

static bool positive(double x) { return std::isfinite(x) && x > 0.0; }

extern "C" hdp_feat_status hdp_feat_params_check(const hdp_feat_params *p)
{
    if (!p)
        return HDP_FEAT_ERR_NULL;
    if (p->image_width < 2 || p->image_width > 32)
        return HDP_FEAT_ERR_PARAM;
    if (!positive(p->voxel_size_m) || !positive(p->support_length_m) || !positive(p->normal_radius_m))
        return HDP_FEAT_ERR_PARAM;
    if (!(p->support_angle_cos >= 0.0 && p->support_angle_cos < 1.0))
        return HDP_FEAT_ERR_PARAM;
    if (p->shape_bins > max_shape_bins || p->extent_bins > max_shape_bins || !positive(p->shape_max_m) ||
        !(positive(p->shape_tokens) && p->shape_tokens <= 1e6))
        return HDP_FEAT_ERR_PARAM;
    return HDP_FEAT_OK;
}

extern "C" uint32_t hdp_feat_descriptor_len(const hdp_feat_params *p)
{
    if (!p)
        return 0;
    return (p->image_width + 1) * (2 * p->image_width + 1);
}

extern "C" uint32_t hdp_feat_shape_words(const hdp_feat_params *p)
{
    if (!p || p->shape_bins == 0)
        return 0;
    return p->shape_bins + 3 * p->extent_bins;
}
