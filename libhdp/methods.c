/* The methods' table: hdp_method value i is hdpi_methods[i]. A method is its
 * ops (internal.h), defined in its own file; adding one adds its enum value,
 * its name (config.c), its arena arrays (arena.c) and its row here. */
#include "internal.h"

static const hdpi_method_ops *const hdpi_methods[HDP_METHOD_COUNT] = {
    [HDP_METHOD_LOCAL_HDP] = &hdpi_local_hdp_ops,   [HDP_METHOD_LOCAL_LDA] = &hdpi_local_lda_ops,
    [HDP_METHOD_SHARED_LDA] = &hdpi_shared_lda_ops, [HDP_METHOD_SHARED_HDP] = &hdpi_shared_hdp_ops,
    [HDP_METHOD_BOW] = &hdpi_bow_ops,               [HDP_METHOD_BOW_CATEGORY] = &hdpi_bow_category_ops,
};

const hdpi_method_ops *hdpi_ops(const hdp_model *m)
{
    return hdpi_methods[m->cfg.method];
}
