# Robot tests: CAN, kinematics, trajectories, collision, sim, controller, end to end.
ROBOT_TEST_DIR := $(BUILD)/tests/robot
# the sim's, the controller's and the scene's headers, through the include path
$(ROBOT_TEST_DIR)/%.o: CFLAGS_ALL += -Isim -Iruntime/controller -Iruntime/scene

# test_can runs the sim's drive nodes (sim/drives.c, no MuJoCo) under refused frames
$(ROBOT_TEST_DIR)/test_can: $(BUILD)/tests/robot/test_can.o $(BUILD)/sim/drives.o $(CAN_LIB) $(AUTH_LIB)
	@mkdir -p $(dir $@)
	$(CC) -o $@ $^ $(AUTH_LIBS) -lm

TEST_PROGS += $(ROBOT_TEST_DIR)/test_can

$(ROBOT_TEST_DIR)/test_ur5e: $(BUILD)/tests/robot/test_ur5e.o $(ARM_LIB)
	@mkdir -p $(dir $@)
	$(CC) -o $@ $^ -lm

TEST_PROGS += $(ROBOT_TEST_DIR)/test_ur5e

$(ROBOT_TEST_DIR)/test_collision: $(BUILD)/tests/robot/test_collision.o $(ARM_LIB)
	@mkdir -p $(dir $@)
	$(CXX) -o $@ $^ $(ARM_LIBS)

TEST_PROGS += $(ROBOT_TEST_DIR)/test_collision

$(ROBOT_TEST_DIR)/test_sim: $(BUILD)/tests/robot/test_sim.o $(SIM_LIB) $(ARM_LIB) $(CAN_LIB) $(AUTH_LIB) | $(SIM_MESHES)
	@mkdir -p $(dir $@)
	$(CXX) -o $@ $^ $(SIM_LIBS) $(ARM_LIBS) $(AUTH_LIBS)

TEST_PROGS += $(ROBOT_TEST_DIR)/test_sim

$(ROBOT_TEST_DIR)/test_scene: $(BUILD)/tests/robot/test_scene.o $(SCENE_LIB) $(ARM_LIB)
	@mkdir -p $(dir $@)
	$(CXX) -o $@ $^ $(SCENE_LIBS) $(ARM_LIBS)

TEST_PROGS += $(ROBOT_TEST_DIR)/test_scene

$(ROBOT_TEST_DIR)/test_controller: $(BUILD)/tests/robot/test_controller.o $(BUILD)/tests/support/heapcount.o $(CTL_LIB) $(SIM_LIB) $(ARM_LIB) $(CAN_LIB) $(AUTH_LIB)
	@mkdir -p $(dir $@)
	$(CXX) -o $@ $^ $(SIM_LIBS) $(ARM_LIBS) $(AUTH_LIBS)

TEST_PROGS += $(ROBOT_TEST_DIR)/test_controller

$(ROBOT_TEST_DIR)/test_pick: $(BUILD)/tests/robot/test_pick.o $(CTL_LIB) $(SIM_LIB) $(SCENE_LIB) $(ARM_LIB) $(CAN_LIB) $(AUTH_LIB) | $(SIM_MESHES)
	@mkdir -p $(dir $@)
	$(CXX) -o $@ $^ $(SIM_LIBS) $(SCENE_LIBS) $(ARM_LIBS) $(AUTH_LIBS)

TEST_PROGS += $(ROBOT_TEST_DIR)/test_pick

$(ROBOT_TEST_DIR)/test_fusion: $(BUILD)/tests/robot/test_fusion.o $(SIM_LIB) $(SCENE_LIB) $(ARM_LIB) | $(SIM_MESHES)
	@mkdir -p $(dir $@)
	$(CXX) -o $@ $^ $(SIM_LIBS) $(SCENE_LIBS) $(ARM_LIBS)

TEST_PROGS += $(ROBOT_TEST_DIR)/test_fusion

# The scene process's cloud decoder against LCM's
$(BUILD)/tests/robot/test_scene_cloud.o: CFLAGS_ALL += $(LCMTYPES_CFLAGS)
$(BUILD)/tests/robot/test_scene_cloud.o: $(BUILD)/libhdpmsg.a
$(ROBOT_TEST_DIR)/test_scene_cloud: $(BUILD)/tests/robot/test_scene_cloud.o $(SCENE_CLOUD_OBJ) $(BUILD)/libhdpmsg.a
	@mkdir -p $(dir $@)
	$(CC) -o $@ $^ $(LCM_LIBS)

TEST_PROGS += $(ROBOT_TEST_DIR)/test_scene_cloud

# Multi-process: sim, controller, recognizer, scene and the scripted user.
$(BUILD)/tests/robot/test_e2e.o: CFLAGS_ALL += $(LCMTYPES_CFLAGS)
$(BUILD)/tests/robot/test_e2e.o: $(BUILD)/libhdpmsg.a
$(ROBOT_TEST_DIR)/test_e2e: $(BUILD)/tests/robot/test_e2e.o $(BUILD)/libhdpmsg.a | $(ROBOT_PROCS)
	@mkdir -p $(dir $@)
	$(CC) -o $@ $^ $(LCM_LIBS) -lm

TEST_PROGS += $(ROBOT_TEST_DIR)/test_e2e

include bench/control.mk

# Forged LCM messages against the running robot (bench/security/run, small).
TEST_PROGS += tests/robot/test_security.sh
test-only: $(LCM_ATTACKER) $(SEC_CLIENT)
