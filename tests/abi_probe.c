/* Built by tests/test_abi.sh against build/libhdp.a in several ways (as the
 * library was, with the other hdp_real, with another header version): prints
 * the enumerator name of what hdp_init returned, and the library's HDP_ABI
 * against the one this program was compiled with. */
#include "hdp/hdp.h"

#include <stdio.h>
#include <stdlib.h>

int main(void)
{
    hdp_config cfg;
    hdp_config_default(&cfg);
    cfg.max_categories = 2;
    const size_t bytes = hdp_arena_bytes(&cfg);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    hdp_model *m = NULL;
    const hdp_status st = arena ? hdp_init(&cfg, arena, bytes, &m) : HDP_ERR_NULL;
    printf("%s caller 0x%x library 0x%x\n", hdp_status_name(st), (unsigned)HDP_ABI, (unsigned)hdp_abi());
    free(arena);
    return 0;
}
