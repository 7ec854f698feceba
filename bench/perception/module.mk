# make bench-perception: the sim camera (Embree against the reference, mj_ray
# + BVH), segmentation, and the product's part of perception (a published
# depth frame to labelled objects) in its processes; writes
# bench/out/perception.json. See docs/robot.md.
PERCEPTION_BENCH := $(BUILD)/bench/perception/perception_bench
$(BUILD)/bench/perception/perception_bench.o: CFLAGS_ALL += -Isim $(LCMTYPES_CFLAGS)
$(BUILD)/bench/perception/perception_bench.o: $(LIBHDPMSG)
$(PERCEPTION_BENCH): $(BUILD)/bench/perception/perception_bench.o $(SIM_LIB) $(SCENE_LIB) $(ARM_LIB) $(LIBHDPMSG) $(AUTH_LIB) | $(SIM_MESHES)
	$(CXX) -o $@ $^ $(SIM_LIBS) $(SCENE_LIBS) $(ARM_LIBS) $(AUTH_LIBS) $(LCM_LIBS)

ALL_TARGETS += $(PERCEPTION_BENCH)
.PHONY: bench-perception
bench-perception: $(PERCEPTION_BENCH) $(ROBOT_PROCS)
	BUILD=$(BUILD) bench/perception/run
BENCHES += bench-perception
