/* The CAN keys of the tests that run the controller's loop or the drives
 * without a cell: derived, as a cell's are, from fixed principal keys. */
#ifndef HDP_TESTS_CAN_KEYS_H
#define HDP_TESTS_CAN_KEYS_H

#include <string.h>

#include "robot/can.h"

static inline robot_can_keys test_can_keys(void)
{
    uint8_t pk[ROBOT_CAN_PRINCIPAL_KEY_BYTES];
    robot_can_keys k;
    memset(pk, 0x5A, sizeof pk);
    robot_can_key_derive(pk, &k.master);
    memset(pk, 0xA5, sizeof pk);
    robot_can_key_derive(pk, &k.nodes);
    return k;
}

#endif
