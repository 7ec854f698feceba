// libFuzzer target: the PCD reader (hdp_pcd_read, include/hdp/features.h).
// Input: a PCD file's bytes. Checks: a read either fails with a status or
// gives finite points (NaN points are dropped by contract).
#include <cmath>
#include <cstdlib>

#include "fuzz_file.h"
#include "hdp/features.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (fuzz_write("cloud.pcd", data, size) != 0)
        abort();
    char path[512];
    snprintf(path, sizeof path, "%s/cloud.pcd", fuzz_dir());
    hdp_cloud c{};
    hdp_feat_status st = hdp_pcd_read(path, &c);
    if (st >= HDP_FEAT_STATUS_COUNT)
        abort();
    for (size_t i = 0; st == HDP_FEAT_OK && i < 3 * c.n; i++)
        if (!std::isfinite(c.xyz[i]))
            abort();
    hdp_cloud_free(&c);
    return 0;
}
