# Sourced by the shell tests that talk LCM. in_private_netns NAME SCRIPT ARGS...
# runs SCRIPT ARGS again, once, in a private network namespace with multicast
# on its loopback (unshare -n, or -rn without root), so that the test's LCM
# traffic stays its own; prints "SKIP NAME: ..." and exits 0 when this host
# cannot make one. Returns at once inside the namespace.
in_private_netns() {
    [ -n "${HDP_TEST_NETNS:-}" ] && return 0
    local name=$1 flags=-n
    shift
    unshare -n true 2>/dev/null || flags=-rn
    unshare $flags true 2>/dev/null || { echo "SKIP $name: cannot make a private network namespace"; exit 0; }
    exec unshare $flags -- sh -c 'ip link set lo up && ip link set lo multicast on &&
        ip route add 224.0.0.0/4 dev lo && HDP_TEST_NETNS=1 exec "$0" "$@"' "$@"
}
