/* The CAN keys of the tests that run the controller's loop or the drives
 * without a cell: derived, as a cell's are, from fixed principal keys. */
#ifndef HDP_TESTS_CAN_KEYS_H
#define HDP_TESTS_CAN_KEYS_H

#include <string.h>

#include "robot/can.h"

static inline robot_can_keys test_can_keys(void)
{
    uint8_t master[ROBOT_CAN_PRINCIPAL_KEY_BYTES], nodes[ROBOT_CAN_PRINCIPAL_KEY_BYTES];
    robot_can_keys k;
    memset(master, 0x5A, sizeof master);
    memset(nodes, 0xA5, sizeof nodes);
    robot_can_keys_derive(&k, master, nodes);
    return k;
}

#endif
