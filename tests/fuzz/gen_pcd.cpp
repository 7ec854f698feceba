// Seeds for fuzz_pcd: small clouds written by hdp_pcd_write, ascii and
// binary, with and without colour.
#include <cstdio>
#include <cstring>

#include "fuzz_file.h"
#include "hdp/features.h"

int main(int argc, char **argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: gen_pcd DIR\n");
        return 2;
    }
    float xyz[5][3] = {{0.1f, 0.2f, 0.3f}, {-0.1f, 0.0f, 1.0f}, {0, 0, 0}, {1e-3f, 2.5f, -4}, {3, 2, 1}};
    uint8_t rgb[5][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {1, 2, 3}, {9, 9, 9}};
    for (int colour = 0; colour < 2; colour++)
        for (int binary = 0; binary < 2; binary++) {
            hdp_cloud c{&xyz[0][0], colour ? &rgb[0][0] : nullptr, 5, {0, 0, 0}};
            char path[600];
            std::snprintf(path, sizeof path, "%s/cloud-%s-%s.pcd", argv[1], binary ? "binary" : "ascii",
                          colour ? "rgb" : "xyz");
            if (hdp_pcd_write(path, &c, binary) != HDP_FEAT_OK)
                return 1;
        }
    return 0;
}
