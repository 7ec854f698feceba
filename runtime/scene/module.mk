# Scene perception: table-plane removal (PCL) and clustering of the voxels above it, and the
# scene process that sends each object's cloud to the recognizer over LCM.
SCENE_LIB    := $(BUILD)/runtime/libhdp_scene.a
SCENE_PCL_CFLAGS := $(shell pkg-config --cflags pcl_segmentation pcl_search 2>/dev/null || echo -I/usr/include/pcl-1.13 -I/usr/include/eigen3)
SCENE_LIBS   := -lpcl_segmentation -lpcl_sample_consensus -lpcl_search -lpcl_kdtree -lpcl_filters -lpcl_common -lm

$(BUILD)/runtime/scene/segment.o: CXXFLAGS_ALL += $(SCENE_PCL_CFLAGS) -Wno-deprecated-declarations

$(SCENE_LIB): $(BUILD)/runtime/scene/segment.o $(BUILD)/runtime/scene/fusion.o
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(SCENE_LIB)

SCENE_BIN := $(BUILD)/runtime/hdp_scene
SCENE_CLOUD_OBJ := $(BUILD)/runtime/scene/scene_cloud.o
SCENE_PROC_OBJS := $(BUILD)/runtime/scene/scene_proc.o $(BUILD)/runtime/scene/scene_look.o $(BUILD)/runtime/scene/scene_main.o \
                   $(SCENE_CLOUD_OBJ)
$(SCENE_PROC_OBJS): CFLAGS_ALL += $(LCMTYPES_CFLAGS)
$(SCENE_PROC_OBJS): $(BUILD)/libhdpmsg.a

$(SCENE_BIN): $(SCENE_PROC_OBJS) $(SCENE_LIB) $(BUILD)/libhdpmsg.a $(AUTH_LIB)
	$(CXX) -o $@ $^ $(SCENE_LIBS) $(AUTH_LIBS) $(LCM_LIBS)

ALL_TARGETS += $(SCENE_BIN)
