/* CAN transport: SocketCAN (PF_CAN, CAN_RAW) or a local AF_UNIX datagram pair
 * carrying the same struct can_frame bytes. */
#define _GNU_SOURCE
#include "robot/can.h"

#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <linux/can/raw.h>

static const char *const side_name[2] = {"controller", "drives"};

static robot_can_status open_socketcan(robot_can_bus *bus, const char *ifname)
{
    unsigned idx = if_nametoindex(ifname);
    if (idx == 0)
        return ROBOT_CAN_ERR_NO_SOCKETCAN;
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0)
        return ROBOT_CAN_ERR_NO_SOCKETCAN;
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        close(fd);
        return ROBOT_CAN_ERR_NO_SOCKETCAN;
    }
    bus->fd = fd;
    bus->link = ROBOT_CAN_LINK_SOCKETCAN;
    return ROBOT_CAN_OK;
}

/* Abstract-namespace address "\0hdp-can.NAME.SIDE"; returns its length or 0. */
static socklen_t local_addr(struct sockaddr_un *a, const char *name, int side)
{
    memset(a, 0, sizeof *a);
    a->sun_family = AF_UNIX;
    int n = snprintf(a->sun_path + 1, sizeof a->sun_path - 1, "hdp-can.%s.%s", name, side_name[side]);
    if (n <= 0 || (size_t)n >= sizeof a->sun_path - 1)
        return 0;
    return (socklen_t)(offsetof(struct sockaddr_un, sun_path) + 1 + (size_t)n);
}

static robot_can_status open_local(robot_can_bus *bus, const char *name, robot_can_side side)
{
    struct sockaddr_un self, peer;
    socklen_t self_len = local_addr(&self, name, side);
    socklen_t peer_len = local_addr(&peer, name, 1 - side);
    if (!self_len || !peer_len)
        return ROBOT_CAN_ERR_RANGE;
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return ROBOT_CAN_ERR_IO;
    if (bind(fd, (struct sockaddr *)&self, self_len) < 0) {
        close(fd);
        return ROBOT_CAN_ERR_IO;
    }
    bus->fd = fd;
    bus->link = ROBOT_CAN_LINK_LOCAL;
    memcpy(bus->peer, &peer, peer_len);
    bus->peer_len = peer_len;
    return ROBOT_CAN_OK;
}

robot_can_status robot_can_open(robot_can_bus *bus, const char *name, robot_can_side side)
{
    if (!bus || !name)
        return ROBOT_CAN_ERR_NULL;
    if (side != ROBOT_CAN_SIDE_CONTROLLER && side != ROBOT_CAN_SIDE_DRIVES)
        return ROBOT_CAN_ERR_RANGE;
    memset(bus, 0, sizeof *bus);
    bus->fd = -1;
    if (strncmp(name, "socketcan:", 10) == 0)
        return open_socketcan(bus, name + 10);
    if (strncmp(name, "local:", 6) == 0)
        return open_local(bus, name + 6, side);
    if (strncmp(name, "auto:", 5) == 0) {
        if (open_socketcan(bus, name + 5) == ROBOT_CAN_OK)
            return ROBOT_CAN_OK;
        return open_local(bus, name + 5, side);
    }
    return ROBOT_CAN_ERR_RANGE;
}

void robot_can_close(robot_can_bus *bus)
{
    if (bus && bus->fd >= 0) {
        close(bus->fd);
        bus->fd = -1;
    }
}

robot_can_status robot_can_send(robot_can_bus *bus, const struct can_frame *frame)
{
    if (!bus || !frame)
        return ROBOT_CAN_ERR_NULL;
    ssize_t n;
    if (bus->link == ROBOT_CAN_LINK_LOCAL)
        n = sendto(bus->fd, frame, sizeof *frame, MSG_DONTWAIT,
                   (const struct sockaddr *)bus->peer, bus->peer_len);
    else
        n = send(bus->fd, frame, sizeof *frame, MSG_DONTWAIT);
    if (n == (ssize_t)sizeof *frame) {
        bus->sent++;
        return ROBOT_CAN_OK;
    }
    if (n < 0 && (errno == ECONNREFUSED || errno == ENOENT))
        return ROBOT_CAN_ERR_NO_PEER;
    return ROBOT_CAN_ERR_IO;
}

robot_can_status robot_can_recv(robot_can_bus *bus, struct can_frame *frame, int64_t timeout_ns)
{
    if (!bus || !frame)
        return ROBOT_CAN_ERR_NULL;
    if (timeout_ns < 0)
        timeout_ns = 0;
    struct pollfd p = {.fd = bus->fd, .events = POLLIN};
    struct timespec ts = {.tv_sec = timeout_ns / 1000000000, .tv_nsec = timeout_ns % 1000000000};
    int r = ppoll(&p, 1, &ts, NULL);
    if (r == 0)
        return ROBOT_CAN_ERR_TIMEOUT;
    if (r < 0)
        return errno == EINTR ? ROBOT_CAN_ERR_TIMEOUT : ROBOT_CAN_ERR_IO;
    ssize_t n = recv(bus->fd, frame, sizeof *frame, MSG_DONTWAIT);
    if (n < 0)
        return errno == EAGAIN ? ROBOT_CAN_ERR_TIMEOUT : ROBOT_CAN_ERR_IO;
    if (n != (ssize_t)sizeof *frame)
        return ROBOT_CAN_ERR_LENGTH;
    bus->received++;
    return ROBOT_CAN_OK;
}
