/* CAN transport: SocketCAN (PF_CAN, CAN_RAW with CAN FD frames) or local
 * AF_UNIX datagrams carrying the same struct canfd_frame / can_frame bytes. */
#define _GNU_SOURCE
#include "robot/can.h"

#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <linux/can/raw.h>

static const char *const side_name[2] = {"controller", "drives"};

/* CAN FD frames on fd, whose interface must carry them (mtu CANFD_MTU). */
static robot_can_status enable_fd(int fd, const char *ifname)
{
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(fd, SIOCGIFMTU, &ifr) < 0 || ifr.ifr_mtu != (int)CANFD_MTU)
        return ROBOT_CAN_ERR_NO_FD;
    const int on = 1;
    return setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0 ? ROBOT_CAN_OK : ROBOT_CAN_ERR_NO_FD;
}

static robot_can_status open_socketcan(robot_can_bus *bus, const char *ifname)
{
    unsigned idx = if_nametoindex(ifname);
    if (idx == 0)
        return ROBOT_CAN_ERR_NO_SOCKETCAN;
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0)
        return ROBOT_CAN_ERR_NO_SOCKETCAN;
    robot_can_status fd_ok = enable_fd(fd, ifname);
    if (fd_ok != ROBOT_CAN_OK) {
        close(fd);
        return fd_ok;
    }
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

/* The inject side binds no address and sends to both sides. */
static robot_can_status open_local(robot_can_bus *bus, const char *name, robot_can_side side)
{
    struct sockaddr_un self, peer[2];
    for (int k = 0; k < 2; k++)
        if (!(bus->peer_len[k] = local_addr(&peer[k], name, k)))
            return ROBOT_CAN_ERR_RANGE;
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return ROBOT_CAN_ERR_IO;
    if (side != ROBOT_CAN_SIDE_INJECT &&
        bind(fd, (struct sockaddr *)&self, local_addr(&self, name, side)) < 0) {
        close(fd);
        return ROBOT_CAN_ERR_IO;
    }
    bus->fd = fd;
    bus->link = ROBOT_CAN_LINK_LOCAL;
    for (int k = 0; k < 2; k++)
        memcpy(bus->peer[k], &peer[k], bus->peer_len[k]);
    if (side != ROBOT_CAN_SIDE_INJECT)
        bus->peer_len[side] = 0; /* not to itself */
    return ROBOT_CAN_OK;
}

robot_can_status robot_can_open(robot_can_bus *bus, const char *name, robot_can_side side)
{
    if (!bus || !name)
        return ROBOT_CAN_ERR_NULL;
    if (side != ROBOT_CAN_SIDE_CONTROLLER && side != ROBOT_CAN_SIDE_DRIVES && side != ROBOT_CAN_SIDE_INJECT)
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

/* Local link: to every peer; delivered when one took it. */
static robot_can_status send_local(robot_can_bus *bus, const void *bytes, size_t n)
{
    robot_can_status s = ROBOT_CAN_ERR_NO_PEER;
    for (int k = 0; k < 2; k++) {
        if (!bus->peer_len[k])
            continue;
        ssize_t r = sendto(bus->fd, bytes, n, MSG_DONTWAIT, (const struct sockaddr *)bus->peer[k], bus->peer_len[k]);
        if (r == (ssize_t)n)
            s = ROBOT_CAN_OK;
        else if (r >= 0 || (errno != ECONNREFUSED && errno != ENOENT))
            s = s == ROBOT_CAN_OK ? s : ROBOT_CAN_ERR_IO;
    }
    return s;
}

robot_can_status robot_can_send(robot_can_bus *bus, const struct canfd_frame *frame)
{
    if (!bus || !frame)
        return ROBOT_CAN_ERR_NULL;
    const size_t n = frame->len > CAN_MAX_DLEN || (frame->flags & CANFD_FDF) ? CANFD_MTU : CAN_MTU;
    robot_can_status s;
    if (bus->link == ROBOT_CAN_LINK_LOCAL) {
        s = send_local(bus, frame, n);
    } else {
        ssize_t r = send(bus->fd, frame, n, MSG_DONTWAIT);
        s = r == (ssize_t)n ? ROBOT_CAN_OK : ROBOT_CAN_ERR_IO;
    }
    bus->sent += s == ROBOT_CAN_OK;
    return s;
}

robot_can_status robot_can_recv(robot_can_bus *bus, struct canfd_frame *frame, int64_t timeout_ns)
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
    memset(frame, 0, sizeof *frame);
    ssize_t n = recv(bus->fd, frame, sizeof *frame, MSG_DONTWAIT);
    if (n < 0)
        return errno == EAGAIN ? ROBOT_CAN_ERR_TIMEOUT : ROBOT_CAN_ERR_IO;
    if (n == (ssize_t)CAN_MTU && frame->len <= CAN_MAX_DLEN)
        frame->flags = 0; /* a classic frame: its len8_dlc and padding are no FD flags */
    else if (n == (ssize_t)CANFD_MTU && frame->len <= CANFD_MAX_DLEN)
        frame->flags |= CANFD_FDF;
    else
        return ROBOT_CAN_ERR_LENGTH;
    bus->received++;
    return ROBOT_CAN_OK;
}
