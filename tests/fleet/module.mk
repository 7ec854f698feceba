# The fleet's tests (issue 31). test_fleet_lcm: two recognizers sharing over
# LCM in a private namespace; forget, undo, rename (teacher and Python) each
# surviving a kill -9. test_fleet_mqtt: two sites over a real
# mosquitto broker (TLS, a password per robot, an ACL) and two bridges.
TEST_PROGS += tests/fleet/test_fleet_lcm.sh tests/fleet/test_fleet_mqtt.sh tests/fleet/test_demo_fleet.sh
# test_demo_fleet: make demo-fleet, small (two cells in their own namespaces).
