/* Little-endian integers in byte buffers: the wire order of the LCM
 * envelope's trailer (robot/auth.h) and of the CAN payloads (robot/can.h). */
#ifndef ROBOT_BYTES_H
#define ROBOT_BYTES_H

#include <stdint.h>

/* The low `bytes` bytes of v at p, least significant first (bytes <= 8). */
static inline void robot_put_le(uint8_t *p, uint64_t v, int bytes)
{
    for (int i = 0; i < bytes; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

/* `bytes` bytes at p, least significant first, as an unsigned integer. */
static inline uint64_t robot_get_le(const uint8_t *p, int bytes)
{
    uint64_t v = 0;
    for (int i = bytes - 1; i >= 0; i--)
        v = v << 8 | p[i];
    return v;
}

#endif
