// Status strings and the pipeline parameters.
#include <cmath>

#include "internal.hpp"

static const char *const status_text[HDP_FEAT_STATUS_COUNT] = {
    "ok",
    "a required pointer argument is NULL",
    "a parameter is out of its documented range",
    "the cloud has no points",
    "the cloud has a NaN or infinite coordinate",
    "the cloud spans too many voxels for 21-bit voxel indices (voxel too small)",
    "out of memory",
    "an output buffer is too small",
    "fewer distinct descriptors than dictionary words",
    "descriptor length differs from the dictionary's",
    "cannot open the file",
    "cannot read the file, or it ended early",
    "cannot write the file",
    "malformed PCD header, or no x y z fields",
    "unsupported PCD variant (binary_compressed or an odd TYPE/SIZE)",
    "malformed PCD data (bad number, fewer points than POINTS)",
    "not a libhdp dictionary file",
    "a dictionary format version this build does not read",
    "dictionary file shorter than its header states",
    "dictionary checksum mismatch: the file is corrupt",
    "dictionary content inconsistent (sizes, parameters or non-finite words)",
    "internal library failure",
};

extern "C" const char *hdp_feat_status_str(hdp_feat_status status)
{
    if (static_cast<unsigned>(status) >= HDP_FEAT_STATUS_COUNT)
        return "unknown status";
    return status_text[status];
}

extern "C" void hdp_feat_params_default(hdp_feat_params *p)
{
    if (!p)
        return;
    p->image_width = 8;
    p->voxel_size_m = 0.03;
    p->support_length_m = 0.1;
    p->support_angle_cos = 0.0;
    p->normal_radius_m = 0.03;
}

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
    return HDP_FEAT_OK;
}

extern "C" uint32_t hdp_feat_descriptor_len(const hdp_feat_params *p)
{
    if (!p)
        return 0;
    return (p->image_width + 1) * (2 * p->image_width + 1);
}
