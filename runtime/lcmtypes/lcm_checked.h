/* Included first by every lcm-gen C file (runtime/lcmtypes/module.mk):
 * bounds LCM 1.3's decoders against hostile bytes. Its own helpers, from
 * <lcm/lcm_coretypes.h>, accept a string without its NUL (handlers then
 * read past the allocation) or with a negative length, and allocate
 * uninitialised arrays that a partial decode's cleanup would free. Found by
 * tests/fuzz (fuzz_lcm); the inputs are in tests/fuzz/regress/lcm. */
#ifndef HDPMSG_LCM_CHECKED_H
#define HDPMSG_LCM_CHECKED_H

#include <lcm/lcm_coretypes.h>
#include <stdlib.h>
#include <string.h>

/* A string is 1..remaining bytes ending in its NUL; anything else fails. */
static inline int hdpmsg_string_decode_array(const void *buf, int offset, int maxlen, char **p,
                                             int elements)
{
    int pos = 0;
    for (int e = 0; e < elements; e++) {
        int32_t length;
        int n = __int32_t_decode_array(buf, offset + pos, maxlen - pos, &length, 1);
        if (n < 0)
            return n;
        pos += n;
        const char *at = (const char *)buf + offset + pos;
        if (length < 1 || length > maxlen - pos || at[length - 1] != '\0')
            return -1;
        if (!(p[e] = (char *)malloc((size_t)length)))
            return -1;
        memcpy(p[e], at, (size_t)length);
        pos += length;
    }
    return pos;
}

#define __string_decode_array hdpmsg_string_decode_array
/* Zeroed, so that the cleanup of a partly decoded message frees only what was allocated. */
#define lcm_malloc(sz) ((sz) ? calloc(1, (sz)) : NULL)

#endif
