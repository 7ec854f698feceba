# The MuJoCo 2.2 sim: build/sim/libhdp_sim.a (world, drives, camera), the
# sim process build/sim/hdp_sim, and the objects' meshes exported at build time
# from sweethome3d-furniture into build/sim/meshes (never committed).
SIM_SRCS   := sim/mjcf.c sim/world.c sim/drives.c sim/camera.c sim/mesh_rays.cpp
SIM_LIB    := $(BUILD)/sim/libhdp_sim.a
SIM_SENSOR := $(BUILD)/libhdp/sensor/depth_sensor.o
SIM_LIBS   := -lmujoco -lembree3 -lstb -ltinyobjloader -lpthread -lm
SIM_MESHES := $(BUILD)/sim/meshes/inventory.tsv
FURNITURE  ?= /usr/share/sweethome3d/furniture

SIM_OBJS   := $(patsubst %.c,$(BUILD)/%.o,$(patsubst %.cpp,$(BUILD)/%.o,$(SIM_SRCS)))
SIM_BVH    := $(addprefix $(BUILD)/libhdp/sensor/,bvh.o mesh.o) # the shared geometry (libhdp/sensor)

$(SIM_LIB): $(SIM_OBJS) $(SIM_SENSOR) $(SIM_BVH)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

$(BUILD)/sim/mesh_export: $(BUILD)/sim/mesh_export.o $(GEOMETRY_LIB)
	$(CXX) -o $@ $^ -lzip -ltinyobjloader

$(SIM_MESHES): sim/objects.tsv $(BUILD)/sim/mesh_export
	@mkdir -p $(dir $@)
	$(BUILD)/sim/mesh_export sim/objects.tsv $(FURNITURE) $(abspath $(dir $@))

ALL_TARGETS += $(SIM_LIB) $(SIM_MESHES)

SIM_BIN := $(BUILD)/sim/hdp_sim
SIM_PROC_OBJS := $(BUILD)/sim/sim_proc.o $(BUILD)/sim/sim_main.o
$(SIM_PROC_OBJS): CFLAGS_ALL += $(LCMTYPES_CFLAGS)
$(SIM_PROC_OBJS): $(LIBHDPMSG)

$(SIM_BIN): $(SIM_PROC_OBJS) $(SIM_LIB) $(CAN_LIB) $(AUTH_LIB) $(ARM_LIB) $(LIBHDPMSG) | $(SIM_MESHES)
	$(CXX) -o $@ $^ $(SIM_LIBS) $(ARM_LIBS) $(LCM_LIBS) $(AUTH_LIBS)

ALL_TARGETS += $(SIM_BIN)

# Everything a multi-process run (demo, end-to-end test, benchmark) starts;
# named here because sim/ is read before tests/, bench/ and tools/.
ROBOT_PROCS := $(SIM_BIN) $(BUILD)/runtime/hdp_controller $(BUILD)/runtime/hdp-keys $(BUILD)/runtime/hdp_scene \
               $(BUILD)/runtime/hdp-recognizer $(BUILD)/tools/demo/hdp_demo $(BUILD)/hdp-dataset \
               $(BUILD)/hdp-dict $(SIM_MESHES)
