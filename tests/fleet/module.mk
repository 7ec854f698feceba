# The fleet's tests (issue 31). test_fleet_mqtt: two sites over a real
# mosquitto broker (TLS, a password per robot, an ACL) and two bridges.
TEST_PROGS += tests/fleet/test_fleet_mqtt.sh
